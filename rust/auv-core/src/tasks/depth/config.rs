//! `AUVDepth-v0` configuration: every physical and task parameter, with units and
//! defaults, and the two scenario presets.

use serde::{Deserialize, Serialize};

use crate::config::{check_non_negative, check_positive, check_range};
use crate::error::{CoreError, CoreResult};
use crate::processes::depth_reference::{ReferenceConfig, ReferenceProfile};
use crate::sim::objective::{RewardKind, TrackingRewardConfig};
use crate::sim::sections::{DEFAULT_CLIP, DEFAULT_DIVERGENCE_LIMIT};
use crate::sim::{EnvelopeSection, ObservationSection, RewardSection, TaskConfig, Timing};
use crate::vehicles::remus::actuators::{
    default_actuator_dynamics, ActuatorDynamicsConfig, DeadZone, SaturationConfig,
};
use crate::vehicles::remus::control::{BaseController, PaperAConfig};
use crate::vehicles::remus::disturbance::{DisturbanceConfig, DisturbanceKind};
use crate::vehicles::remus::events::RemusEventsConfig;
use crate::vehicles::remus::params::is_hydrodynamic;
use crate::vehicles::remus::sea::RemusSeaConfig;
use crate::vehicles::remus::sensors::{default_sensing, SensingConfig};
use crate::vehicles::remus::uncertainty::{DeadZoneConfig, UncertaintyConfig};
use crate::vehicles::remus::{RemusModel, RemusParams};

/// Named presets of [`DepthConfig`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Scenario {
    /// Paper A's case: fixed initial state, +20 % plant, narrow dead zone, sinusoid.
    Paper,
    /// Initial offset, reference profile, plant, dead zone and disturbance drawn per episode.
    Randomized,
    /// The fair benchmark (the default of `AUVDepth-v1`): `randomized` with one set of
    /// actuator limits for every command (`BENCHMARK_LIMITS`), the agent's action and
    /// residual spanning them, and the tracking-v1 reward.
    Benchmark,
    /// Realistic conditions (the default of `AUVDepth-v2`): `benchmark` with every
    /// process on at its defaults (actuator lag, sensing, a payload change, waves and a
    /// current), the tracking-v2 reward (pitch scored and bounded), and a start within
    /// `REALISTIC_DEPTH_OFFSET` of the reference, so that the score measures tracking
    /// under the conditions rather than a saturated approach.
    Realistic,
}

/// Half-width of the initial depth offset of the `realistic` scenario [m].
pub const REALISTIC_DEPTH_OFFSET: f64 = 0.3;

/// Actuator limits of the benchmark [N, N, N m]: the paper-gain controllers still
/// succeed on every validation case under them and saturate in large depth transients.
pub const BENCHMARK_LIMITS: [f64; 3] = [100.0, 1000.0, 200.0];

impl Scenario {
    /// Parses `"paper"` or `"randomized"`.
    pub fn from_name(name: &str) -> CoreResult<Self> {
        DepthConfig::scenario(name)
    }
}

/// Initial state of an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialConfig {
    /// z(0) - z_d(0) [m]. Paper A: 2 (starts 2 m below the target).
    pub depth_offset: f64,
    /// Pitch theta(0) [rad].
    pub pitch: f64,
    /// Surge u(0) [m/s]. Paper A: 2.
    pub surge: f64,
    /// Heave w(0) [m/s]. Paper A: 0.02.
    pub heave: f64,
    /// Pitch rate q(0) [rad/s]. Paper A: 0.04.
    pub pitch_rate: f64,
    /// Draw the initial state per episode instead of using the values above.
    pub randomize: bool,
    /// Randomized: depth offset ~ U(-r, r) [m].
    pub depth_offset_range: f64,
    /// Randomized: pitch ~ U(-r, r) [rad].
    pub pitch_range: f64,
    /// Randomized: surge ~ U(lo, hi) [m/s].
    pub surge_range: [f64; 2],
    /// Randomized: heave ~ U(-r, r) [m/s].
    pub heave_range: f64,
    /// Randomized: pitch rate ~ U(-r, r) [rad/s].
    pub pitch_rate_range: f64,
}

