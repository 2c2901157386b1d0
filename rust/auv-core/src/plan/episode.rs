//! A whole episode under the planner: at every agent step it plans on a model of the
//! env (what the planner knows), and the first action is applied to the env itself.

use super::config::PlannerConfig;
use super::planner::Planner;
use super::rollout::{PlannedEpisode, Rollout};
use crate::error::CoreResult;
use crate::sim::simd::Kernel;
use crate::sim::{Env, Task};

/// Runs the rest of the episode of a copy of `env` (reset, not ended): the planner acts
/// on `model_of(env now)` at each step. `model_of = hindsight` is hindsight (the
/// model is the env, future draws included); [`causal`] knows no future.
pub fn plan_episode<M: Rollout>(
    env: &M,
    cfg: &PlannerConfig,
    model_of: impl Fn(&M) -> CoreResult<M>,
) -> CoreResult<PlannedEpisode> {
    env.check_plannable()?;
    let mut planner = Planner::new(cfg.clone(), env.action_dim())?;
    let run = super::rollout::run_episode(&Kernel::detect(), env, false, |now, _| planner.act(&model_of(now)?))?;
    Ok(run.1)
}

/// The hindsight model: an exact clone of the env, which draws what the env will draw.
pub fn hindsight<M: Rollout>(env: &M) -> CoreResult<M> {
    Ok(env.clone())
}

/// The causal model ([`Env::causal_model`]): the true vehicle and state, the external
/// force held at its latest estimate, no sensor noise or event to come.
pub fn causal<T: Task>(env: &Env<T>) -> CoreResult<Env<T>> {
    env.causal_model()
}

/// The model-predictive controller's model ([`Env::nominal_model`]): the controller's
/// nominal plant and dead zone at the measured state, no external force or event.
pub fn nominal<T: Task>(env: &Env<T>) -> CoreResult<Env<T>> {
    env.nominal_model()
}

/// The model-predictive controller's episode of a copy of `env`: the receding-horizon
/// planner on [`nominal`] models. A causal controller: it knows what every baseline
/// knows (the nominal parameters and the measurements), and no future.
pub fn mpc_episode<T: Task>(env: &Env<T>, cfg: &PlannerConfig) -> CoreResult<PlannedEpisode> {
    plan_episode(env, cfg, nominal)
}

/// The causal oracle's episode of a copy of `env`: the receding-horizon planner on
/// [`causal`] models. It knows the vehicle but not the future, so unlike the
/// hindsight bound it can end above the base (it is not refined on the episode).
pub fn causal_episode<T: Task>(env: &Env<T>, cfg: &PlannerConfig) -> CoreResult<PlannedEpisode> {
    plan_episode(env, cfg, causal)
}

/// What [`hindsight_episode`] started from, and the returns along the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HindsightSteps {
    /// The receding-horizon planner's episode.
    pub receding: f64,
    /// All-zero actions (on a residual env: the base alone).
    pub zero: f64,
    /// The given start's episode, if one was given ([`hindsight_episode_from`]).
    pub given: Option<f64>,
    /// After the refinement of the best of them.
    pub refined: f64,
}

/// The hindsight bound's episode of a copy of `env`: the receding-horizon planner on
/// exact clones, or the all-zero episode where that is better, refined on the whole
/// episode ([`super::refine::refine_episode`]); never worse than the all-zero episode.
pub fn hindsight_episode<M: Rollout>(env: &M, cfg: &PlannerConfig) -> CoreResult<(PlannedEpisode, HindsightSteps)> {
    hindsight_episode_from(env, cfg, None)
}

/// [`hindsight_episode`] with `given` (rows of the action length, each in [-1, 1]; past
/// their end the last row is held) as a further start, such as the causal oracle's
/// actions: where it is better than the others, it is refined too and the better of
/// the two refinements kept (a refinement is local: a better start can end worse), so
/// the bound is never worse than the episode `given` gives, nor than without it.
pub fn hindsight_episode_from<M: Rollout>(
    env: &M,
    cfg: &PlannerConfig,
    given: Option<&[f64]>,
) -> CoreResult<(PlannedEpisode, HindsightSteps)> {
    env.check_plannable()?;
    let given = given.map(|a| super::refine::given_episode(env, a)).transpose()?;
    let receding = plan_episode(env, cfg, hindsight)?;
    let zero = super::refine::zero_episode(env)?;
    let start = if receding.total() >= zero.total() {
        &receding
    } else {
        &zero
    };
    let mut refined = super::refine::refine_episode(env, start, cfg)?;
    if let Some(g) = given.as_ref().filter(|g| g.total() > start.total()) {
        let from_given = super::refine::refine_episode(env, g, cfg)?;
        if from_given.total() > refined.total() {
            refined = from_given;
        }
    }
    let steps = HindsightSteps {
        receding: receding.total(),
        zero: zero.total(),
        given: given.as_ref().map(PlannedEpisode::total),
        refined: refined.total(),
    };
    Ok((refined, steps))
}
