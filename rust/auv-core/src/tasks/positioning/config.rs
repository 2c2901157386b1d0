//! `ROVPositioning` configuration: every physical and task parameter with units and
//! defaults, and the three scenario presets (Paper B's Case 1 and Case 2, randomized).

use serde::{Deserialize, Serialize};

use super::task_config::{
    validate_scaling, ActionConfig, ActionMode, EnvelopeConfig, ObservationConfig, ResidualConfig, RewardConfig,
};
use crate::config::check_non_negative;
use crate::error::{CoreError, CoreResult};
use crate::processes::pose_reference::{RovReferenceConfig, RovReferenceKind};
use crate::sim::objective::RewardKind;
use crate::sim::{TaskConfig, Timing};
use crate::vehicles::rov::control::{RovBaseController, RovControllerConfig};
use crate::vehicles::rov::disturbance::RovDisturbanceConfig;
use crate::vehicles::rov::events::RovEventsConfig;
use crate::vehicles::rov::model::RovModel;
use crate::vehicles::rov::params::RovParams;
use crate::vehicles::rov::sea::RovSeaConfig;
use crate::vehicles::rov::sensors::{default_sensing, SensingConfig};
use crate::vehicles::rov::thrusters::{default_actuator_dynamics, ActuatorDynamicsConfig, ThrusterConfig};
use crate::vehicles::rov::uncertainty::UncertaintyConfig;
use crate::vehicles::rov::THRUSTERS;

/// Named presets of [`RovConfig`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Scenario {
    /// B.7 Case 1: regulation to (2.5 m, 2 m, 0 m, pi/2) from rest at the origin, 60 s.
    Case1,
    /// B.7 Case 2: five waypoints, quintic blends over 30 s segments, 180 s.
    Case2,
    /// Random waypoint path, plant, dead zones, disturbance and initial state, 30 s.
    Randomized,
    /// The fair benchmark (the default of `ROVPositioning-v1`): `randomized` with every
    /// thruster command limited to `BENCHMARK_COMMAND_LIMIT`, the agent's action and
    /// residual spanning the limits, and the tracking-v1 reward.
    Benchmark,
    /// Realistic conditions (the default of `ROVPositioning-v2`): `benchmark` with every
    /// process on at its defaults (thruster lag, sensing, a payload change, a thruster
    /// fault and a current), the tracking-v2 reward, and a start within
    /// `REALISTIC_POSE_RANGE` of the path's origin.
    Realistic,
}

/// Half-widths of the initial pose offset of the `realistic` scenario [m, m, m, rad].
pub const REALISTIC_POSE_RANGE: [f64; 4] = [0.2, 0.2, 0.2, 0.1];

/// Thruster command limit of the benchmark [units of Omega|Omega|]: AFSMC saturates in
/// large transients and still succeeds on every case.
pub const BENCHMARK_COMMAND_LIMIT: f64 = 30.0;
/// About the largest body force the limited thrusters deliver through their nominal
/// dead zones along each axis of the default layout (surge: 0.707 x (2 x 28 + 2 x 21.6);
/// heave: between 4 x 21.6 down and 4 x 28 up; yaw: 0.354 x the same): the agent's full
/// force range in the benchmark [N, N, N, N m].
pub const BENCHMARK_FORCE_RANGE: [f64; 4] = [70.0, 70.0, 100.0, 35.0];

impl Scenario {
    /// Parses `"case1"`, `"case2"` or `"randomized"`.
    pub fn from_name(name: &str) -> CoreResult<Self> {
        RovConfig::scenario(name)
    }
}

/// Initial state of an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialConfig {
    /// Pose [x, y, z, psi] at t = 0 [m, m, m, rad]. Default 0 (B.7).
    pub pose: [f64; 4],
    /// Body velocity [v_x, v_y, v_z, w_z] at t = 0 [m/s, m/s, m/s, rad/s]. Default 0 (at rest).
    pub velocity: [f64; 4],
    /// Add U(-range, range) per component per episode (stream Initial). Default false.
    pub randomize: bool,
    /// Randomized: pose offset half-widths [m, m, m, rad], >= 0. Default (0.5, 0.5, 0.5, 0.3).
    pub pose_range: [f64; 4],
    /// Randomized: velocity half-widths [m/s, m/s, m/s, rad/s], >= 0. Default 0.1.
    pub velocity_range: [f64; 4],
}

