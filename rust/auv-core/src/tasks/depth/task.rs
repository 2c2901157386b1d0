//! Observation, reward and termination of the depth-tracking task. Pure functions
//! of the state, the reference and the actions, so the batch env reuses them.

use super::config::DepthConfig;
use crate::processes::depth_reference::DepthReference;
use crate::sim::reward::{effort_and_rate, unit};
use crate::sim::RewardTerms;
use crate::sim::TaskConfig;
use crate::vehicles::remus::RemusState;

/// Why an episode terminated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Termination {
    /// |z_d - z| exceeded `envelope.max_depth_error`.
    DepthError,
    /// |theta| exceeded `envelope.max_pitch`.
    Pitch,
    /// sqrt(u^2 + w^2) exceeded `envelope.max_speed`.
    Speed,
    /// |q| exceeded `envelope.max_pitch_rate`.
    PitchRate,
    /// The state became non-finite or exceeded `envelope.divergence_limit`.
    Diverged,
}

impl Termination {
    /// The value of `info["termination"]`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Termination::DepthError => "depth_error",
            Termination::Pitch => "pitch",
            Termination::Speed => "speed",
            Termination::PitchRate => "pitch_rate",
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

/// Depth rate z' = -u sin(theta) + w cos(theta) [m/s].
pub fn depth_rate(s: &RemusState) -> f64 {
    let (sin, cos) = s[2].sin_cos();
    -s[3] * sin + s[4] * cos
}

/// Number of observation components for `cfg`.
pub fn observation_dim(cfg: &DepthConfig) -> usize {
    6 + cfg.observation.preview.len() + cfg.action_dim() + if cfg.has_base() { 3 } else { 0 }
}

/// Writes the normalized observation into `out` (length [`observation_dim`]):
/// [e_z, e_z', theta, q, u - u_d, w, preview..., previous action, base command / action.scale
/// (with a base controller)], each clipped.
pub fn observe(
    cfg: &DepthConfig,
    s: &RemusState,
    reference: &DepthReference,
    t: f64,
    prev_action: &[f64],
    base_command: Option<&[f64; 3]>,
    out: &mut [f64],
) {
    let o = &cfg.observation;
    let r = reference.at(t);
    let (_, u_d) = reference.along_track(t);
    out[0] = (r.z - s[1]) / o.depth_scale;
    out[1] = (r.z_dot - depth_rate(s)) / o.depth_rate_scale;
    out[2] = s[2] / o.pitch_scale;
    out[3] = s[5] / o.pitch_rate_scale;
    out[4] = (s[3] - u_d) / o.surge_scale;
    out[5] = s[4] / o.heave_scale;
    for (k, h) in o.preview.iter().enumerate() {
        out[6 + k] = (reference.at(t + h).z - s[1]) / o.depth_scale;
    }
    let mut k = 6 + o.preview.len();
    out[k..k + prev_action.len()].copy_from_slice(prev_action);
    k += prev_action.len();
    if let Some(base) = base_command {
        for i in 0..3 {
            out[k + i] = base[i] / cfg.action.scale[i];
        }
    }
    for v in out.iter_mut() {
        // NaN (only from a diverging base controller, which ends the episode) reads as 0.
        *v = if v.is_nan() { 0.0 } else { v.clamp(-o.clip, o.clip) };
    }
}

/// Info keys of the reward terms, in the order [`reward`] subtracts them.
pub const REWARD_TERMS: &[&str] = &[
    "reward_depth",
    "reward_precision",
    "reward_pitch",
    "reward_surge",
    "reward_effort",
    "reward_rate",
];

/// `1 - sum_i w_i c_i` with each cost in [0, 1] (see `RewardConfig`); effort and
/// rate are means over the action's n components: |a|^2 / n and |a - a_prev|^2 / 4n.
pub fn reward(
    cfg: &DepthConfig,
    s: &RemusState,
    z_ref: f64,
    u_ref: f64,
    action: &[f64],
    prev_action: &[f64],
) -> RewardTerms {
    let w = &cfg.reward;
    let (effort, rate) = effort_and_rate(action, prev_action);
    let e = z_ref - s[1];
    RewardTerms::new(&[
        w.depth_weight * unit(e, w.depth_scale),
        w.precision_weight * (1.0 - (-(e / w.precision_scale).powi(2)).exp()),
        w.pitch_weight * unit(s[2], w.pitch_scale),
        w.surge_weight * unit(s[3] - u_ref, w.surge_scale),
        w.effort_weight * effort.min(1.0),
        w.rate_weight * rate.min(1.0),
    ])
}

/// The reward terms of a diverged step: every cost 1, reward `1 - total_weight`.
pub fn diverged_reward(cfg: &DepthConfig) -> RewardTerms {
    let w = &cfg.reward;
    RewardTerms::saturated(
        &[
            w.depth_weight,
            w.precision_weight,
            w.pitch_weight,
            w.surge_weight,
            w.effort_weight,
            w.rate_weight,
        ],
        w.total_weight(),
    )
}

/// The envelope violation of state `s`, if any.
pub fn check_envelope(cfg: &DepthConfig, s: &RemusState, z_ref: f64) -> Option<Termination> {
    let e = &cfg.envelope;
    if (z_ref - s[1]).abs() > e.max_depth_error {
        Some(Termination::DepthError)
    } else if s[2].abs() > e.max_pitch {
        Some(Termination::Pitch)
    } else if s[3].hypot(s[4]) > e.max_speed {
        Some(Termination::Speed)
    } else if s[5].abs() > e.max_pitch_rate {
        Some(Termination::PitchRate)
    } else {
        None
    }
}