impl Default for InitialConfig {
    fn default() -> Self {
        Self {
            depth_offset: 2.0,
            pitch: 0.0,
            surge: 2.0,
            heave: 0.02,
            pitch_rate: 0.04,
            randomize: false,
            depth_offset_range: 3.0,
            pitch_range: 0.1,
            surge_range: [1.5, 2.5],
            heave_range: 0.05,
            pitch_rate_range: 0.05,
        }
    }
}

/// Scaling of the normalized action to generalized forces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActionConfig {
    /// Force for action +1 on each channel [N, N, N m]: tau = action * scale.
    pub scale: [f64; 3],
}

impl Default for ActionConfig {
    fn default() -> Self {
        Self {
            scale: [20.0, 200.0, 50.0],
        }
    }
}

/// Normalization of the observation vector (the rules of every task's `observation`:
/// [`crate::sim::sections`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObservationConfig {
    /// Depth error and preview scale [m].
    pub depth_scale: f64,
    /// Depth-rate error scale [m/s].
    pub depth_rate_scale: f64,
    /// Pitch scale [rad].
    pub pitch_scale: f64,
    /// Pitch-rate scale [rad/s].
    pub pitch_rate_scale: f64,
    /// Surge-speed error scale [m/s].
    pub surge_scale: f64,
    /// Heave-velocity scale [m/s].
    pub heave_scale: f64,
    /// Look-ahead times of the reference preview [s], each >= 0 (at most 16).
    pub preview: Vec<f64>,
    /// Every component is clipped to [-clip, clip] after scaling, in (0, 1e6].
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
            depth_scale: 2.0,
            depth_rate_scale: 1.0,
            pitch_scale: 0.5,
            pitch_rate_scale: 0.5,
            surge_scale: 1.0,
            heave_scale: 0.5,
            preview: vec![0.5, 1.0, 2.0],
            clip: DEFAULT_CLIP,
            history: 0,
        }
    }
}

impl ObservationSection for ObservationConfig {
    fn scales(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("depth_scale", self.depth_scale),
            ("depth_rate_scale", self.depth_rate_scale),
            ("pitch_scale", self.pitch_scale),
            ("pitch_rate_scale", self.pitch_rate_scale),
            ("surge_scale", self.surge_scale),
            ("heave_scale", self.heave_scale),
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

/// Reward weights and scales: `r = 1 - sum_i w_i c_i` with every cost c_i in [0, 1].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// `"shaped-v0"` (the terms below), `"tracking-v1"` (minus the benchmark
    /// objective, weights in `tracking`; see `sim::objective`) or `"tracking-v2"` (the
    /// same plus the pitch's IAE at `tracking.attitude_weight`). Default: shaped-v0,
    /// tracking-v1 in the `benchmark` scenario.
    pub kind: RewardKind,
    /// Weights of the tracking-v1 and -v2 objectives.
    pub tracking: TrackingRewardConfig,
    /// Weight of c_depth = min(|z_d - z| / depth_scale, 1): a gradient from anywhere in the envelope.
    pub depth_weight: f64,
    /// Depth error at which c_depth saturates [m].
    pub depth_scale: f64,
    /// Weight of c_precision = 1 - exp(-((z_d - z) / precision_scale)^2): rewards millimetres.
    pub precision_weight: f64,
    /// Width of the precision term [m].
    pub precision_scale: f64,
    /// Weight of c_pitch = min(|theta| / pitch_scale, 1).
    pub pitch_weight: f64,
    /// [rad].
    pub pitch_scale: f64,
    /// Weight of c_surge = min(|u - u_d| / surge_scale, 1).
    pub surge_weight: f64,
    /// [m/s].
    pub surge_scale: f64,
    /// Weight of c_effort = |a|^2 / 3.
    pub effort_weight: f64,
    /// Weight of c_rate = |a - a_prev|^2 / 12.
    pub rate_weight: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            kind: RewardKind::ShapedV0,
            tracking: TrackingRewardConfig::default(),
            depth_weight: 0.4,
            depth_scale: 4.0,
            precision_weight: 0.2,
            precision_scale: 0.1,
            pitch_weight: 0.1,
            pitch_scale: 0.5,
            surge_weight: 0.1,
            surge_scale: 1.0,
            effort_weight: 0.1,
            rate_weight: 0.1,
        }
    }
}

