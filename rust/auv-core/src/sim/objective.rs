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
//!
//! `"tracking-v2"` scores every controlled degree of freedom: it adds the attitude
//! error's IAE, `attitude_weight * sum |a| dt` with a the task's attitude error (the
//! AUV's pitch; the ROV's 4 DOF have none beyond the yaw already in e, so its a is 0),
//! and charges a termination at the envelope's error bound plus the attitude limit.
//! `attitude_limit` is also the success criterion's bound on |a| (evaluated in Python).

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
    /// Minus the increment of the objective with the attitude error (this module).
    #[serde(rename = "tracking-v2")]
    TrackingV2,
}

impl RewardKind {
    /// Whether the env pays minus a benchmark objective (tracking-v1 or -v2).
    pub fn is_objective(self) -> bool {
        matches!(self, Self::TrackingV1 | Self::TrackingV2)
    }
}

/// Weights of the objective `J`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingRewardConfig {
    /// Weight of the applied force's total variation [m s / N]. Default 1e-4.
    pub tv_weight: f64,
    /// Weight of E, the integral of |tau_applied / effort_scale|^2 [m]. Default 0.1.
    pub effort_weight: f64,
    /// tracking-v2 only: weight of the attitude error's IAE [m per rad]. Default 0.8,
    /// half the REMUS's 1.6 m hull: a pitch of a rad moves its bow and stern off the
    /// depth by about 0.8 a m, so the pitch is charged as the depth error of the hull's
    /// ends [CHOICE].
    pub attitude_weight: f64,
    /// tracking-v2 only: the attitude a case may reach and still succeed [rad]. Default
    /// 0.5 (29 degrees [CHOICE]: past it a survey AUV's sensors and its depth keeping
    /// are no longer usable).
    pub attitude_limit: f64,
}

impl Default for TrackingRewardConfig {
    fn default() -> Self {
        Self {
            tv_weight: 1e-4,
            effort_weight: 0.1,
            attitude_weight: 0.8,
            attitude_limit: 0.5,
        }
    }
}

impl TrackingRewardConfig {
    /// Rejects negative or non-finite weights (fields `<prefix>tv_weight`, ...).
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        check_non_negative(&format!("{prefix}tv_weight"), &[self.tv_weight])?;
        check_non_negative(&format!("{prefix}effort_weight"), &[self.effort_weight])?;
        check_non_negative(&format!("{prefix}attitude_weight"), &[self.attitude_weight])?;
        crate::config::check_positive(&format!("{prefix}attitude_limit"), &[self.attitude_limit])
    }
}

/// What the tracking-v1 and -v2 rewards need of a task at the end of an agent step.
#[derive(Debug, Clone, Copy)]
pub struct ObjectiveInputs<'a> {
    /// Which objective (tracking-v1 or tracking-v2).
    pub kind: RewardKind,
    /// The objective's weights.
    pub weights: &'a TrackingRewardConfig,
    /// The tracking error the benchmark integrates (e.g. z_d - z) [m].
    pub error: f64,
    /// The attitude error tracking-v2 integrates (the AUV's pitch) [rad]; 0 where none.
    pub attitude: f64,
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
    /// The weighted costs of one agent step and how many there are. tracking-v1:
    /// [tracking, tv, effort, termination] = |e| dt, tv_weight x applied TV,
    /// effort_weight x |applied/scale|^2 dt, and the time left after a termination
    /// charged at `error_bound`. tracking-v2 puts attitude_weight x |a| dt second and
    /// charges the termination at `error_bound + attitude_weight x attitude_limit`.
    pub fn costs(&self, m: &StepMeasures<'_>) -> ([f64; 5], usize) {
        let effort: f64 = m
            .applied
            .iter()
            .zip(&self.effort_scale)
            .map(|(t, s)| (t / s) * (t / s))
            .sum();
        let (tracking, tv, effort) = (
            self.error.abs() * m.dt,
            self.weights.tv_weight * m.applied_tv,
            self.weights.effort_weight * effort * m.dt,
        );
        let w = self.weights;
        match self.kind {
            RewardKind::TrackingV2 => (
                [
                    tracking,
                    w.attitude_weight * self.attitude.abs() * m.dt,
                    tv,
                    effort,
                    (self.error_bound + w.attitude_weight * w.attitude_limit) * m.remaining,
                ],
                5,
            ),
            _ => ([tracking, tv, effort, self.error_bound * m.remaining, 0.0], 4),
        }
    }
}

/// The info keys of the `"tracking-v1"` reward terms, in the order of [`ObjectiveInputs::costs`].
pub const TRACKING_REWARD_TERMS: [&str; 4] = ["reward_tracking", "reward_tv", "reward_effort", "reward_termination"];
/// The info keys of the `"tracking-v2"` reward terms, in the order of [`ObjectiveInputs::costs`].
pub const TRACKING_V2_REWARD_TERMS: [&str; 5] = [
    "reward_tracking",
    "reward_attitude",
    "reward_tv",
    "reward_effort",
    "reward_termination",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn costs_are_the_objective_increments() {
        let weights = TrackingRewardConfig::default();
        let mut effort_scale = [1.0; MAX_ACTION];
        effort_scale[..2].copy_from_slice(&[100.0, 1000.0]);
        let o = ObjectiveInputs {
            kind: RewardKind::TrackingV1,
            weights: &weights,
            error: -0.2,
            attitude: 0.3,
            error_bound: 10.0,
            effort_scale,
        };
        let m = StepMeasures {
            dt: 0.05,
            applied_tv: 30.0,
            applied: &[10.0, -100.0],
            remaining: 0.0,
        };
        let (c, n) = o.costs(&m);
        assert_eq!(n, 4);
        assert_eq!(c[0], 0.2 * 0.05);
        assert_eq!(c[1], 1e-4 * 30.0);
        assert!((c[2] - 0.1 * (0.01 + 0.01) * 0.05).abs() < 1e-18);
        assert_eq!(c[3], 0.0);
        let (end, _) = o.costs(&StepMeasures { remaining: 2.5, ..m });
        assert_eq!(end[3], 25.0);
        // v2: the attitude second, the rest in v1's order, the termination at both bounds.
        let v2 = ObjectiveInputs {
            kind: RewardKind::TrackingV2,
            ..o
        };
        let (c2, n2) = v2.costs(&m);
        assert_eq!(n2, 5);
        assert_eq!([c2[0], c2[2], c2[3]], [c[0], c[1], c[2]]);
        assert_eq!(c2[1], 0.8 * 0.3 * 0.05);
        let (end2, _) = v2.costs(&StepMeasures { remaining: 2.5, ..m });
        assert_eq!(end2[4], (10.0 + 0.8 * 0.5) * 2.5);
    }

    #[test]
    fn kinds_have_versioned_names() {
        assert_eq!(serde_json::to_string(&RewardKind::ShapedV0).unwrap(), "\"shaped-v0\"");
        let k: RewardKind = serde_json::from_str("\"tracking-v1\"").unwrap();
        assert_eq!(k, RewardKind::TrackingV1);
        let k: RewardKind = serde_json::from_str("\"tracking-v2\"").unwrap();
        assert_eq!(k, RewardKind::TrackingV2);
        assert!(k.is_objective() && !RewardKind::ShapedV0.is_objective());
    }
}
