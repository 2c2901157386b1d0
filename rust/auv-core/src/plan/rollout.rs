//! What the planner rolls out: anything that can be cloned and stepped by a normalized
//! action, several clones at once. Every env is one ([`Env`]); the tests add a toy.

use crate::error::CoreResult;
use crate::sim::simd::{Kernel, LANES};
use crate::sim::{Env, Task};
use crate::StepOutcome;

/// A system the planner can copy and step: a model of the env it plans for.
pub trait Rollout: Clone {
    /// Action length.
    fn action_dim(&self) -> usize;

    /// Steps each of `models` once by its action (normalized, in [-1, 1]); the outcome
    /// of each, in order. None of them may have ended.
    fn step_each(kernel: &Kernel, models: &mut [&mut Self], actions: &[&[f64]]) -> CoreResult<Vec<StepOutcome>>;
}

impl<T: Task> Rollout for Env<T> {
    fn action_dim(&self) -> usize {
        Env::action_dim(self)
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
