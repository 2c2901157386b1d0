//! Sampling-based predictive control on clones of an env (uses `sim` only, like
//! `policy`): a receding-horizon planner over agent-rate actions, warm-started from its
//! previous plan, with every draw from its own seeded stream.
//!
//! Planning on exact clones of the env is hindsight: the clones draw the same
//! disturbance, noise and events as the env will, so the planned episode's J is an
//! achieved J of the env, replayable action by action, and bounds what any controller
//! could reach on that case (from above: a better planner can only lower it).
//!
//! Planning on [`causal`] models instead (the true vehicle and state, the external force
//! held at its latest estimate, no event to come) is the causal oracle: what a controller
//! that knew the vehicle, but not the future, could reach.

#[cfg(test)]
mod causal_tests;
pub mod config;
pub mod episode;
#[cfg(test)]
mod mpc_tests;
pub mod planner;
pub mod refine;
pub mod rollout;
#[cfg(test)]
mod tests;

pub use config::{Method, PlannerConfig};
pub use episode::{
    causal, causal_episode, hindsight, hindsight_episode, hindsight_episode_from, mpc_episode, nominal, plan_episode,
    HindsightSteps,
};
pub use planner::Planner;
pub use rollout::{PlannedEpisode, Rollout};
