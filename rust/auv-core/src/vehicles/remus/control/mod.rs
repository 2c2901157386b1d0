//! Classical controllers: baselines and the base of residual RL.

pub mod computed_torque;
pub mod dead_zone_compensator;
pub mod fuzzy;
pub mod gain;
pub mod lanes;
pub mod lyapunov;
pub mod paper_a;
pub mod pid;
pub mod trajectory_compensator;
pub mod update;

pub use paper_a::{BaseController, ControlTerms, DepthTarget, PaperAConfig, PaperAController};
