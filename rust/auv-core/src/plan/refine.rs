//! Whole-episode refinement of a planned action sequence, for the hindsight bound: a
//! window of the sequence at a time is perturbed and every candidate is rolled out to
//! the episode's end from a saved copy of the env, so a change is kept only if the
//! whole episode's return rises. The result is never worse than its start.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::PlannerConfig;
use super::episode::PlannedEpisode;
use super::planner::perturb;
use super::rollout::Rollout;
use crate::error::CoreResult;
use crate::sim::simd::Kernel;

/// The episode of `env` under `actions` (rows of `d`; past their end the last row is
/// held): the env before each step, and the episode.
fn replay<M: Rollout>(kernel: &Kernel, env: &M, actions: &[f64], d: usize) -> CoreResult<(Vec<M>, PlannedEpisode)> {
    let mut real = env.clone();
    let mut before = Vec::new();
    let mut ep = PlannedEpisode {
        action_dim: d,
        actions: Vec::new(),
        rewards: Vec::new(),
        terminated: false,
    };
    loop {
        let a = row(actions, d, ep.rewards.len()).to_vec();
        before.push(real.clone());
        let out = M::step_each(kernel, &mut [&mut real], &[&a])?;
        let Some(o) = out.first() else { break };
        ep.actions.extend_from_slice(&a);
        ep.rewards.push(o.reward);
        if o.terminated || o.truncated {
            ep.terminated = o.terminated;
            break;
        }
    }
    Ok((before, ep))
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
    let d = env.action_dim();
    Ok(replay(&Kernel::detect(), env, &[], d)?.1)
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
            if let Some(i) = best.filter(|&i| values[i] > tail) {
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
/// from `w` on of `actions`), from `at` (the env before step `w`), in lane groups.
fn tails<M: Rollout>(
    kernel: &Kernel,
    at: &M,
    actions: &[f64],
    w: usize,
    windows: &[Vec<f64>],
    d: usize,
) -> CoreResult<Vec<f64>> {
    let n = windows.len();
    let mut models: Vec<M> = vec![at.clone(); n];
    let mut live = vec![true; n];
    let mut value = vec![0.0; n];
    let mut k = w;
    loop {
        let idx: Vec<usize> = (0..n).filter(|&i| live[i]).collect();
        if idx.is_empty() {
            return Ok(value);
        }
        let mut refs: Vec<&mut M> = models
            .iter_mut()
            .zip(&live)
            .filter(|(_, l)| **l)
            .map(|(m, _)| m)
            .collect();
        let acts: Vec<&[f64]> = idx
            .iter()
            .map(|&i| {
                let win = &windows[i];
                let j = k - w;
                if (j + 1) * d <= win.len() {
                    &win[j * d..(j + 1) * d]
                } else {
                    row(actions, d, k)
                }
            })
            .collect();
        let out = M::step_each(kernel, &mut refs, &acts)?;
        for (&i, o) in idx.iter().zip(out) {
            value[i] += o.reward;
            live[i] = !(o.terminated || o.truncated);
        }
        k += 1;
    }
}
