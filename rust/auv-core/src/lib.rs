//! auv-core: the pure-Rust simulation core of auv-gym.
//!
//! Dependency direction, bottom to top (each layer uses only those before it):
//! `error`, `integrate`, `rng`, `config` (JSON merge and checks) -> `sim` (the env
//! skeleton: the `Task` and `Controller` traits, the generic `Env`, batch, timing,
//! reward terms, info fields; nothing vehicle-specific) -> `processes` (reference
//! trajectories) -> `vehicles` (each vehicle's model, actuators, disturbance, plant
//! and its paper's controllers) -> `tasks` (each vehicle-and-task pair: config,
//! episode draw, closed loop, observation/reward/envelope, its `Task` impl).
//! `policy` runs an exported learned policy on any task's env, and `plan` the sampling
//! planner on clones of any task's env (both use `sim` only).
//! Nothing here knows about Python.

pub mod config;
pub mod control;
pub mod error;
pub mod integrate;
pub mod plan;
pub mod policy;
pub mod presets;
pub mod processes;
pub mod rng;
pub mod serde_array;
pub mod sim;
pub mod tasks;
pub mod vehicles;

pub use error::{CoreError, CoreResult};
pub use sim::batch;
pub use sim::env_core::{EnvCore, StepOutcome};
/// `AUVDepth-v0` (REMUS depth tracking).
pub use tasks::depth;
/// `AUVPitch-v0` (REMUS pitch tracking with the pitch moment).
pub use tasks::pitch;
/// `ROVPositioning-v0` (the ROV positioning task), by the env's Python name.
pub use tasks::positioning as rov;
