//! Paper B's 4-DOF ROV (Bessa, Dutra, Kreuzer et al.): parameters, model, thruster
//! allocation and dead zones, the disturbance, the sensors, the events, the actuated plant and the SMC/AFSMC.

pub mod allocation;
pub mod control;
pub mod control_lanes;
pub mod disturbance;
pub mod events;
pub mod fuzzy;
pub mod lanes;
pub mod model;
pub mod params;
pub mod pid;
pub mod plant;
pub mod sea;
pub mod sensors;
pub mod sliding;
pub mod thrusters;
pub mod uncertainty;

pub use allocation::{Allocation, THRUSTERS};
pub use control::{RovBaseController, RovControlTerms, RovController, RovControllerConfig};
pub use model::{RovModel, RovState};
pub use params::{RovParams, RovScales};