impl RewardConfig {
    /// Sum of the weights: the reward lies in [1 - total, 1].
    pub fn total_weight(&self) -> f64 {
        self.depth_weight
            + self.precision_weight
            + self.pitch_weight
            + self.surge_weight
            + self.effort_weight
            + self.rate_weight
    }
}

impl RewardSection for RewardConfig {
    fn tracking(&self) -> Option<&TrackingRewardConfig> {
        Some(&self.tracking)
    }

    fn weights(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("depth_weight", self.depth_weight),
            ("precision_weight", self.precision_weight),
            ("pitch_weight", self.pitch_weight),
            ("surge_weight", self.surge_weight),
            ("effort_weight", self.effort_weight),
            ("rate_weight", self.rate_weight),
        ]
    }

    fn scales(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("depth_scale", self.depth_scale),
            ("precision_scale", self.precision_scale),
            ("pitch_scale", self.pitch_scale),
            ("surge_scale", self.surge_scale),
        ]
    }
}

/// The safe envelope; leaving it terminates the episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvelopeConfig {
    /// |z_d - z| limit [m].
    pub max_depth_error: f64,
    /// |theta| limit [rad].
    pub max_pitch: f64,
    /// sqrt(u^2 + w^2) limit [m/s].
    pub max_speed: f64,
    /// |q| limit [rad/s].
    pub max_pitch_rate: f64,
    /// Any state component beyond this magnitude (or non-finite) counts as diverged.
    pub divergence_limit: f64,
}

impl Default for EnvelopeConfig {
    fn default() -> Self {
        Self {
            max_depth_error: 10.0,
            max_pitch: 1.2,
            max_speed: 10.0,
            max_pitch_rate: 5.0,
            divergence_limit: DEFAULT_DIVERGENCE_LIMIT,
        }
    }
}

impl EnvelopeSection for EnvelopeConfig {
    fn limits(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("max_depth_error", self.max_depth_error),
            ("max_pitch", self.max_pitch),
            ("max_speed", self.max_speed),
            ("max_pitch_rate", self.max_pitch_rate),
        ]
    }

    fn divergence_limit(&self) -> f64 {
        self.divergence_limit
    }
}

/// What the agent's action means when a base controller runs (`action_mode`; without
/// one the action is the 3 forces whatever the mode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// The action (3) is a force added to the base command: tau = tau_base + a * residual.force_scale.
    Force,
    /// The action (1) shifts the depth reference the base tracks: z_r = z_d + a * residual.reference_scale.
    Reference,
    /// The action (6) schedules the base's gains: kp_i and kv_i times
    /// `residual.gain_range ^ a` ([surge, heave, pitch] kp, then kv), so a = 0 is the
    /// base itself and a = +-1 multiplies or divides by `gain_range` (default 4).
    Gains,
}

/// The former name of [`ActionMode`] (the key was `residual_mode`).
#[deprecated(note = "renamed `ActionMode` (the key `action_mode`)")]
pub type ResidualMode = ActionMode;

/// Scaling of the residual action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ResidualConfig {
    /// Force for residual +1 [N, N, N m] (`action_mode = "force"`).
    pub force_scale: [f64; 3],
    /// Reference shift for residual +1 [m] (`action_mode = "reference"`).
    pub reference_scale: f64,
    /// Largest gain factor of `action_mode = "gains"`, > 1: factors span
    /// [1 / gain_range, gain_range] (default 4: x[0.25, 4]).
    pub gain_range: f64,
}

impl Default for ResidualConfig {
    fn default() -> Self {
        Self {
            force_scale: [10.0, 50.0, 10.0],
            reference_scale: 1.0,
            gain_range: 4.0,
        }
    }
}

