//! auv-core: the pure-Rust simulation core of auv-gym.
//!
//! Dependency direction, bottom to top: `integrate`, `rng`, `error` -> `remus`,
//! `actuator`, `disturbance`, `reference` -> `config` -> `depth` (the task and its
//! bookkeeping). Nothing here knows about Python.

pub mod actuator;
pub mod batch;
pub mod config;
pub mod control;
pub mod depth;
pub mod disturbance;
pub mod env;
pub mod error;
pub mod integrate;
pub mod reference;
pub mod remus;
pub mod rng;
pub mod rov;
pub mod sim;

pub use env::{EnvCore, StepOutcome};
pub use error::{CoreError, CoreResult};
