//! The vehicles: model, actuators, disturbance, the actuated plant of one episode and
//! the controllers of each vehicle's paper. No task logic lives here.

pub mod remus;
pub mod rov;
