//! `AUVPitch-v0` configuration: timing, the REMUS plant and its actuators (the depth
//! env's sections, same keys), the pitch reference, scaling, reward and envelope.

use serde::{Deserialize, Serialize};

use crate::config::{check_non_negative, check_positive, check_range};
use crate::error::{CoreError, CoreResult};
use crate::sim::sections::{DEFAULT_CLIP, DEFAULT_DIVERGENCE_LIMIT};
use crate::sim::{EnvelopeSection, ObservationSection, RewardSection, TaskConfig, Timing};
use crate::vehicles::remus::actuators::{default_actuator_dynamics, ActuatorDynamicsConfig, SaturationConfig};
use crate::vehicles::remus::disturbance::{DisturbanceConfig, DisturbanceKind};
use crate::vehicles::remus::events::RemusEventsConfig;
use crate::vehicles::remus::sea::RemusSeaConfig;
use crate::vehicles::remus::sensors::{default_sensing, SensingConfig};
use crate::vehicles::remus::uncertainty::{DeadZoneConfig, UncertaintyConfig};
use crate::vehicles::remus::{RemusModel, RemusParams};

/// Named presets of [`PitchConfig`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Scenario {
    /// Nominal plant and dead zone, no disturbance, fixed sinusoidal reference.
    Nominal,
    /// Plant, dead zone, disturbance, reference and initial pitch drawn per episode.
    Randomized,
}

impl Scenario {
    /// Parses `"nominal"` or `"randomized"`.
    pub fn from_name(name: &str) -> CoreResult<Self> {
        PitchConfig::scenario(name)
    }
}

/// The pitch reference theta_d(t) = offset + amplitude sin(2 pi t / period + phase).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PitchReferenceConfig {
    /// Mean pitch [rad]. Default 0.
    pub offset: f64,
    /// Amplitude [rad], >= 0. Default 0.2.
    pub amplitude: f64,
    /// Period [s], > 0. Default 10.
    pub period: f64,
    /// Draw amplitude ~ U(0, amplitude) and phase ~ U(0, 2 pi) per episode (stream Reference).
    pub randomize: bool,
}

impl Default for PitchReferenceConfig {
    fn default() -> Self {
        Self {
            offset: 0.0,
            amplitude: 0.2,
            period: 10.0,
            randomize: false,
        }
    }
}

/// Initial state: x = z = w = 0, the given surge, pitch and pitch rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PitchInitialConfig {
    /// Surge u(0) [m/s]. Default 2.
    pub surge: f64,
    /// Pitch theta(0) [rad]. Default 0.
    pub pitch: f64,
    /// Pitch rate q(0) [rad/s]. Default 0.
    pub pitch_rate: f64,
    /// Add U(-pitch_range, pitch_range) to theta(0) per episode (stream Initial).
    pub randomize: bool,
    /// [rad], >= 0. Default 0.2.
    pub pitch_range: f64,
}

impl Default for PitchInitialConfig {
    fn default() -> Self {
        Self {
            surge: 2.0,
            pitch: 0.0,
            pitch_rate: 0.0,
            randomize: false,
            pitch_range: 0.2,
        }
    }
}

/// Observation scaling: [e_theta, e_q, theta, q, u - u(0)] / scales, previous action
/// (the rules of every task's `observation`: [`crate::sim::sections`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PitchObservationConfig {
    /// [rad]. Default 0.5.
    pub pitch_scale: f64,
    /// [rad/s]. Default 0.5.
    pub pitch_rate_scale: f64,
    /// [m/s]. Default 1.
    pub surge_scale: f64,
    /// Every component is clipped to [-clip, clip], in (0, 1e6]. Default 5.
    pub clip: f64,
    /// How many earlier observations follow the current one, newest first, each as
    /// the task writes it (previous action included), 0..=32; at reset they repeat
    /// the first. Default 0 (none). What a fault, a delay or a bias shows over time.
    #[serde(default, skip_serializing_if = "crate::sim::sections::no_history")]
    pub history: usize,
}

impl Default for PitchObservationConfig {
    fn default() -> Self {
        Self {
            pitch_scale: 0.5,
            pitch_rate_scale: 0.5,
            surge_scale: 1.0,
            clip: DEFAULT_CLIP,
            history: 0,
        }
    }
}

impl ObservationSection for PitchObservationConfig {
    fn scales(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("pitch_scale", self.pitch_scale),
            ("pitch_rate_scale", self.pitch_rate_scale),
            ("surge_scale", self.surge_scale),
        ]
    }

    fn clip(&self) -> f64 {
        self.clip
    }

    fn history(&self) -> usize {
        self.history
    }
}

