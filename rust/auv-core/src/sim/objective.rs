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

use super::task::MAX_ACTION;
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
}

/// What the tracking-v1 reward needs of a task at the end of an agent step.
#[derive(Debug, Clone, Copy)]
pub struct ObjectiveInputs<'a> {
    /// The objective's weights.
    pub weights: &'a TrackingRewardConfig,
    /// The tracking error the benchmark integrates (e.g. z_d - z) [m].
    pub error: f64,
    /// The error charged per second left after a termination [m].
    pub error_bound: f64,
    /// Per applied channel, the force that counts as 1 in the effort (the actuator
    /// limits where they apply); entries past the record's channels are unused.
    pub effort_scale: [f64; MAX_ACTION],
}

/// What the generic env measured over one agent step.
#[derive(Debug, Clone, Copy)]
pub struct StepMeasures<'a> {
    /// Agent step [s].
    pub dt: f64,
    /// Variation of the applied force over the step's physics steps.
    pub applied_tv: f64,
    /// The applied force at the end of the step, per channel.
    pub applied: &'a [f64],
    /// Episode time left after a termination [s] (0 otherwise).
    pub remaining: f64,
}

impl ObjectiveInputs<'_> {
    /// The weighted costs of one agent step, in the order [tracking, tv, effort,
    /// termination]: |e| dt, tv_weight x applied TV, effort_weight x |applied/scale|^2 dt,
    /// and the time left after a termination charged at `error_bound`.
    pub fn costs(&self, m: &StepMeasures<'_>) -> [f64; 4] {
        let effort: f64 = m
            .applied
            .iter()
            .zip(&self.effort_scale)
            .map(|(t, s)| (t / s) * (t / s))
            .sum();
        [
            self.error.abs() * m.dt,
            self.weights.tv_weight * m.applied_tv,
            self.weights.effort_weight * effort * m.dt,
            self.error_bound * m.remaining,
        ]
    }
}

/// The info keys of the `"tracking-v1"` reward terms, in the order of [`TrackingRewardConfig::costs`].
pub const TRACKING_REWARD_TERMS: [&str; 4] = ["reward_tracking", "reward_tv", "reward_effort", "reward_termination"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn costs_are_the_objective_increments() {
        let weights = TrackingRewardConfig::default();
        let mut effort_scale = [1.0; MAX_ACTION];
        effort_scale[..2].copy_from_slice(&[100.0, 1000.0]);
        let o = ObjectiveInputs {
            weights: &weights,
            error: -0.2,
            error_bound: 10.0,
            effort_scale,
        };
        let m = StepMeasures {
            dt: 0.05,
            applied_tv: 30.0,
            applied: &[10.0, -100.0],
            remaining: 0.0,
        };
        let c = o.costs(&m);
        assert_eq!(c[0], 0.2 * 0.05);
        assert_eq!(c[1], 1e-4 * 30.0);
        assert!((c[2] - 0.1 * (0.01 + 0.01) * 0.05).abs() < 1e-18);
        assert_eq!(c[3], 0.0);
        let end = o.costs(&StepMeasures { remaining: 2.5, ..m });
        assert_eq!(end[3], 25.0);
    }

    #[test]
    fn kinds_have_versioned_names() {
        assert_eq!(serde_json::to_string(&RewardKind::ShapedV0).unwrap(), "\"shaped-v0\"");
        let k: RewardKind = serde_json::from_str("\"tracking-v1\"").unwrap();
        assert_eq!(k, RewardKind::TrackingV1);
    }
}
