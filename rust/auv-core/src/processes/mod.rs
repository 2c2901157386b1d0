//! Time processes an episode draws from its seed: reference trajectories.

pub mod depth_reference;
pub mod pitch_reference;
pub mod pose_reference;