impl Default for InitialConfig {
    fn default() -> Self {
        Self {
            pose: [0.0; 4],
            velocity: [0.0; 4],
            randomize: false,
            pose_range: [0.5, 0.5, 0.5, 0.3],
            velocity_range: [0.1; 4],
        }
    }
}

/// The complete `ROVPositioning` configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RovConfig {
    /// Physics (RK4) step [s], > 0. Default 0.001 (B.7).
    pub physics_dt: f64,
    /// Agent step [s]: a whole number of physics steps. Default 0.05.
    pub control_dt: f64,
    /// Episode length [s]; truncation when reached. Default per scenario: 60, 180, 30.
    pub episode_time: f64,
    /// Nominal ROV model (what the controllers' estimates derive from).
    pub plant: RovParams,
    /// Plant uncertainty relative to `plant`.
    pub uncertainty: UncertaintyConfig,
    /// Thruster geometry, dead zones and command conversion.
    pub thrusters: ThrusterConfig,
    /// Thruster lag and rate limit on the commands u (before the limit and the dead
    /// zones). Default off.
    pub actuator_dynamics: ActuatorDynamicsConfig<THRUSTERS>,
    /// Sensors on [x, y, z, psi, v_x, v_y, v_z, w_z]: what the base controller and the
    /// agent see. Default off.
    pub sensing: SensingConfig<8>,
    /// Unannounced events: a payload change and a thruster fault. Default none.
    pub events: RovEventsConfig,
    /// A current. Default none.
    pub sea: RovSeaConfig,
    /// External disturbance d.
    pub disturbance: RovDisturbanceConfig,
    /// Pose reference.
    pub reference: RovReferenceConfig,
    /// Initial state.
    pub initial: InitialConfig,
    /// What the action commands: "force" (4), "thrusters" (8) or, with a base
    /// controller, "gains" (8). Default "force". The AUV's key of the same name.
    pub action_mode: ActionMode,
    /// Action scaling without a base controller.
    pub action: ActionConfig,
    /// Observation scaling.
    pub observation: ObservationConfig,
    /// Reward shaping.
    pub reward: RewardConfig,
    /// Termination envelope.
    pub envelope: EnvelopeConfig,
    /// Paper B controller running under the agent: "none", "smc" or "afsmc". Default "none".
    pub base_controller: RovBaseController,
    /// Residual scaling when `base_controller` is set.
    pub residual: ResidualConfig,
    /// Gains and design model of the base controller.
    pub controller: RovControllerConfig,
    /// A model-predictive controller over the base: each agent step a sampling planner
    /// (`auv_core::plan::PlannerConfig`; horizon and tail in agent steps) plans a residual
    /// on the nominal model at the measured state, and the agent's action is added to it.
    /// Default none; `base_controller = "mpc"` sets it (README, "The MPC as a base").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mpc: Option<crate::plan::PlannerConfig>,
}

impl Default for RovConfig {
    fn default() -> Self {
        Self::preset(Scenario::Randomized)
    }
}

impl TaskConfig for RovConfig {
    type Scenario = Scenario;
    type Observation = ObservationConfig;
    type Reward = RewardConfig;
    type Envelope = EnvelopeConfig;
    const TUNED_FAMILY: Option<&'static str> = Some("Rov");
    const SCENARIOS: &'static [(&'static str, Scenario)] = &[
        ("case1", Scenario::Case1),
        ("case2", Scenario::Case2),
        ("randomized", Scenario::Randomized),
        ("benchmark", Scenario::Benchmark),
        ("realistic", Scenario::Realistic),
    ];

    fn preset(scenario: Scenario) -> Self {
        RovConfig::preset(scenario)
    }

    fn validate(&self) -> CoreResult<()> {
        RovConfig::validate(self)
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
        // 4 forces, 8 thruster commands, or 8 gain factors.
        match self.action_mode {
            ActionMode::Force => 4,
            ActionMode::Thrusters | ActionMode::Gains => 8,
        }
    }

    fn has_base(&self) -> bool {
        self.base_controller != RovBaseController::None
    }

    fn mpc(&self) -> Option<&crate::plan::PlannerConfig> {
        self.mpc.as_ref()
    }

    fn without_mpc(mut self) -> Self {
        self.mpc = None;
        self
    }
}

