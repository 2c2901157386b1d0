//! The REMUS 100 AUV in the vertical plane (Paper A).

pub mod model;
pub mod params;

pub use model::{kinematics, kinematics_inverse, kinematics_rate, rotate_trig, RemusModel, RemusState};
pub use params::{PlantScales, RemusParams};
