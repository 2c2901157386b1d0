//! Observation, reward and termination of the ROV positioning task: pure functions
//! of the state, the reference and the actions, so the batch env can reuse them.

use super::config::RovConfig;
use super::task_config::ActionMode;
use crate::processes::pose_reference::{RovRefPoint, RovReference};
use crate::sim::reward::{effort_and_rate, unit};
use crate::sim::RewardTerms;
use crate::sim::TaskConfig;
use crate::vehicles::rov::model::{body_to_inertial, body_velocity, inertial_to_body, wrap_angle, RovState};

/// Why an episode terminated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Termination {
    /// |p_d - p| exceeded `envelope.max_position_error`.
    PositionError,
    /// The linear speed exceeded `envelope.max_speed`.
    Speed,
    /// |w_z| exceeded `envelope.max_yaw_rate`.
    YawRate,
    /// The state became non-finite or exceeded `envelope.divergence_limit`.
    Diverged,
}

impl Termination {
    /// The value of `info["termination"]`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Termination::PositionError => "position_error",
            Termination::Speed => "speed",
            Termination::YawRate => "yaw_rate",
            Termination::Diverged => "diverged",
        }
    }
}

impl crate::sim::Termination for Termination {
    const DIVERGED: Self = Termination::Diverged;

    fn as_str(&self) -> &'static str {
        Termination::as_str(self)
    }
}

/// Number of observation components for `cfg`.
pub fn observation_dim(cfg: &RovConfig) -> usize {
    let n = cfg.action_dim();
    12 + 4 * cfg.observation.preview.len() + n + if cfg.has_base() { base_output_dim(cfg) } else { 0 }
}

/// Length of the base output in the observation: its force (force and gains modes)
/// or its thruster commands.
pub fn base_output_dim(cfg: &RovConfig) -> usize {
    match cfg.action_mode {
        ActionMode::Thrusters => 8,
        ActionMode::Force | ActionMode::Gains => 4,
    }
}

/// Pose error x_d - x (yaw wrapped) rotated into the body frame.
fn body_pose_error(s: &RovState, pose_ref: &[f64; 4]) -> [f64; 4] {
    let e = [
        pose_ref[0] - s[0],
        pose_ref[1] - s[1],
        pose_ref[2] - s[2],
        wrap_angle(pose_ref[3] - s[3]),
    ];
    inertial_to_body(s[3], &e)
}

/// Writes the normalized observation into `out` (length [`observation_dim`]), each
/// component clipped, all vectors in the body frame:
/// [pose error (4), velocity error J^T x_d' - v (4), v (4), preview pose errors (4 each),
/// previous action, base output in action units (with a base controller)].
pub fn observe(
    cfg: &RovConfig,
    s: &RovState,
    reference: &RovReference,
    t: f64,
    prev_action: &[f64],
    base: Option<&[f64]>,
    out: &mut [f64],
) {
    let o = &cfg.observation;
    let pose_scale = [o.position_scale, o.position_scale, o.position_scale, o.yaw_scale];
    let rate_scale = [o.velocity_scale, o.velocity_scale, o.velocity_scale, o.yaw_rate_scale];
    let r = reference.at(t);
    let v = body_velocity(s);
    let vd = inertial_to_body(s[3], &r.velocity);
    let e = body_pose_error(s, &r.pose);
    let clip = o.clip;
    let mut k = 0;
    let mut put = |v: f64| {
        if let Some(slot) = out.get_mut(k) {
            // NaN (only from a diverging base controller, which ends the episode) reads as 0.
            *slot = if v.is_nan() { 0.0 } else { v.clamp(-clip, clip) };
        }
        k += 1;
    };
    (0..4).for_each(|i| put(e[i] / pose_scale[i]));
    (0..4).for_each(|i| put((vd[i] - v[i]) / rate_scale[i]));
    (0..4).for_each(|i| put(v[i] / rate_scale[i]));
    for h in &o.preview {
        let ep = body_pose_error(s, &reference.at(t + h).pose);
        (0..4).for_each(|i| put(ep[i] / pose_scale[i]));
    }
    prev_action.iter().chain(base.unwrap_or(&[])).for_each(|&a| put(a));
}

/// Info keys of the reward terms, in the order [`reward`] subtracts them.
pub const REWARD_TERMS: &[&str] = &[
    "reward_position",
    "reward_yaw",
    "reward_velocity",
    "reward_effort",
    "reward_rate",
];

/// `1 - sum_i w_i c_i` with each cost in [0, 1] (see `RewardConfig`).
pub fn reward(cfg: &RovConfig, s: &RovState, r: &RovRefPoint, action: &[f64], prev_action: &[f64]) -> RewardTerms {
    let w = &cfg.reward;
    let (effort, rate) = effort_and_rate(action, prev_action);
    let xd = body_to_inertial(s[3], &body_velocity(s));
    let vel_err = norm3([r.velocity[0] - xd[0], r.velocity[1] - xd[1], r.velocity[2] - xd[2]]);
    RewardTerms::new(&[
        w.position_weight * unit(position_error(s, r), w.position_scale),
        w.yaw_weight * unit(wrap_angle(r.pose[3] - s[3]), w.yaw_scale),
        w.velocity_weight * unit(vel_err, w.velocity_scale),
        w.effort_weight * effort.min(1.0),
        w.rate_weight * rate.min(1.0),
    ])
}

/// The reward terms of a diverged step: every cost 1, reward `1 - total_weight`.
pub fn diverged_reward(cfg: &RovConfig) -> RewardTerms {
    let w = &cfg.reward;
    RewardTerms::saturated(
        &[
            w.position_weight,
            w.yaw_weight,
            w.velocity_weight,
            w.effort_weight,
            w.rate_weight,
        ],
        w.total_weight(),
    )
}

/// The envelope violation of state `s`, if any.
pub fn check_envelope(cfg: &RovConfig, s: &RovState, r: &RovRefPoint) -> Option<Termination> {
    let e = &cfg.envelope;
    if position_error(s, r) > e.max_position_error {
        Some(Termination::PositionError)
    } else if norm3([s[4], s[5], s[6]]) > e.max_speed {
        Some(Termination::Speed)
    } else if s[7].abs() > e.max_yaw_rate {
        Some(Termination::YawRate)
    } else {
        None
    }
}

/// 3-D distance to the reference position [m].
pub fn position_error(s: &RovState, r: &RovRefPoint) -> f64 {
    norm3([r.pose[0] - s[0], r.pose[1] - s[1], r.pose[2] - s[2]])
}

fn norm3(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