/// The complete `AUVDepth-v0` configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthConfig {
    /// Physics (RK4) step [s], > 0. Paper A: 0.001.
    pub physics_dt: f64,
    /// Agent step [s]: a whole number of physics steps.
    pub control_dt: f64,
    /// Episode length [s]; the episode is truncated when it is reached.
    pub episode_time: f64,
    /// Nominal REMUS model (what controllers know).
    pub plant: RemusParams,
    /// Plant uncertainty relative to `plant`.
    pub uncertainty: UncertaintyConfig,
    /// Actuator dead zone.
    pub dead_zone: DeadZoneConfig,
    /// Actuator saturation (before the dead zone).
    pub saturation: SaturationConfig,
    /// Actuator lag and rate limit on [X, Z, M] (before the saturation). Default off.
    pub actuator_dynamics: ActuatorDynamicsConfig<3>,
    /// Sensors on [x, z, theta, u, w, q]: what the base controller and the agent see.
    /// Default off.
    pub sensing: SensingConfig<6>,
    /// Unannounced events: a change of net buoyancy. Default none.
    pub events: RemusEventsConfig,
    /// Waves and a current. Default calm water.
    pub sea: RemusSeaConfig,
    /// External disturbance.
    pub disturbance: DisturbanceConfig,
    /// Depth reference.
    pub reference: ReferenceConfig,
    /// Initial state.
    pub initial: InitialConfig,
    /// Action scaling.
    pub action: ActionConfig,
    /// Observation scaling.
    pub observation: ObservationConfig,
    /// Reward shaping.
    pub reward: RewardConfig,
    /// Termination envelope.
    pub envelope: EnvelopeConfig,
    /// Paper A controller running inside the physics loop under the agent ("none",
    /// "ct", "ct-aftc", "ct-dzc", "ct-aftc-dzc").
    pub base_controller: BaseController,
    /// Meaning of the action when `base_controller` is set: "force" (default),
    /// "reference" or "gains". Formerly `residual_mode`, still accepted (the name the
    /// ROV's `action_mode` has always had).
    #[serde(alias = "residual_mode")]
    pub action_mode: ActionMode,
    /// Residual action scaling.
    pub residual: ResidualConfig,
    /// Gains and options of the base controller.
    pub controller: PaperAConfig,
    /// A model-predictive controller over the base: each agent step a sampling planner
    /// (`auv_core::plan::PlannerConfig`; horizon and tail in agent steps) plans a residual
    /// on the nominal model at the measured state, and the agent's action is added to it.
    /// Default none; `base_controller = "mpc"` sets it (README, "The MPC as a base").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mpc: Option<crate::plan::PlannerConfig>,
}

impl Default for DepthConfig {
    fn default() -> Self {
        Self::preset(Scenario::Randomized)
    }
}

impl TaskConfig for DepthConfig {
    type Scenario = Scenario;
    type Observation = ObservationConfig;
    type Reward = RewardConfig;
    type Envelope = EnvelopeConfig;
    const TUNED_FAMILY: Option<&'static str> = Some("Depth");
    const RENAMED_KEYS: &'static [(&'static str, &'static str)] = &[("residual_mode", "action_mode")];
    const SCENARIOS: &'static [(&'static str, Scenario)] = &[
        ("paper", Scenario::Paper),
        ("randomized", Scenario::Randomized),
        ("benchmark", Scenario::Benchmark),
        ("realistic", Scenario::Realistic),
    ];

    fn preset(scenario: Scenario) -> Self {
        DepthConfig::preset(scenario)
    }

    fn validate(&self) -> CoreResult<()> {
        DepthConfig::validate(self)
    }

    fn timing(&self) -> Timing {
        Timing::of(self.physics_dt, self.control_dt, self.episode_time)
    }

    fn observation_section(&self) -> &ObservationConfig {
        &self.observation
    }

    fn reward_section(&self) -> &RewardConfig {
        &self.reward
    }

    fn envelope_section(&self) -> &EnvelopeConfig {
        &self.envelope
    }

    fn action_dim(&self) -> usize {
        // 1 in reference-residual mode, 6 in gains mode, else 3.
        match (self.has_base(), self.action_mode) {
            (true, ActionMode::Reference) => 1,
            (true, ActionMode::Gains) => 6,
            _ => 3,
        }
    }

    fn has_base(&self) -> bool {
        self.base_controller != BaseController::None
    }

    fn mpc(&self) -> Option<&crate::plan::PlannerConfig> {
        self.mpc.as_ref()
    }

    fn without_mpc(mut self) -> Self {
        self.mpc = None;
        self
    }
}

