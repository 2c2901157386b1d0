//! `AUVDepth-v0`: REMUS depth tracking with dead zones and disturbances.

pub mod closed_loop;
pub mod config;
pub mod env;
pub mod episode;
pub mod task;

pub use closed_loop::{simulate, ClosedLoop, Sample};
#[allow(deprecated)]
pub use config::ResidualMode;
pub use config::{resolve_config, ActionMode, DepthConfig, Scenario};
pub use env::{DepthEnv, DepthFields, DepthInfo, DepthTask};
pub use task::Termination;
