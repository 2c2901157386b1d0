//! What every environment offers the generic bookkeeping (the batch, autoreset):
//! reset and step writing observations into caller-owned buffers.

use crate::error::CoreResult;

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
    type Info: Copy + Send + Sync;

    /// Observation length.
    fn observation_dim(&self) -> usize;

    /// Action length.
    fn action_dim(&self) -> usize;

    /// Starts an episode; `Some(seed)` restarts the env's seed sequence first.
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> CoreResult<&Self::Info>;

    /// One agent step with a normalized action; writes the next observation.
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> CoreResult<(StepOutcome, &Self::Info)>;
}
