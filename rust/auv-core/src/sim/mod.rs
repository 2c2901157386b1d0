//! The env skeleton every vehicle-and-task pair plugs into: the [`Task`] trait, the
//! generic [`Env`] (reset, substep loop, divergence, truncation, reward terms, info),
//! standalone closed-loop runs, timing, reward terms and the info field table.

pub mod agent_lanes;
pub mod batch;
pub mod config;
pub mod env;
pub mod env_core;
mod exp_table;
#[cfg(test)]
mod history_tests;
pub mod hold;
pub mod info;
pub mod lane_exp;
pub mod lane_group;
pub mod objective;
pub mod outputs;
pub mod plant;
pub mod real;
pub mod record;
pub mod restore;
pub mod reward;
pub mod sections;
pub mod simd;
pub mod simulate;
pub mod tally;
pub mod task;
pub mod timing;

pub use config::TaskConfig;
pub use env::{Env, EnvInfo};
pub use hold::{Controller, ZeroOrderHold};
pub use info::{InfoFields, InfoLevel, StepInfo, TaskInfo, Value, LEAN_FIELDS};
pub use plant::Diverged;
pub use record::CommandRecord;
pub use reward::RewardTerms;
pub use sections::{EnvelopeSection, ObservationSection, RewardSection};
pub use simulate::simulate;
pub use tally::SubstepTally;
pub use task::{Action, StepRecord, Task, Termination, MAX_ACTION};
pub use timing::Timing;
