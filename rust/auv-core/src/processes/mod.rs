//! Time processes an episode draws from its seed, written once for any vehicle:
//! reference trajectories, the disturbance, the actuator nonlinearities, the
//! sensors, unannounced events, waves and currents (generic over the channel count).

pub mod actuator_dynamics;
pub mod actuators;
pub mod current;
pub mod depth_reference;
pub mod disturbance;
pub mod events;
pub mod pitch_reference;
pub mod pose_reference;
pub mod sensing;
pub mod waves;