impl RovConfig {
    /// The defaults of a scenario.
    pub fn preset(scenario: Scenario) -> Self {
        let mut cfg = RovConfig {
            physics_dt: 0.001,
            control_dt: 0.05,
            episode_time: 60.0,
            plant: RovParams::default(),
            uncertainty: UncertaintyConfig::default(),
            thrusters: ThrusterConfig::default(),
            actuator_dynamics: default_actuator_dynamics(),
            sensing: default_sensing(),
            events: RovEventsConfig::default(),
            sea: RovSeaConfig::default(),
            disturbance: RovDisturbanceConfig::default(),
            reference: RovReferenceConfig::default(),
            initial: InitialConfig::default(),
            action_mode: ActionMode::Force,
            action: ActionConfig::default(),
            observation: ObservationConfig::default(),
            reward: RewardConfig::default(),
            envelope: EnvelopeConfig::default(),
            base_controller: RovBaseController::None,
            residual: ResidualConfig::default(),
            controller: RovControllerConfig::default(),
            mpc: None,
        };
        match scenario {
            Scenario::Case1 => {}
            Scenario::Case2 => {
                cfg.reference.kind = RovReferenceKind::Waypoints;
                cfg.episode_time = 180.0;
            }
            Scenario::Randomized | Scenario::Benchmark | Scenario::Realistic => {
                cfg.episode_time = 30.0;
                cfg.reference.kind = RovReferenceKind::Waypoints;
                cfg.reference.randomize = true;
                cfg.reference.waypoint_count = 3;
                cfg.reference.segment_time = 8.0;
                cfg.uncertainty.randomize = true;
                cfg.thrusters.dead_zone.randomize = true;
                cfg.disturbance.randomize = true;
                cfg.disturbance.bias_range = [2.0, 2.0, 2.0, 0.5];
                cfg.initial.randomize = true;
            }
        }
        if matches!(scenario, Scenario::Benchmark | Scenario::Realistic) {
            cfg.thrusters.saturate = true;
            cfg.thrusters.command_limit = BENCHMARK_COMMAND_LIMIT;
            cfg.action.force_scale = BENCHMARK_FORCE_RANGE;
            cfg.action.thruster_scale = BENCHMARK_COMMAND_LIMIT;
            cfg.residual.force_scale = BENCHMARK_FORCE_RANGE;
            cfg.residual.thruster_scale = BENCHMARK_COMMAND_LIMIT;
            cfg.reward.kind = RewardKind::TrackingV1;
        }
        if scenario == Scenario::Realistic {
            cfg.actuator_dynamics.enabled = true;
            cfg.sensing.enabled = true;
            cfg.events.payload.enabled = true;
            cfg.events.thruster_fault.enabled = true;
            cfg.sea.current.enabled = true;
            cfg.initial.pose_range = REALISTIC_POSE_RANGE;
            cfg.reward.kind = RewardKind::TrackingV2;
        }
        cfg
    }

    /// Checks every value; the error names the first offending field.
    pub fn validate(&self) -> CoreResult<()> {
        crate::config::check_timing(self.physics_dt, self.control_dt, self.episode_time)?;
        RovModel::new(&self.plant, "plant.")?;
        self.uncertainty.validate(&self.plant)?;
        self.thrusters.validate("thrusters.")?;
        self.actuator_dynamics.validate("actuator_dynamics.")?;
        self.sensing.validate("sensing.")?;
        self.events.validate("events.")?;
        self.sea.validate("sea.")?;
        self.disturbance.validate("disturbance.")?;
        self.reference.validate("reference.")?;
        validate_scaling(&self.action, &self.residual)?;
        self.validate_sections()?;
        self.controller.validate("controller.", self.physics_dt)?;
        if self.action_mode == ActionMode::Gains && !self.has_base() {
            return Err(CoreError::config(
                "action_mode",
                "\"gains\" schedules a base controller's gains: set base_controller",
            ));
        }
        if self.action_mode == ActionMode::Gains && self.base_controller == RovBaseController::Pid {
            return Err(CoreError::config(
                "action_mode",
                "\"gains\" schedules the sliding-mode controllers' lambda and switching gain; the PID has neither",
            ));
        }
        self.validate_initial()
    }

