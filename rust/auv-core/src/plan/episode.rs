//! A whole episode under the planner: at every agent step it plans on a model of the
//! env (what the planner knows), and the first action is applied to the env itself.

use super::config::PlannerConfig;
use super::planner::Planner;
use super::rollout::{PlannedEpisode, Rollout};
use crate::error::CoreResult;
use crate::sim::simd::Kernel;

/// Runs the rest of the episode of a copy of `env` (reset, not ended): the planner acts
/// on `model_of(env now)` at each step. `model_of = Clone::clone` is hindsight (the
/// model is the env, future draws included).
pub fn plan_episode<M: Rollout>(
    env: &M,
    cfg: &PlannerConfig,
    model_of: impl Fn(&M) -> M,
) -> CoreResult<PlannedEpisode> {
    let mut planner = Planner::new(cfg.clone(), env.action_dim())?;
    let run = super::rollout::run_episode(&Kernel::detect(), env, false, |now, _| planner.act(&model_of(now)))?;
    Ok(run.1)
}

/// What [`hindsight_episode`] started from, and the returns along the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HindsightSteps {
    /// The receding-horizon planner's episode.
    pub receding: f64,
    /// All-zero actions (on a residual env: the base alone).
    pub zero: f64,
    /// After the refinement of the better of the two.
    pub refined: f64,
}

/// The hindsight bound's episode of a copy of `env`: the receding-horizon planner on
/// exact clones, or the all-zero episode where that is better, refined on the whole
/// episode ([`super::refine::refine_episode`]); never worse than the all-zero episode.
pub fn hindsight_episode<M: Rollout>(env: &M, cfg: &PlannerConfig) -> CoreResult<(PlannedEpisode, HindsightSteps)> {
    let receding = plan_episode(env, cfg, Clone::clone)?;
    let zero = super::refine::zero_episode(env)?;
    let start = if receding.total() >= zero.total() {
        &receding
    } else {
        &zero
    };
    let refined = super::refine::refine_episode(env, start, cfg)?;
    let steps = HindsightSteps {
        receding: receding.total(),
        zero: zero.total(),
        refined: refined.total(),
    };
    Ok((refined, steps))
}
