//! Whole-episode refinement of a planned action sequence, for the hindsight bound: a
//! window of the sequence at a time is perturbed and every candidate is rolled out to
//! the episode's end from a saved copy of the env, so a change is kept only if the
//! whole episode's return rises. The result is never worse than its start.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::PlannerConfig;
use super::planner::perturb;
use super::rollout::{PlannedEpisode, Rollout};
use crate::error::{CoreError, CoreResult};
use crate::sim::simd::Kernel;

/// The episode of `env` under `actions` (rows of `d`; past their end the last row is
/// held): the env before each step, and the episode.
fn replay<M: Rollout>(kernel: &Kernel, env: &M, actions: &[f64], d: usize) -> CoreResult<(Vec<M>, PlannedEpisode)> {
    super::rollout::run_episode(kernel, env, true, |_, k| Ok(row(actions, d, k).to_vec()))
}

/// Row `k` of `actions`, or its last row past the end (zeros when empty).
fn row(actions: &[f64], d: usize, k: usize) -> &[f64] {
    const ZEROS: [f64; crate::sim::MAX_ACTION] = [0.0; crate::sim::MAX_ACTION];
    let n = actions.len() / d;
    if n == 0 {
        &ZEROS[..d]
    } else {
        let k = k.min(n - 1);
        &actions[k * d..(k + 1) * d]
    }
}

/// The episode of `env` with all-zero actions (on a residual env: the base alone).
pub fn zero_episode<M: Rollout>(env: &M) -> CoreResult<PlannedEpisode> {
    let zeros = vec![0.0; env.action_dim()];
    Ok(super::rollout::run_episode(&Kernel::detect(), env, false, |_, _| Ok(zeros.clone()))?.1)
}

/// The episode of `env` under the given `actions` (rows of the action length; past
/// their end the last row is held), each checked (finite, in [-1, 1], at least one
/// row) and rounded to float32.
pub fn given_episode<M: Rollout>(env: &M, actions: &[f64]) -> CoreResult<PlannedEpisode> {
    let d = env.action_dim();
    if actions.is_empty() || !actions.len().is_multiple_of(d) {
        return Err(CoreError::config(
            "start",
            format!(
                "has {} values; it must be one or more rows of {d} actions",
                actions.len()
            ),
        ));
    }
    if let Some((i, v)) = actions
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && v.abs() <= 1.0))
    {
        return Err(CoreError::config(
            "start",
            format!("row {} holds {v}; every action must be finite, in [-1, 1]", i / d),
        ));
    }
    // Rounded to float32, as every planned action is, so a replay through the Python env holds.
    let actions: Vec<f64> = actions.iter().map(|&v| super::planner::exact_f32(v)).collect();
    let next = |_: &M, k: usize| Ok(row(&actions, d, k).to_vec());
    Ok(super::rollout::run_episode(&Kernel::detect(), env, false, next)?.1)
}

/// `cfg.refine_passes` passes over the episode in windows of `cfg.horizon` steps, each
/// window trying `cfg.refine_samples` perturbations (`cfg.noise`, `cfg.knot_spacing`)
/// on the whole remaining episode. Seeded by `cfg.seed` (its own stream).
pub fn refine_episode<M: Rollout>(env: &M, start: &PlannedEpisode, cfg: &PlannerConfig) -> CoreResult<PlannedEpisode> {
    cfg.validate()?;
    let kernel = Kernel::detect();
    let d = env.action_dim();
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x5eed_f1e5);
    let (mut before, mut ep) = replay(&kernel, env, &start.actions, d)?;
    for _ in 0..cfg.refine_passes {
        let mut w = 0;
        while w < ep.rewards.len() {
            let window_end = (w + cfg.horizon).min(ep.rewards.len());
            let mean = &ep.actions[w * d..window_end * d];
            let spread = vec![cfg.noise; mean.len()];
            let windows: Vec<Vec<f64>> = (0..cfg.refine_samples)
                .map(|_| perturb(&mut rng, mean, &spread, d, cfg.knot_spacing))
                .collect();
            let tail: f64 = ep.rewards[w..].iter().sum();
            let values = tails(&kernel, &before[w], &ep.actions, w, &windows, d)?;
            let best = (0..values.len()).fold(None, |b: Option<usize>, i| match b {
                Some(j) if values[j] >= values[i] => Some(j),
                _ => Some(i),
            });
            // A gain above rounding only, so the episode's return (summed in another
            // order) rises too.
            let margin = 1e-12 * tail.abs().max(1.0);
            if let Some(i) = best.filter(|&i| values[i] > tail + margin) {
                let mut actions = ep.actions.clone();
                actions[w * d..window_end * d].copy_from_slice(&windows[i]);
                let (b, e) = replay(&kernel, &before[w], &actions[w * d..], d)?;
                before.truncate(w);
                before.extend(b);
                ep.actions.truncate(w * d);
                ep.actions.extend(e.actions);
                ep.rewards.truncate(w);
                ep.rewards.extend(e.rewards);
                ep.terminated = e.terminated;
            }
            w = window_end;
        }
    }
    Ok(ep)
}

/// The return from step `w` to the episode's end of each window (replacing the rows
/// from `w` on of `actions`), from `at` (the env before step `w`).
fn tails<M: Rollout>(
    kernel: &Kernel,
    at: &M,
    actions: &[f64],
    w: usize,
    windows: &[Vec<f64>],
    d: usize,
) -> CoreResult<Vec<f64>> {
    super::rollout::returns(kernel, at, windows.len(), usize::MAX, |i, j| {
        let win = &windows[i];
        if (j + 1) * d <= win.len() {
            &win[j * d..(j + 1) * d]
        } else {
            row(actions, d, w + j)
        }
    })
}
