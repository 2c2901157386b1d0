//! What the planner rolls out: anything that can be cloned and stepped by a normalized
//! action, several clones at once. Every env is one ([`Env`]); the tests add a toy.

use crate::error::CoreResult;
use crate::sim::simd::{Kernel, LANES};
use crate::sim::{Env, Task};
use crate::StepOutcome;

/// The actions the planner applied and what the env paid for them.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedEpisode {
    /// Action length.
    pub action_dim: usize,
    /// One row of `action_dim` per agent step, each exact in float32.
    pub actions: Vec<f64>,
    /// The env's reward of each step.
    pub rewards: Vec<f64>,
    /// The episode ended inside the MDP (envelope left or diverged), not by its time limit.
    pub terminated: bool,
}

impl PlannedEpisode {
    /// The episode's return.
    pub fn total(&self) -> f64 {
        self.rewards.iter().sum()
    }
}

/// A system the planner can copy and step: a model of the env it plans for.
pub trait Rollout: Clone {
    /// Action length.
    fn action_dim(&self) -> usize;

    /// Whether a planner may plan on this system (by default it may).
    fn check_plannable(&self) -> CoreResult<()> {
        Ok(())
    }

    /// Steps each of `models` once by its action (normalized, in [-1, 1]); the outcome
    /// of each, in order. None of them may have ended.
    fn step_each(kernel: &Kernel, models: &mut [&mut Self], actions: &[&[f64]]) -> CoreResult<Vec<StepOutcome>>;
}

impl<T: Task> Rollout for Env<T> {
    fn action_dim(&self) -> usize {
        Env::action_dim(self)
    }

    /// Not where the env's base is the MPC: it plans at every step of every rollout
    /// itself, and a plan for its base would be replayed with the MPC on top.
    fn check_plannable(&self) -> CoreResult<()> {
        use crate::sim::TaskConfig;
        match self.config().mpc() {
            Some(_) => Err(crate::error::CoreError::config(
                "planner",
                "the env's base is the MPC (mpc is set); plan on an env without it",
            )),
            None => Ok(()),
        }
    }

    /// On the task's lane kernel where it has one (in groups of [`LANES`]), else one
    /// after the other: bit for bit what [`Env::step`] gives for each alone.
    fn step_each(kernel: &Kernel, models: &mut [&mut Self], actions: &[&[f64]]) -> CoreResult<Vec<StepOutcome>> {
        let dim = models.first().map_or(0, |m| m.observation_dim());
        let mut obs = vec![0.0; dim.max(1) * LANES];
        let mut out = Vec::with_capacity(models.len());
        for (group, acts) in models.chunks_mut(LANES).zip(actions.chunks(LANES)) {
            let mut views: Vec<&mut [f64]> = obs.chunks_mut(dim.max(1)).take(group.len()).collect();
            for r in Env::step_lanes(kernel, group, acts, &mut views) {
                out.push(r?);
            }
        }
        Ok(out)
    }
}

/// The return of each of `n` clones of `start`, clone `i` stepped by `action(i, k)` at
/// its `k`-th step until its episode ends or `steps` steps have run; the live clones
/// step together (in lane groups).
pub(super) fn returns<'a, M: Rollout>(
    kernel: &Kernel,
    start: &M,
    n: usize,
    steps: usize,
    action: impl Fn(usize, usize) -> &'a [f64],
) -> CoreResult<Vec<f64>> {
    let mut models: Vec<M> = vec![start.clone(); n];
    let mut live = vec![true; n];
    let mut value = vec![0.0; n];
    for k in 0..steps {
        let idx: Vec<usize> = (0..n).filter(|&i| live[i]).collect();
        if idx.is_empty() {
            break;
        }
        let mut refs: Vec<&mut M> = models
            .iter_mut()
            .zip(&live)
            .filter(|(_, l)| **l)
            .map(|(m, _)| m)
            .collect();
        let actions: Vec<&[f64]> = idx.iter().map(|&i| action(i, k)).collect();
        for (&i, o) in idx.iter().zip(M::step_each(kernel, &mut refs, &actions)?) {
            value[i] += o.reward;
            live[i] = !(o.terminated || o.truncated);
        }
    }
    Ok(value)
}

/// The rest of the episode of a copy of `env`, its action at each step from
/// `next(env now, step)`; with `keep`, also a copy of the env before each step.
pub(super) fn run_episode<M: Rollout>(
    kernel: &Kernel,
    env: &M,
    keep: bool,
    mut next: impl FnMut(&M, usize) -> CoreResult<Vec<f64>>,
) -> CoreResult<(Vec<M>, PlannedEpisode)> {
    let mut real = env.clone();
    let mut before = Vec::new();
    let mut ep = PlannedEpisode {
        action_dim: real.action_dim(),
        actions: Vec::new(),
        rewards: Vec::new(),
        terminated: false,
    };
    loop {
        let a = next(&real, ep.rewards.len())?;
        if keep {
            before.push(real.clone());
        }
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
