//! Task-side configuration of `ROVPositioning`: action and residual scaling,
//! observation normalization, reward shaping and the termination envelope (the last
//! three checked by the rules of every task's sections, [`crate::sim::sections`]).

use serde::{Deserialize, Serialize};

use crate::config::check_positive;
use crate::error::{CoreError, CoreResult};
use crate::sim::objective::{RewardKind, TrackingRewardConfig};
use crate::sim::sections::{DEFAULT_CLIP, DEFAULT_DIVERGENCE_LIMIT};
use crate::sim::{EnvelopeSection, ObservationSection, RewardSection};

/// What the agent's action commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// 4 body-frame generalized forces [X, Y, Z, N], allocated to the thrusters like the controllers' output.
    Force,
    /// 8 thruster commands u = Omega|Omega|, bypassing the allocation.
    Thrusters,
    /// Gain scheduling of the base controller (requires one): 8 factors
    /// `residual.gain_range ^ a`, on lambda_i (x, y, z, psi) and then on the switching
    /// gain K_i, so a = 0 is the base itself and a = +-1 multiplies or divides by
    /// `gain_range` (default 4: x[0.25, 4]).
    Gains,
}

/// Scaling of the normalized action without a base controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActionConfig {
    /// Force for action +1 [N, N, N, N m], > 0 (`action_mode = "force"`). Default (40, 40, 40, 10).
    pub force_scale: [f64; 4],
    /// Thruster command for action +1 [units of Omega|Omega|], > 0 (`"thrusters"`). Default 20.
    pub thruster_scale: f64,
}

impl Default for ActionConfig {
    fn default() -> Self {
        Self {
            force_scale: [40.0, 40.0, 40.0, 10.0],
            thruster_scale: 20.0,
        }
    }
}

/// Scaling of the residual action added to a base controller's output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ResidualConfig {
    /// Body-frame force for residual +1, added before allocation [N, N, N, N m], > 0. Default (10, 10, 10, 2.5).
    pub force_scale: [f64; 4],
    /// Thruster command for residual +1, added after allocation [units], > 0. Default 5.
    pub thruster_scale: f64,
    /// Largest gain factor of `action_mode = "gains"`, in (1, 100]. Default 4.
    pub gain_range: f64,
}

impl Default for ResidualConfig {
    fn default() -> Self {
        Self {
            force_scale: [10.0, 10.0, 10.0, 2.5],
            thruster_scale: 5.0,
            gain_range: 4.0,
        }
    }
}

/// Normalization of the observation vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObservationConfig {
    /// Position error and preview scale [m], > 0. Default 1.
    pub position_scale: f64,
    /// Yaw error scale [rad], > 0. Default 1.
    pub yaw_scale: f64,
    /// Linear velocity scale [m/s], > 0. Default 0.5.
    pub velocity_scale: f64,
    /// Yaw-rate scale [rad/s], > 0. Default 0.5.
    pub yaw_rate_scale: f64,
    /// Look-ahead times of the reference preview [s], each >= 0 (at most 16). Default [1, 3].
    pub preview: Vec<f64>,
    /// Every component is clipped to [-clip, clip] after scaling, in (0, 1e6]. Default 5.
    pub clip: f64,
    /// How many earlier observations follow the current one, newest first, each as
    /// the task writes it (previous action included), 0..=32; at reset they repeat
    /// the first. Default 0 (none). What a fault, a delay or a bias shows over time.
    #[serde(default, skip_serializing_if = "crate::sim::sections::no_history")]
    pub history: usize,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        Self {
            position_scale: 1.0,
            yaw_scale: 1.0,
            velocity_scale: 0.5,
            yaw_rate_scale: 0.5,
            preview: vec![1.0, 3.0],
            clip: DEFAULT_CLIP,
            history: 0,
        }
    }
}

impl ObservationSection for ObservationConfig {
    fn scales(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("position_scale", self.position_scale),
            ("yaw_scale", self.yaw_scale),
            ("velocity_scale", self.velocity_scale),
            ("yaw_rate_scale", self.yaw_rate_scale),
        ]
    }

    fn clip(&self) -> f64 {
        self.clip
    }

    fn history(&self) -> usize {
        self.history
    }

    fn preview(&self) -> Option<&[f64]> {
        Some(&self.preview)
    }
}