/// Reward `1 - sum_k w_k c_k`, every cost in [0, 1].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PitchRewardConfig {
    /// Weight of min(|theta_d - theta| / pitch_scale, 1). Default 0.6.
    pub pitch_weight: f64,
    /// [rad]. Default 0.3.
    pub pitch_scale: f64,
    /// Weight of min(|theta_d' - q| / pitch_rate_scale, 1). Default 0.2.
    pub pitch_rate_weight: f64,
    /// [rad/s]. Default 0.5.
    pub pitch_rate_scale: f64,
    /// Weight of a^2. Default 0.1.
    pub effort_weight: f64,
    /// Weight of (a - a_prev)^2 / 4. Default 0.1.
    pub rate_weight: f64,
}

impl Default for PitchRewardConfig {
    fn default() -> Self {
        Self {
            pitch_weight: 0.6,
            pitch_scale: 0.3,
            pitch_rate_weight: 0.2,
            pitch_rate_scale: 0.5,
            effort_weight: 0.1,
            rate_weight: 0.1,
        }
    }
}

impl PitchRewardConfig {
    /// Sum of the weights: the reward lies in [1 - total, 1].
    pub fn total_weight(&self) -> f64 {
        self.pitch_weight + self.pitch_rate_weight + self.effort_weight + self.rate_weight
    }
}

impl RewardSection for PitchRewardConfig {
    fn weights(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("pitch_weight", self.pitch_weight),
            ("pitch_rate_weight", self.pitch_rate_weight),
            ("effort_weight", self.effort_weight),
            ("rate_weight", self.rate_weight),
        ]
    }

    fn scales(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("pitch_scale", self.pitch_scale),
            ("pitch_rate_scale", self.pitch_rate_scale),
        ]
    }
}

/// The safe envelope; leaving it terminates the episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PitchEnvelopeConfig {
    /// |theta_d - theta| limit [rad]. Default 1.
    pub max_pitch_error: f64,
    /// |q| limit [rad/s]. Default 3.
    pub max_pitch_rate: f64,
    /// Any state component beyond this magnitude (or non-finite) counts as diverged. Default 1e6.
    pub divergence_limit: f64,
}

impl Default for PitchEnvelopeConfig {
    fn default() -> Self {
        Self {
            max_pitch_error: 1.0,
            max_pitch_rate: 3.0,
            divergence_limit: DEFAULT_DIVERGENCE_LIMIT,
        }
    }
}

impl EnvelopeSection for PitchEnvelopeConfig {
    fn limits(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("max_pitch_error", self.max_pitch_error),
            ("max_pitch_rate", self.max_pitch_rate),
        ]
    }

    fn divergence_limit(&self) -> f64 {
        self.divergence_limit
    }
}

/// The complete `AUVPitch-v0` configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PitchConfig {
    /// Physics (RK4) step [s]. Default 0.001.
    pub physics_dt: f64,
    /// Agent step [s]: a whole number of physics steps. Default 0.05.
    pub control_dt: f64,
    /// Episode length [s]. Default 10.
    pub episode_time: f64,
    /// Nominal REMUS model.
    pub plant: RemusParams,
    /// Plant uncertainty (as in `AUVDepth-v0`).
    pub uncertainty: UncertaintyConfig,
    /// Actuator dead zone on [X, Z, M] (as in `AUVDepth-v0`).
    pub dead_zone: DeadZoneConfig,
    /// Actuator saturation (before the dead zone).
    pub saturation: SaturationConfig,
    /// Actuator lag and rate limit on [X, Z, M] (before the saturation). Default off.
    pub actuator_dynamics: ActuatorDynamicsConfig<3>,
    /// Sensors on [x, z, theta, u, w, q]: what the agent sees. Default off.
    pub sensing: SensingConfig<6>,
    /// Unannounced events: a change of net buoyancy. Default none.
    pub events: RemusEventsConfig,
    /// Waves and a current. Default calm water.
    pub sea: RemusSeaConfig,
    /// External disturbance on [X, Z, M].
    pub disturbance: DisturbanceConfig,
    /// Constant surge force X [N] held over the episode (the action is the pitch moment). Default 0.
    pub surge_force: f64,
    /// Pitch moment for action +1 [N m], > 0. Default 50.
    pub action_scale: f64,
    /// Pitch reference.
    pub reference: PitchReferenceConfig,
    /// Initial state.
    pub initial: PitchInitialConfig,
    /// Observation scaling.
    pub observation: PitchObservationConfig,
    /// Reward shaping.
    pub reward: PitchRewardConfig,
    /// Termination envelope.
    pub envelope: PitchEnvelopeConfig,
}

