//! What a vehicle-and-task pair gives the generic env ([`super::env::Env`]): its
//! configuration, the closed loop of one episode, the residual mapping, the
//! observation, the named reward terms, the envelope and the task's own info fields.
//! The env owns the seeding, the substep loop, divergence, truncation, the reward on
//! divergence and the info fields every task shares ([`super::info::StepInfo`]).

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::config::TaskConfig;
use super::info::{TaskInfo, Value};
pub use super::objective::ObjectiveInputs;
use super::plant::Diverged;
use super::reward::RewardTerms;
use super::simd::Kernel;
use super::tally::{run_each, SubstepTally};
use super::timing::Timing;
use crate::error::CoreResult;

/// Largest action length of any env: actions live in fixed arrays of this length,
/// zero-padded past the env's `action_dim`.
pub const MAX_ACTION: usize = 8;

/// A normalized action in [-1, 1], zero-padded to [`MAX_ACTION`].
pub type Action = [f64; MAX_ACTION];

/// Why an episode terminated: a task's envelope violations plus divergence.
pub trait Termination: Copy + PartialEq + std::fmt::Debug + Send + Sync + Serialize + DeserializeOwned {
    /// The variant for a non-finite or runaway state.
    const DIVERGED: Self;
    /// The value of `info["termination"]`.
    fn as_str(&self) -> &'static str;
}

