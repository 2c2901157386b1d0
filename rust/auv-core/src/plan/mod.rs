//! Sampling-based predictive control on clones of an env (uses `sim` only, like
//! `policy`): a receding-horizon planner over agent-rate actions, warm-started from its
//! previous plan, with every draw from its own seeded stream.
//!
//! Planning on exact clones of the env is hindsight: the clones draw the same
//! disturbance, noise and events as the env will, so the planned episode's J is an
//! achieved J of the env, replayable action by action, and bounds what any controller
//! could reach on that case (from above: a better planner can only lower it).

pub mod config;
pub mod episode;
pub mod planner;
pub mod refine;
pub mod rollout;
#[cfg(test)]
mod tests;

pub use config::{Method, PlannerConfig};
pub use episode::{hindsight_episode, plan_episode, HindsightSteps};
pub use planner::Planner;
pub use rollout::{PlannedEpisode, Rollout};