impl DepthConfig {
    /// The defaults of a scenario.
    pub fn preset(scenario: Scenario) -> Self {
        let mut cfg = DepthConfig {
            physics_dt: 0.001,
            control_dt: 0.05,
            episode_time: 20.0,
            plant: RemusParams::default(),
            uncertainty: UncertaintyConfig::default(),
            dead_zone: DeadZoneConfig::default(),
            saturation: SaturationConfig::default(),
            actuator_dynamics: default_actuator_dynamics(),
            sensing: default_sensing(),
            events: RemusEventsConfig::default(),
            sea: RemusSeaConfig::default(),
            disturbance: DisturbanceConfig::default(),
            reference: ReferenceConfig::default(),
            initial: InitialConfig::default(),
            action: ActionConfig::default(),
            observation: ObservationConfig::default(),
            reward: RewardConfig::default(),
            envelope: EnvelopeConfig::default(),
            base_controller: BaseController::None,
            action_mode: ActionMode::Force,
            residual: ResidualConfig::default(),
            controller: PaperAConfig::default(),
            mpc: None,
        };
        match scenario {
            Scenario::Paper => {
                // A.3: every added-mass and hydrodynamic coefficient +20 %.
                for (name, s) in cfg.uncertainty.scale.entries_mut() {
                    if is_hydrodynamic(name) {
                        *s = 1.2;
                    }
                }
                cfg.reference.profile = ReferenceProfile::Constant;
            }
            Scenario::Randomized | Scenario::Benchmark | Scenario::Realistic => {
                cfg.uncertainty.randomize = true;
                cfg.dead_zone.randomize = true;
                cfg.disturbance.kind = DisturbanceKind::GaussMarkov;
                cfg.disturbance.randomize = true;
                cfg.initial.randomize = true;
            }
        }
        if matches!(scenario, Scenario::Benchmark | Scenario::Realistic) {
            cfg.saturation.enabled = true;
            cfg.saturation.limit = BENCHMARK_LIMITS;
            cfg.action.scale = BENCHMARK_LIMITS;
            // Full authority: base plus residual may reach any command within the limits.
            cfg.residual.force_scale = BENCHMARK_LIMITS;
            cfg.reward.kind = RewardKind::TrackingV1;
        }
        if scenario == Scenario::Realistic {
            cfg.actuator_dynamics.enabled = true;
            cfg.sensing.enabled = true;
            cfg.events.payload.enabled = true;
            cfg.sea.waves.enabled = true;
            cfg.sea.current.enabled = true;
            cfg.initial.depth_offset_range = REALISTIC_DEPTH_OFFSET;
            cfg.reward.kind = RewardKind::TrackingV2;
        }
        cfg
    }

    /// Checks every value; the error names the first offending field.
    pub fn validate(&self) -> CoreResult<()> {
        crate::config::check_timing(self.physics_dt, self.control_dt, self.episode_time)?;
        RemusModel::new(&self.plant, "plant.")?;
        self.validate_uncertainty()?;
        self.nominal_dead_zone_checked()?;
        check_range("dead_zone.scale_range", self.dead_zone.scale_range, 0.0)?;
        self.actuator_dynamics.validate("actuator_dynamics.")?;
        self.sensing.validate("sensing.")?;
        self.events.validate("events.")?;
        self.sea.validate("sea.")?;
        if self.saturation.enabled {
            self.saturation.validate("saturation.")?;
        }
        self.disturbance.validate("disturbance.")?;
        self.reference.validate("reference.")?;
        check_positive("action.scale", &self.action.scale)?;
        self.validate_sections()?;
        check_positive("residual.force_scale", &self.residual.force_scale)?;
        check_positive("residual.reference_scale", &[self.residual.reference_scale])?;
        let g = self.residual.gain_range;
        if !(g.is_finite() && g > 1.0 && g <= 100.0) {
            return Err(CoreError::config(
                "residual.gain_range",
                format!("must be in (1, 100], got {g}"),
            ));
        }
        self.controller.validate("controller.", self.physics_dt)?;
        self.validate_initial()?;
        Ok(())
    }

    fn nominal_dead_zone_checked(&self) -> CoreResult<DeadZone> {
        let dz = self.dead_zone.nominal();
        dz.validate("dead_zone.")?;
        Ok(dz)
    }

