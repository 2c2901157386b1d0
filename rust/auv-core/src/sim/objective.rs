//! The benchmark objective as a reward (`reward.kind = "tracking-v1"`): the episode
//! return is minus the objective the comparison reports,
//!
//! `J = IAE + tv_weight * TV + effort_weight * E  (+ the termination charge)`,
//!
//! with IAE the rectangle sum of |e| over agent steps [m s] (e: the task's tracking
//! error, e.g. z_d - z, or the position error norm plus yaw_weight |yaw error|), TV
//! the total variation of the applied force at the physics rate [N], and E the
//! rectangle sum of |tau_applied / effort_scale|^2 [s]. Every term acts on what
//! reaches the plant (after saturation and the dead zone), never on the agent's
//! action, so a residual that lowers the objective is never charged for its size.
//! A terminated episode is charged the rest of its time at the envelope's error
//! bound, so ending early never pays. `"shaped-v0"` is the reward of v0 (1 minus
//! weighted costs in [0, 1]), kept to reproduce its results.

use serde::{Deserialize, Serialize};

use crate::config::check_non_negative;
use crate::error::CoreResult;

/// Which reward an env pays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RewardKind {
    /// 1 minus weighted costs in [0, 1], charging the action's own size (v0).
    #[serde(rename = "shaped-v0")]
    ShapedV0,
    /// Minus the benchmark objective's increment (this module).
    #[serde(rename = "tracking-v1")]
    TrackingV1,
}

/// Weights of the objective `J`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingRewardConfig {
    /// Weight of the applied force's total variation [m s / N]. Default 1e-4.
    pub tv_weight: f64,
    /// Weight of E, the integral of |tau_applied / effort_scale|^2 [m]. Default 0.1.
    pub effort_weight: f64,
}

impl Default for TrackingRewardConfig {
    fn default() -> Self {
        Self {
            tv_weight: 1e-4,
            effort_weight: 0.1,
        }
    }
}

impl TrackingRewardConfig {
    /// Rejects negative or non-finite weights (fields `<prefix>tv_weight`, ...).
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        check_non_negative(&format!("{prefix}tv_weight"), &[self.tv_weight])?;
        check_non_negative(&format!("{prefix}effort_weight"), &[self.effort_weight])
    }

    /// The weighted costs of one agent step of length `dt` [s], in the order
    /// [tracking, tv, effort, termination]: `error` the step's tracking error at its
    /// end, `applied_tv` the applied force's variation over its physics steps,
    /// `applied` the applied force at its end with per-channel `scale`, and
    /// `remaining` the episode time left after a termination [s] (0 otherwise)
    /// charged at `error_bound`.
    pub fn costs(
        &self,
        dt: f64,
        error: f64,
        applied_tv: f64,
        applied: &[f64],
        scale: &[f64],
        remaining: f64,
        error_bound: f64,
    ) -> [f64; 4] {
        let effort: f64 = applied.iter().zip(scale).map(|(t, s)| (t / s) * (t / s)).sum();
        [
            error.abs() * dt,
            self.tv_weight * applied_tv,
            self.effort_weight * effort * dt,
            error_bound * remaining,
        ]
    }
}

/// The reward terms' names of `"tracking-v1"`, as `reward_<name>` in info.
pub const TRACKING_TERMS: [&str; 4] = ["tracking", "tv", "effort", "termination"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn costs_are_the_objective_increments() {
        let cfg = TrackingRewardConfig::default();
        let c = cfg.costs(0.05, -0.2, 30.0, &[10.0, -100.0], &[100.0, 1000.0], 0.0, 10.0);
        assert_eq!(c[0], 0.2 * 0.05);
        assert_eq!(c[1], 1e-4 * 30.0);
        assert!((c[2] - 0.1 * (0.01 + 0.01) * 0.05).abs() < 1e-18);
        assert_eq!(c[3], 0.0);
        let end = cfg.costs(0.05, 0.0, 0.0, &[0.0], &[1.0], 2.5, 10.0);
        assert_eq!(end[3], 25.0);
    }

    #[test]
    fn kinds_have_versioned_names() {
        assert_eq!(serde_json::to_string(&RewardKind::ShapedV0).unwrap(), "\"shaped-v0\"");
        let k: RewardKind = serde_json::from_str("\"tracking-v1\"").unwrap();
        assert_eq!(k, RewardKind::TrackingV1);
    }
}
