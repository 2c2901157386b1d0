//! What every environment offers the generic bookkeeping (the batch, autoreset):
//! reset and step writing observations into caller-owned buffers.

use crate::error::{CoreError, CoreResult};
use crate::sim::info::InfoFields;
use crate::sim::simd::Kernel;

/// The outcome of one agent step (the observation is written separately).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepOutcome {
    /// Reward of the step.
    pub reward: f64,
    /// The episode ended inside the MDP (envelope left or diverged).
    pub terminated: bool,
    /// The episode reached its time limit.
    pub truncated: bool,
}

/// A single environment as the batch sees it.
pub trait EnvCore: Clone + Send {
    /// Physical quantities reported after reset and step.
    type Info: Copy + Send + Sync + InfoFields;

    /// Whether a base controller runs under the agent (its info fields are reported).
    fn has_base(&self) -> bool;

    /// An info with the fields of `like` and zero values (for envs without one).
    fn empty_info(like: &Self::Info) -> Self::Info;

    /// Observation length.
    fn observation_dim(&self) -> usize;

    /// Action length.
    fn action_dim(&self) -> usize;

    /// Starts an episode; `Some(seed)` restarts the env's seed sequence first.
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> CoreResult<&Self::Info>;

    /// One agent step with a normalized action; writes the next observation.
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> CoreResult<(StepOutcome, &Self::Info)>;

    /// The info of the latest reset or step (`None` before the first reset).
    fn info(&self) -> Option<&Self::Info>;

    /// Every observation component lies in [-clip, clip].
    fn observation_clip(&self) -> f64;

    /// Checks an env restored from a saved state against what its configuration and
    /// episode seed determine ([`crate::sim::restore`]); the error names the field.
    fn check_restored(&self) -> CoreResult<()>;

    /// The lane kernel [`EnvCore::step_lanes`] uses for this env, if any.
    fn lane_kernel(&self) -> Option<&'static str> {
        None
    }

    /// Steps several envs at once under `kernel` (each exactly as [`EnvCore::step`]
    /// would); the default steps them one after the other.
    fn step_lanes(
        _kernel: &Kernel,
        envs: &mut [&mut Self],
        actions: &[&[f64]],
        obs: &mut [&mut [f64]],
    ) -> Vec<CoreResult<StepOutcome>> {
        envs.iter_mut()
            .zip(actions)
            .zip(obs.iter_mut())
            .map(|((env, a), o)| env.step(a, o).map(|(out, _)| out))
            .collect()
    }
}

/// Checks an action's length and finiteness, clips it to [-1, 1] and pads it with
/// zeros to `N` (envs keep actions in fixed arrays of their largest action length).
pub fn parse_action<const N: usize>(action: &[f64], n: usize) -> CoreResult<[f64; N]> {
    if action.len() != n || n > N {
        return Err(CoreError::Action {
            reason: format!("expected {n} components, got {}", action.len()),
        });
    }
    let mut out = [0.0; N];
    for (i, (&a, slot)) in action.iter().zip(out.iter_mut()).enumerate() {
        if !a.is_finite() {
            return Err(CoreError::Action {
                reason: format!("action[{i}] is {a}; actions must be finite"),
            });
        }
        *slot = a.clamp(-1.0, 1.0);
    }
    Ok(out)
}

/// Checks that a caller's observation buffer has the env's length.
pub fn check_obs_len(obs: &[f64], n: usize) -> CoreResult<()> {
    if obs.len() != n {
        return Err(CoreError::config(
            "observation",
            format!("buffer must have length {n}, got {}", obs.len()),
        ));
    }
    Ok(())
}

/// Checks that a new configuration keeps an env's (observation, action) lengths, so
/// spaces built from the old one stay valid.
pub fn check_same_spaces(current: (usize, usize), new: (usize, usize)) -> CoreResult<()> {
    if current != new {
        return Err(CoreError::config(
            "options.config",
            format!(
                "would change the observation/action lengths from {current:?} to {new:?}; \
                 build a new env for that (gymnasium.make)"
            ),
        ));
    }
    Ok(())
}
