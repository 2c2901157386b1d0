//! `ROVPositioning`: Paper B's 4-DOF ROV (Bessa, Dutra, Kreuzer et al.) with eight
//! dead-zone thrusters, its SMC and AFSMC controllers, and the positioning task.

pub mod allocation;
pub mod closed_loop;
pub mod config;
pub mod control;
pub mod disturbance;
pub mod env;
pub mod episode;
pub mod fuzzy;
pub mod model;
pub mod params;
pub mod plant;
pub mod reference;
pub mod task;
pub mod task_config;
pub mod thrusters;

#[cfg(test)]
mod acceptance;

pub use allocation::{Allocation, THRUSTERS};
pub use closed_loop::{simulate, ClosedLoop, Residual, Sample, SubstepRecord};
pub use config::{resolve_config, InitialConfig, RovConfig, Scenario, UncertaintyConfig};
pub use control::{RovBaseController, RovControlTerms, RovController, RovControllerConfig};
pub use disturbance::{RovDisturbanceConfig, RovDisturbanceKind};
pub use env::{RovEnv, RovInfo, RovTask};
pub use model::{RovModel, RovState};
pub use params::{RovParams, RovScales};
pub use reference::{Blend, RovRefPoint, RovReference, RovReferenceConfig, RovReferenceKind};
pub use task::Termination;
pub use task_config::{ActionConfig, ActionMode, EnvelopeConfig, ObservationConfig, ResidualConfig, RewardConfig};
pub use thrusters::{map_generalized_force, ThrusterConfig, ThrusterDeadZone, ThrusterDeadZoneConfig};