impl Default for PitchConfig {
    fn default() -> Self {
        Self::preset(Scenario::Randomized)
    }
}

impl TaskConfig for PitchConfig {
    type Scenario = Scenario;
    type Observation = PitchObservationConfig;
    type Reward = PitchRewardConfig;
    type Envelope = PitchEnvelopeConfig;
    const SCENARIOS: &'static [(&'static str, Scenario)] =
        &[("nominal", Scenario::Nominal), ("randomized", Scenario::Randomized)];

    fn preset(scenario: Scenario) -> Self {
        PitchConfig::preset(scenario)
    }

    fn validate(&self) -> CoreResult<()> {
        PitchConfig::validate(self)
    }

    fn timing(&self) -> Timing {
        Timing::of(self.physics_dt, self.control_dt, self.episode_time)
    }

    fn observation_section(&self) -> &PitchObservationConfig {
        &self.observation
    }

    fn reward_section(&self) -> &PitchRewardConfig {
        &self.reward
    }

    fn envelope_section(&self) -> &PitchEnvelopeConfig {
        &self.envelope
    }

    fn action_dim(&self) -> usize {
        // The pitch moment.
        1
    }
}

impl PitchConfig {
    /// The defaults of a scenario.
    pub fn preset(scenario: Scenario) -> Self {
        let mut cfg = PitchConfig {
            physics_dt: 0.001,
            control_dt: 0.05,
            episode_time: 10.0,
            plant: RemusParams::default(),
            uncertainty: UncertaintyConfig::default(),
            dead_zone: DeadZoneConfig::default(),
            saturation: SaturationConfig::default(),
            actuator_dynamics: default_actuator_dynamics(),
            sensing: default_sensing(),
            events: RemusEventsConfig::default(),
            sea: RemusSeaConfig::default(),
            disturbance: DisturbanceConfig::default(),
            surge_force: 0.0,
            action_scale: 50.0,
            reference: PitchReferenceConfig::default(),
            initial: PitchInitialConfig::default(),
            observation: PitchObservationConfig::default(),
            reward: PitchRewardConfig::default(),
            envelope: PitchEnvelopeConfig::default(),
        };
        cfg.disturbance.kind = DisturbanceKind::None;
        if scenario == Scenario::Randomized {
            cfg.uncertainty.randomize = true;
            cfg.dead_zone.randomize = true;
            cfg.disturbance.kind = DisturbanceKind::GaussMarkov;
            cfg.disturbance.randomize = true;
            cfg.reference.randomize = true;
            cfg.initial.randomize = true;
        }
        cfg
    }

    /// Checks every value; the error names the first offending field.
    pub fn validate(&self) -> CoreResult<()> {
        crate::config::check_timing(self.physics_dt, self.control_dt, self.episode_time)?;
        RemusModel::new(&self.plant, "plant.")?;
        self.uncertainty.validate_ranges()?;
        self.dead_zone.nominal().validate("dead_zone.")?;
        check_range("dead_zone.scale_range", self.dead_zone.scale_range, 0.0)?;
        self.actuator_dynamics.validate("actuator_dynamics.")?;
        self.sensing.validate("sensing.")?;
        self.events.validate("events.")?;
        self.sea.validate("sea.")?;
        if self.saturation.enabled {
            self.saturation.validate("saturation.")?;
        }
        self.disturbance.validate("disturbance.")?;
        if !self.surge_force.is_finite() {
            return Err(CoreError::config("surge_force", "must be finite"));
        }
        check_positive("action_scale", &[self.action_scale])?;
        let r = &self.reference;
        if !r.offset.is_finite() || r.offset.abs() > 1.0 {
            return Err(CoreError::config("reference.offset", "must be in [-1, 1] rad"));
        }
        check_non_negative("reference.amplitude", &[r.amplitude])?;
        check_positive("reference.period", &[r.period])?;
        let i = &self.initial;
        for (name, v) in [("surge", i.surge), ("pitch", i.pitch), ("pitch_rate", i.pitch_rate)] {
            if !v.is_finite() || v.abs() > 10.0 {
                return Err(CoreError::config(format!("initial.{name}"), "must be in [-10, 10]"));
            }
        }
        check_non_negative("initial.pitch_range", &[i.pitch_range])?;
        self.validate_sections()
    }
}

/// The configuration of `scenario` with the JSON object `overrides` merged in,
/// parsed with unknown keys rejected and validated.
pub fn resolve_config(scenario: &str, overrides: &str) -> CoreResult<PitchConfig> {
    PitchConfig::resolve(scenario, overrides)
}
