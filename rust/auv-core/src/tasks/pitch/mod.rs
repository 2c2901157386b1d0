//! `AUVPitch-v0`: the REMUS (`vehicles::remus`) tracking a pitch reference with its
//! pitch moment alone, through the same saturation, dead zone and disturbance as
//! `AUVDepth-v0`. Written only against the skeleton: config, closed loop, task.

pub mod closed_loop;
pub mod config;
pub mod env;

pub use closed_loop::{PitchLoop, PitchRecord, PitchSample};
pub use config::{resolve_config, PitchConfig, Scenario};
pub use env::{PitchEnv, PitchFields, PitchInfo, PitchTask, Termination};
