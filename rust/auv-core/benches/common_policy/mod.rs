//! The benched policies: the shipped architecture ([64, 64] hidden units, tanh, the
//! residual AUVDepth observation of 15 and 3 actions, VecNormalize in front), with
//! deterministic pseudo-random weights. Included by the policy benches.

use auv_core::policy::{ActionMap, Activation, Bounds, Dense, Mlp, MlpPolicy, Normalization, Squash};

/// Uniform values in [-scale, scale) from a fixed LCG.
pub fn values(n: usize, scale: f64, seed: u64) -> Vec<f64> {
    let mut state = seed;
    (0..n)
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * scale
        })
        .collect()
}

/// An MLP policy `obs -> hidden... -> actions` with `activation` and PPO's clip (or SAC's squash).
pub fn policy(obs: usize, hidden: &[usize], actions: usize, activation: Activation, squash: bool) -> MlpPolicy {
    let mut widths = vec![obs];
    widths.extend_from_slice(hidden);
    widths.push(actions);
    let layers = widths
        .windows(2)
        .enumerate()
        .map(|(i, w)| {
            let act = if i + 2 == widths.len() {
                Activation::Identity
            } else {
                activation
            };
            let bound = 1.0 / (w[0] as f64).sqrt();
            Dense::new(
                values(w[0] * w[1], bound, 7 + i as u64),
                values(w[1], bound, 70 + i as u64),
                w[0],
                act,
            )
            .expect("valid layer")
        })
        .collect();
    let norm = Normalization::new(values(obs, 0.5, 1), &vec![0.8; obs], 1e-8, 10.0).expect("valid statistics");
    let (squash, bounds) = if squash {
        (Squash::Tanh, Bounds::Unscale)
    } else {
        (Squash::None, Bounds::Clip)
    };
    let map = ActionMap::new(None, squash, bounds, vec![-1.0; actions], vec![1.0; actions]).expect("valid bounds");
    MlpPolicy::new(Some(norm), Mlp::new(layers).expect("valid network"), map, "bench").expect("valid policy")
}
