//! Vehicle-and-task pairs on the env skeleton: each folder holds the config (JSON
//! schema and presets), the episode draw, the closed loop, the task's observation,
//! reward terms and envelope, and its `sim::Task` impl (`env.rs`).

pub mod depth;
pub mod pitch;
pub mod positioning;