    /// The fixed plant and, when randomized, its most extreme corners must all be valid.
    fn validate_uncertainty(&self) -> CoreResult<()> {
        let u = &self.uncertainty;
        for (name, s) in u.scale.entries() {
            check_positive(&format!("uncertainty.scale.{name}"), &[s])?;
        }
        u.validate_ranges()?;
        let plant = self.plant.scaled(&u.scale);
        RemusModel::new(&plant, "uncertainty.scale.").map_err(|e| reword(e, "the scaled plant"))?;
        if u.randomize {
            // Diagonal entries m - X_udot etc. are smallest at the low corner and the
            // coupling is largest at the high corner: the worst case for definiteness.
            let (h, g) = (u.hydro_range, u.rigid_range);
            let mut worst = plant;
            worst.mass *= 1.0 - g;
            worst.iy *= 1.0 - g;
            worst.x_udot *= 1.0 - h;
            worst.z_wdot *= 1.0 - h;
            worst.m_qdot *= 1.0 - h;
            worst.z_qdot *= 1.0 + h;
            RemusModel::new(&worst, "uncertainty.").map_err(|e| reword(e, "the most extreme randomized plant"))?;
        }
        Ok(())
    }

    fn validate_initial(&self) -> CoreResult<()> {
        let i = &self.initial;
        for (name, v) in [
            ("depth_offset", i.depth_offset),
            ("pitch", i.pitch),
            ("surge", i.surge),
            ("heave", i.heave),
            ("pitch_rate", i.pitch_rate),
        ] {
            if !v.is_finite() {
                return Err(CoreError::config(
                    format!("initial.{name}"),
                    format!("must be finite, got {v}"),
                ));
            }
        }
        check_non_negative("initial.depth_offset_range", &[i.depth_offset_range])?;
        check_non_negative("initial.pitch_range", &[i.pitch_range])?;
        check_non_negative("initial.heave_range", &[i.heave_range])?;
        check_non_negative("initial.pitch_rate_range", &[i.pitch_rate_range])?;
        check_range("initial.surge_range", i.surge_range, f64::MIN)?;
        // An initial state beyond the divergence limit could never be simulated.
        let limit = self.envelope.divergence_limit;
        for (name, v) in [
            ("depth_offset", i.depth_offset),
            ("pitch", i.pitch),
            ("surge", i.surge),
            ("heave", i.heave),
            ("pitch_rate", i.pitch_rate),
            ("depth_offset_range", i.depth_offset_range),
            ("pitch_range", i.pitch_range),
            ("surge_range[0]", i.surge_range[0]),
            ("surge_range[1]", i.surge_range[1]),
            ("heave_range", i.heave_range),
            ("pitch_rate_range", i.pitch_rate_range),
        ] {
            if v.is_nan() || v.abs() > limit / 4.0 {
                return Err(CoreError::config(
                    format!("initial.{name}"),
                    format!("must stay within a quarter of envelope.divergence_limit ({limit}), got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// The configuration of `scenario` with the JSON object `overrides` merged in,
/// parsed with unknown keys rejected and validated.
pub fn resolve_config(scenario: &str, overrides: &str) -> CoreResult<DepthConfig> {
    DepthConfig::resolve(scenario, overrides)
}

fn reword(err: CoreError, what: &str) -> CoreError {
    match err {
        CoreError::Config { field, reason } => CoreError::Config {
            field,
            reason: format!("{what} is invalid: {reason}"),
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn realistic_is_the_benchmark_with_every_process_on_and_a_near_start() {
        let (bench, real) = (
            DepthConfig::preset(Scenario::Benchmark),
            DepthConfig::preset(Scenario::Realistic),
        );
        assert!(!bench.actuator_dynamics.enabled && !bench.sensing.enabled && !bench.sea.waves.enabled);
        assert!(real.actuator_dynamics.enabled && real.sensing.enabled && real.events.payload.enabled);
        assert!(real.sea.waves.enabled && real.sea.current.enabled);
        assert_eq!(real.reward.kind, RewardKind::TrackingV2);
        assert_eq!(real.initial.depth_offset_range, REALISTIC_DEPTH_OFFSET);
        assert_eq!(
            (real.saturation.limit, real.action.scale),
            (bench.saturation.limit, bench.action.scale)
        );
        real.validate().unwrap();
    }

    #[test]
    fn overrides_reach_nested_parameters() {
        let cfg = resolve_config(
            "paper",
            r#"{"plant": {"mass": 40}, "disturbance": {"kind": "uniform"}}"#,
        )
        .unwrap();
        assert_eq!(cfg.plant.mass, 40.0);
        assert_eq!(cfg.disturbance.kind, DisturbanceKind::Uniform);
        assert_eq!(cfg.uncertainty.scale.z_ww, 1.2);
        let err = resolve_config("paper", r#"{"plant": {"mass": -3}}"#).unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "plant.mass"));
        let err = resolve_config("paper", r#"{"disturbance": {"kind": "storm"}}"#).unwrap_err();
        assert!(
            matches!(err, CoreError::Config { ref field, .. } if field == "disturbance.kind"),
            "{err:?}"
        );
        assert!(resolve_config("calm", "{}").is_err());
    }

    #[test]
    fn presets_validate() {
        DepthConfig::preset(Scenario::Paper).validate().unwrap();
        DepthConfig::preset(Scenario::Randomized).validate().unwrap();
        assert_eq!(DepthConfig::default().substeps(), 50);
        assert_eq!(DepthConfig::default().max_steps(), 400);
    }

    #[test]
    fn control_dt_must_be_a_whole_number_of_physics_steps() {
        let cfg = DepthConfig {
            control_dt: 0.0505,
            ..DepthConfig::default()
        };
        let err = cfg.validate().unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "control_dt"));
        let cfg = DepthConfig {
            physics_dt: 0.0,
            ..DepthConfig::default()
        };
        assert!(matches!(cfg.validate().unwrap_err(), CoreError::Config { ref field, .. } if field == "physics_dt"));
    }

    #[test]
    fn model_coriolis_true_is_refused_rather_than_ignored() {
        let err = resolve_config("paper", r#"{"controller": {"model_coriolis": true}}"#).unwrap_err();
        assert!(
            matches!(&err, CoreError::Config { field, .. } if field == "controller.model_coriolis"),
            "{err:?}"
        );
        assert!(resolve_config("paper", r#"{"controller": {"model_coriolis": false}}"#).is_ok());
    }

    #[test]
    fn residual_mode_is_the_former_name_of_action_mode() {
        let new = resolve_config("paper", r#"{"base_controller": "ct", "action_mode": "gains"}"#).unwrap();
        let old = resolve_config("paper", r#"{"base_controller": "ct", "residual_mode": "gains"}"#).unwrap();
        assert_eq!((new.action_mode, new.action_dim()), (ActionMode::Gains, 6));
        assert_eq!(old, new);
        let err = resolve_config("paper", r#"{"residual_mode": "gains", "action_mode": "force"}"#).unwrap_err();
        assert!(
            matches!(err, CoreError::Config { ref field, .. } if field == "residual_mode"),
            "{err:?}"
        );
        let err = resolve_config("paper", r#"{"residual_mode": "sideways"}"#).unwrap_err();
        assert!(
            matches!(err, CoreError::Config { ref field, .. } if field == "action_mode"),
            "{err:?}"
        );
        // A configuration saved before the rename (a state, a policy manifest) parses as it is.
        let mut saved = serde_json::to_value(&new).unwrap();
        let map = saved.as_object_mut().unwrap();
        let mode = map.remove("action_mode").unwrap();
        map.insert("residual_mode".into(), mode);
        assert_eq!(serde_json::from_value::<DepthConfig>(saved).unwrap(), new);
        // It is written under the new name only.
        let json = serde_json::to_string(&DepthConfig::default()).unwrap();
        assert!(json.contains(r#""action_mode":"force""#) && !json.contains("residual_mode"));
    }

    #[test]
    fn a_randomized_range_that_breaks_definiteness_is_rejected() {
        let mut cfg = DepthConfig::default();
        cfg.plant.z_qdot = -15.0;
        cfg.uncertainty.hydro_range = 0.9;
        cfg.uncertainty.rigid_range = 0.9;
        assert!(cfg.validate().is_err());
    }
}