    fn validate_initial(&self) -> CoreResult<()> {
        let i = &self.initial;
        let limit = self.envelope.divergence_limit;
        for (name, a) in [("pose", &i.pose), ("velocity", &i.velocity)] {
            if let Some(k) = a.iter().position(|v| v.is_nan() || v.abs() > limit / 4.0) {
                return Err(CoreError::config(
                    format!("initial.{name}[{k}]"),
                    format!("must be finite and within a quarter of envelope.divergence_limit ({limit})"),
                ));
            }
        }
        check_non_negative("initial.pose_range", &i.pose_range)?;
        check_non_negative("initial.velocity_range", &i.velocity_range)?;
        for (name, a) in [("pose_range", &i.pose_range), ("velocity_range", &i.velocity_range)] {
            if let Some(k) = a.iter().position(|v| *v > limit / 4.0) {
                return Err(CoreError::config(
                    format!("initial.{name}[{k}]"),
                    format!("must stay within a quarter of envelope.divergence_limit ({limit})"),
                ));
            }
        }
        Ok(())
    }
}

/// The configuration of `scenario` with the JSON object `overrides` merged in,
/// parsed with unknown keys rejected and validated.
pub fn resolve_config(scenario: &str, overrides: &str) -> CoreResult<RovConfig> {
    RovConfig::resolve(scenario, overrides)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn realistic_is_the_benchmark_with_every_process_on_and_a_near_start() {
        let (bench, real) = (
            RovConfig::preset(Scenario::Benchmark),
            RovConfig::preset(Scenario::Realistic),
        );
        assert!(!bench.actuator_dynamics.enabled && !bench.sensing.enabled && !bench.sea.current.enabled);
        assert!(real.actuator_dynamics.enabled && real.sensing.enabled && real.sea.current.enabled);
        assert!(real.events.payload.enabled && real.events.thruster_fault.enabled);
        assert_eq!(real.reward.kind, RewardKind::TrackingV2);
        assert_eq!(real.initial.pose_range, REALISTIC_POSE_RANGE);
        assert_eq!(real.thrusters.command_limit, bench.thrusters.command_limit);
        real.validate().unwrap();
    }
    use crate::processes::pose_reference::Blend;

    #[test]
    fn presets_validate_and_have_the_documented_sizes() {
        for s in [Scenario::Case1, Scenario::Case2, Scenario::Randomized] {
            RovConfig::preset(s).validate().unwrap();
        }
        let c = RovConfig::default();
        assert_eq!((c.substeps(), c.max_steps(), c.action_dim()), (50, 600, 4));
        assert_eq!(RovConfig::preset(Scenario::Case2).max_steps(), 3600);
    }

    #[test]
    fn overrides_reach_nested_parameters_and_errors_name_the_key() {
        let cfg = resolve_config(
            "case2",
            r#"{"reference": {"blend": "steps"}, "base_controller": "afsmc", "action_mode": "thrusters",
                "thrusters": {"dead_zone": {"m_l": [1, 1, 1, 1, 1, 1, 1, 0.5]}}}"#,
        )
        .unwrap();
        assert_eq!(cfg.reference.blend, Blend::Steps);
        assert_eq!(cfg.base_controller, RovBaseController::Afsmc);
        assert_eq!(cfg.action_dim(), 8);
        assert_eq!(cfg.thrusters.dead_zone.m_l[7], 0.5);
        let err = resolve_config(
            "case1",
            r#"{"thrusters": {"dead_zone": {"delta_l": [0, 0, 0, 1, 0, 0, 0, 0]}}}"#,
        )
        .unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "thrusters.dead_zone.delta_l[3]"));
        let err = resolve_config("case1", r#"{"plant": {"mass": [80, 80, 100, -1]}}"#).unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "plant.mass[3]"));
        let err = resolve_config("case1", r#"{"controller": {"lamda": 1}}"#).unwrap_err();
        assert!(matches!(err, CoreError::UnknownKey { ref field, .. } if field == "controller.lamda"));
        let err = resolve_config("case1", r#"{"base_controller": "lqr"}"#).unwrap_err();
        assert!(
            matches!(err, CoreError::Config { ref field, .. } if field == "base_controller"),
            "{err:?}"
        );
        assert!(resolve_config("case3", "{}").is_err());
    }

    #[test]
    fn control_dt_must_be_a_whole_number_of_physics_steps() {
        let cfg = RovConfig {
            control_dt: 0.0505,
            ..RovConfig::default()
        };
        assert!(matches!(cfg.validate().unwrap_err(), CoreError::Config { ref field, .. } if field == "control_dt"));
    }
}