/// What one physics step of a closed loop reports to the env's step statistics and info.
pub trait StepRecord:
    Copy + Default + PartialEq + std::fmt::Debug + Send + Sync + Serialize + DeserializeOwned
{
    /// Disturbance held over the step (one entry per generalized force).
    fn disturbance(&self) -> &[f64];
    /// |command - previous command|_1: this step's share of the command total variation.
    fn command_change(&self) -> f64;
    /// Actuator channels whose command sat strictly inside the dead band.
    fn channels_in_band(&self) -> u32;
    /// What the actuators applied (after saturation and the dead zone), per channel.
    fn applied(&self) -> &[f64];
    /// |applied - previous applied|_1: this step's share of the applied total variation.
    fn applied_change(&self) -> f64;
    /// Visits the info fields of the command entering the actuators and of what they
    /// applied (zeros for the default record, the info after reset).
    fn command_fields(&self, f: &mut dyn FnMut(&str, Value<'_>));
}

/// One vehicle-and-task pair: the only code an env writes beyond its physics.
pub trait Task: Sized + 'static {
    /// The complete configuration (its JSON schema is the env's `config`).
    type Config: TaskConfig;
    /// The vehicle under its base controller for one episode.
    type Loop: Clone + std::fmt::Debug + Send + Sync + Serialize + DeserializeOwned;
    /// What the agent adds at every physics step.
    type Residual: Copy;
    /// What one physics step commanded and applied.
    type Record: StepRecord;
    /// Why an episode terminated.
    type Termination: Termination;
    /// The task's own fields of the info reported after reset and step (the Python
    /// `info` is [`super::info::StepInfo`] around them).
    type Info: TaskInfo;
    /// One physics step of a standalone closed-loop run ([`super::simulate::simulate`]).
    type Sample: Copy;

    /// The Gymnasium id, e.g. `"AUVDepth-v0"`.
    const ENV_ID: &'static str;

    /// The configuration of preset `scenario` with the JSON object `overrides` merged
    /// in, unknown keys rejected, validated ([`TaskConfig::resolve`]).
    fn resolve_config(scenario: &str, overrides: &str) -> CoreResult<Self::Config> {
        Self::Config::resolve(scenario, overrides)
    }
    /// Checks every value; the error names the first offending field.
    fn validate(cfg: &Self::Config) -> CoreResult<()> {
        cfg.validate()
    }
    /// Every observation component lies in [-clip, clip].
    fn observation_clip(cfg: &Self::Config) -> f64 {
        cfg.observation_clip()
    }
    /// Physics step, agent step and episode length.
    fn timing(cfg: &Self::Config) -> Timing {
        cfg.timing()
    }
    /// Action length.
    fn action_dim(cfg: &Self::Config) -> usize {
        cfg.action_dim()
    }
    /// Whether a base controller runs under the agent.
    fn has_base(cfg: &Self::Config) -> bool {
        cfg.has_base()
    }
    /// Length of one observation frame; the env's observation appends its
    /// `observation.history` of earlier frames ([`super::Env::observation_dim_of`]).
    fn observation_dim(cfg: &Self::Config) -> usize;
    /// Actuator channels counted by the dead-band fraction.
    fn dead_band_channels(cfg: &Self::Config) -> usize;

    /// The closed loop of episode seed `seed`: everything the episode draws, controller reset.
    fn episode(cfg: &Self::Config, seed: u64) -> CoreResult<Self::Loop>;
    /// The residual of a clipped action (the whole command without a base controller).
    fn residual(cfg: &Self::Config, action: &Action) -> Self::Residual;
    /// The residual of a standalone base-controller run.
    fn zero_residual(cfg: &Self::Config) -> Self::Residual;
    /// Once per agent step, before its physics steps: what `residual` sets in the loop
    /// for the whole agent step (the gains modes' schedule), so that [`Task::substep`]
    /// need not redo it at every physics step. The default: nothing.
    fn begin_agent_step(_lp: &mut Self::Loop, _residual: &Self::Residual) {}
    /// One physics step of the closed loop (after [`Task::begin_agent_step`]).
    fn substep(lp: &mut Self::Loop, residual: &Self::Residual) -> Result<Self::Record, Diverged>;
    /// Whether `cfg` runs on a lane kernel ([`Task::substeps_lanes`] stepping several
    /// loops at once with SIMD); `None` (the default): the scalar loop only.
    fn lane_kernel(_cfg: &Self::Config) -> Option<&'static str> {
        None
    }
    /// `substeps` physics steps of every loop (at most [`super::simd::LANES`]), each
    /// recorded in its tally exactly as the reference loop of [`Task::substep`] would
    /// (bit for bit), each stopped at its own divergence. The default is that loop.
    fn substeps_lanes(
        _kernel: &Kernel,
        loops: &mut [&mut Self::Loop],
        residuals: &[Self::Residual],
        substeps: usize,
        tallies: &mut [SubstepTally<Self::Record>],
    ) {
        run_each::<Self>(loops, residuals, substeps, tallies);
    }

    /// The configuration and loop a causal planner rolls out instead of this one: the
    /// true vehicle and state, sensors without noise to come, no event to come, and the
    /// external force held at `external` (one entry per generalized force), its
    /// estimate now; `None`
    /// (the default): the task has none.
    fn causal_model(_cfg: &Self::Config, _lp: &Self::Loop, _external: &[f64]) -> Option<(Self::Config, Self::Loop)> {
        None
    }

    /// The configuration and loop a model-predictive controller rolls out: the
    /// controller's nominal plant and dead zone at the measured state, no sensors, no
    /// external force, no event; `Ok(None)` (the default): the task has none.
    fn nominal_model(_cfg: &Self::Config, _lp: &Self::Loop) -> CoreResult<Option<(Self::Config, Self::Loop)>> {
        Ok(None)
    }

    /// Writes the normalized observation frame (length [`Task::observation_dim`]).
    fn observe(cfg: &Self::Config, lp: &Self::Loop, prev_action: &[f64], obs: &mut [f64]);
    /// The named reward terms of the state reached, with the agent's action and the previous one.
    fn reward(cfg: &Self::Config, lp: &Self::Loop, action: &[f64], prev_action: &[f64]) -> RewardTerms;
    /// The reward terms of a diverged step: every cost at its maximum.
    fn diverged_reward(cfg: &Self::Config) -> RewardTerms;
    /// With `reward.kind = "tracking-v1"`, what the benchmark objective needs of the
    /// state reached (the env then pays minus its increment, [`super::objective`]);
    /// `None` (the default): the shaped reward of [`Task::reward`].
    fn objective<'a>(_cfg: &'a Self::Config, _lp: &Self::Loop) -> Option<ObjectiveInputs<'a>> {
        None
    }
    /// The envelope violation of the state reached, if any.
    fn check_envelope(cfg: &Self::Config, lp: &Self::Loop) -> Option<Self::Termination>;

    /// The fields of [`Task::Loop`] that change during an episode, as slash-separated
    /// paths in its JSON form (`#` for any index); every other field is fixed by the
    /// configuration and the episode seed, so a restored state must keep it as drawn
    /// ([`super::restore`]).
    fn evolving(cfg: &Self::Config) -> Vec<String>;
    /// Physics steps the loop has run this episode.
    fn physics_steps(lp: &Self::Loop) -> u64;
    /// The invariants of a restored loop's evolving fields beyond their bounds (state
    /// within the divergence limit, caches consistent with the state they cache).
    fn check_restored(lp: &Self::Loop) -> CoreResult<()>;

    /// Simulated time of the state reached [s].
    fn time(lp: &Self::Loop) -> f64;
    /// The task's own info fields of the state reached (after reset and after every step).
    fn info(cfg: &Self::Config, lp: &Self::Loop) -> Self::Info;
    /// One standalone sample after a physics step.
    fn sample(lp: &Self::Loop, record: Self::Record) -> Self::Sample;
}
