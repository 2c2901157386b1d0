//! `ROVPositioning-v0`: Paper B's ROV (`vehicles::rov`) tracking a pose reference.
//! The vehicle's types are re-exported here so the env reads as one module.

pub mod closed_loop;
pub mod config;
pub mod env;
pub mod episode;
pub mod task;
pub mod task_config;

#[cfg(test)]
mod acceptance;

pub use crate::processes::pose_reference::{Blend, RovRefPoint, RovReference, RovReferenceConfig, RovReferenceKind};
pub use crate::vehicles::rov::allocation::{Allocation, THRUSTERS};
pub use crate::vehicles::rov::control::{RovBaseController, RovControlTerms, RovController, RovControllerConfig};
pub use crate::vehicles::rov::disturbance::{RovDisturbanceConfig, RovDisturbanceKind};
pub use crate::vehicles::rov::model::{RovModel, RovState};
pub use crate::vehicles::rov::params::{RovParams, RovScales};
pub use crate::vehicles::rov::thrusters::{
    map_generalized_force, ThrusterConfig, ThrusterDeadZone, ThrusterDeadZoneConfig,
};
pub use crate::vehicles::rov::uncertainty::UncertaintyConfig;
pub use closed_loop::{simulate, ClosedLoop, Residual, Sample, SubstepRecord};
pub use config::{resolve_config, InitialConfig, RovConfig, Scenario};
pub use env::{RovEnv, RovFields, RovInfo, RovTask};
pub use task::Termination;
pub use task_config::{ActionConfig, ActionMode, EnvelopeConfig, ObservationConfig, ResidualConfig, RewardConfig};