/// Reward `r = 1 - sum_i w_i c_i`, every cost c_i in [0, 1].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// `"shaped-v0"` (the terms below) or `"tracking-v1"` (minus the benchmark objective
    /// with e = |p_d - p| + |wrap(psi_d - psi)| (1 m per rad), weights in `tracking`; see
    /// `sim::objective`), or `"tracking-v2"` (the same objective here: the 4 DOF have no
    /// attitude beyond the yaw; it adds a zero `reward_attitude` term). Default
    /// shaped-v0; tracking-v1 in the `benchmark` scenario.
    pub kind: RewardKind,
    /// Weights of the tracking-v1 and -v2 objectives.
    pub tracking: TrackingRewardConfig,
    /// Weight of c_pos = min(|p_d - p| / position_scale, 1) (3-D distance). Default 0.6.
    pub position_weight: f64,
    /// Distance at which c_pos saturates [m], > 0. Default 2.
    pub position_scale: f64,
    /// Weight of c_yaw = min(|wrap(psi_d - psi)| / yaw_scale, 1). Default 0.1.
    pub yaw_weight: f64,
    /// [rad], > 0. Default 0.5.
    pub yaw_scale: f64,
    /// Weight of c_vel = min(|p_d' - p'| / velocity_scale, 1). Default 0.1.
    pub velocity_weight: f64,
    /// [m/s], > 0. Default 0.5.
    pub velocity_scale: f64,
    /// Weight of c_effort = |a|^2 / n. Default 0.1.
    pub effort_weight: f64,
    /// Weight of c_rate = |a - a_prev|^2 / 4n. Default 0.1.
    pub rate_weight: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            kind: RewardKind::ShapedV0,
            tracking: TrackingRewardConfig::default(),
            position_weight: 0.6,
            position_scale: 2.0,
            yaw_weight: 0.1,
            yaw_scale: 0.5,
            velocity_weight: 0.1,
            velocity_scale: 0.5,
            effort_weight: 0.1,
            rate_weight: 0.1,
        }
    }
}

impl RewardConfig {
    /// Sum of the weights: the reward lies in [1 - total, 1].
    pub fn total_weight(&self) -> f64 {
        self.position_weight + self.yaw_weight + self.velocity_weight + self.effort_weight + self.rate_weight
    }
}

impl RewardSection for RewardConfig {
    fn tracking(&self) -> Option<&TrackingRewardConfig> {
        Some(&self.tracking)
    }

    fn weights(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("position_weight", self.position_weight),
            ("yaw_weight", self.yaw_weight),
            ("velocity_weight", self.velocity_weight),
            ("effort_weight", self.effort_weight),
            ("rate_weight", self.rate_weight),
        ]
    }

    fn scales(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("position_scale", self.position_scale),
            ("yaw_scale", self.yaw_scale),
            ("velocity_scale", self.velocity_scale),
        ]
    }
}

/// The safe envelope; leaving it terminates the episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvelopeConfig {
    /// 3-D position error limit |p_d - p| [m], > 0. Default 10.
    pub max_position_error: f64,
    /// Linear speed limit |(v_x, v_y, v_z)| [m/s], > 0. Default 3.
    pub max_speed: f64,
    /// |w_z| limit [rad/s], > 0. Default 3.
    pub max_yaw_rate: f64,
    /// Any state component beyond this magnitude (or non-finite) counts as diverged, > 0. Default 1e6.
    pub divergence_limit: f64,
}

impl Default for EnvelopeConfig {
    fn default() -> Self {
        Self {
            max_position_error: 10.0,
            max_speed: 3.0,
            max_yaw_rate: 3.0,
            divergence_limit: DEFAULT_DIVERGENCE_LIMIT,
        }
    }
}

impl EnvelopeSection for EnvelopeConfig {
    fn limits(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("max_position_error", self.max_position_error),
            ("max_speed", self.max_speed),
            ("max_yaw_rate", self.max_yaw_rate),
        ]
    }

    fn divergence_limit(&self) -> f64 {
        self.divergence_limit
    }
}

/// Validates the action and residual scaling (the other task sections follow the
/// shared rules: [`crate::sim::TaskConfig::validate_sections`]).
pub fn validate_scaling(action: &ActionConfig, residual: &ResidualConfig) -> CoreResult<()> {
    check_positive("action.force_scale", &action.force_scale)?;
    check_positive("action.thruster_scale", &[action.thruster_scale])?;
    check_positive("residual.force_scale", &residual.force_scale)?;
    check_positive("residual.thruster_scale", &[residual.thruster_scale])?;
    let g = residual.gain_range;
    if !(g.is_finite() && g > 1.0 && g <= 100.0) {
        return Err(CoreError::config(
            "residual.gain_range",
            format!("must be in (1, 100], got {g}"),
        ));
    }
    Ok(())
}
