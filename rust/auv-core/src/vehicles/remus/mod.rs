//! The REMUS 100 AUV in the vertical plane (Paper A): coefficients, model, the
//! saturation and dead zone, the disturbance, the actuated plant and Paper A's controllers.

pub mod actuators;
pub mod control;
pub mod disturbance;
pub mod events;
pub mod lanes;
pub mod model;
pub mod params;
pub mod plant;
pub mod sea;
pub mod sensors;
pub mod uncertainty;

pub use model::{kinematics, kinematics_inverse, kinematics_rate, rotate_trig, RemusModel, RemusState};
pub use params::{PlantScales, RemusParams};
