//! Paper B's decentralized sliding-mode controllers in the inertial frame (B.4):
//! the boundary-layer SMC (Slotine, d_hat = 0) and the adaptive fuzzy SMC (AFSMC),
//! tau_bar_i = k_hat_i + h_hat_i + d_hat_i(s_i) + m_hat_i (x''_d,i - lambda_i x~'_i) - K_i sat(s_i / phi_i).

use serde::{Deserialize, Serialize};

use super::fuzzy::{check_centers, AdaptiveTsk, MAX_SETS};
use super::model::{RovCoefficients, RovState};
use super::params::RovParams;
use super::pid::{self, RovPidConfig};
pub use super::sliding::RovControlTerms;
use super::sliding::{update, SlidingConstants, SlidingInputs};
use crate::config::{check_non_negative, check_positive};
use crate::control::pid::PidLaw;
use crate::error::{CoreError, CoreResult};
use crate::processes::pose_reference::RovRefPoint;
use crate::sim::real::One;

/// Which controller (or none) runs as the base.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RovBaseController {
    /// No base controller: the agent commands forces or thrusters directly.
    None,
    /// Boundary-layer sliding mode (Eq. 10 with d_hat = 0, Eq. 11 without |d_hat|).
    Smc,
    /// Adaptive fuzzy sliding mode (Eqs. 10, 11, 14-16).
    Afsmc,
    /// Not Paper B's: a PID per DOF with a filtered derivative and anti-windup (`pid.rs`),
    /// the controller most vehicles fly.
    Pid,
    /// Not a baseline: computed torque on the episode's true plant, written as the
    /// boundary-layer SMC with the true coefficients as its design model (G = 1), its
    /// thruster commands through the exact inverse of the true dead zones
    /// ([`super::thrusters::CommandConversion::exact`]).
    Oracle,
}

impl RovBaseController {
    /// The user-facing name.
    pub fn name(&self) -> &'static str {
        match self {
            RovBaseController::None => "none",
            RovBaseController::Smc => "smc",
            RovBaseController::Afsmc => "afsmc",
            RovBaseController::Pid => "pid",
            RovBaseController::Oracle => "oracle",
        }
    }
}

/// Gains and design model of both controllers (B.4-B.6); arrays are per DOF (x, y, z, psi).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RovControllerConfig {
    /// Sliding-surface slope lambda_i [1/s], > 0. Default 0.86 (B-1).
    pub lambda: [f64; 4],
    /// Boundary-layer width phi_i [m/s, m/s, m/s, rad/s], > 0. Default 0.05.
    pub phi: [f64; 4],
    /// Adaptation gain gamma_i of Eq. 16 [N/m; N m/rad for yaw], >= 0. Default 1000.
    pub gamma: [f64; 4],
    /// Reaching constant eta_i of Eq. 11 [m/s^2 or rad/s^2], >= 0. Default 0.1.
    pub eta: [f64; 4],
    /// m_min,i / m_i of Eq. 12 relative to the nominal `plant.mass`, > 0. Default 0.75.
    pub mass_min_scale: [f64; 4],
    /// m_max,i / m_i relative to the nominal mass, >= mass_min_scale. Default 1.25.
    pub mass_max_scale: [f64; 4],
    /// h_hat = damping_scale x nominal damping (both linear and quadratic), >= 0. Default 0.8.
    pub damping_scale: [f64; 4],
    /// Build k_hat from m_hat (the B.1 Coriolis term). Default true.
    pub model_coriolis: bool,
    /// P_i = p_gain (|k_hat_i| + |h_hat_i|) + p_offset_i (dimensionless), >= 0. Default 0.3.
    pub p_gain: f64,
    /// P_i offset [N, N, N, N m], >= 0. Default 5.
    pub p_offset: [f64; 4],
    /// Centres of the fuzzy sets on s, same for every DOF [m/s or rad/s]: 2 to 15, strictly
    /// ascending. Default {-3, -1, -0.5, 0, 0.5, 1, 3} (B.5).
    pub centers: Vec<f64>,
    /// Controller period [s]: a whole number of physics steps, zero-order hold. Default 0.002 (500 Hz).
    pub period: f64,
    /// Wrap the yaw error into [-pi, pi). Default true.
    pub wrap_yaw: bool,
    /// Freeze a DOF's fuzzy adaptation while a thruster acting on it saturated at the
    /// previous physics step (conditional integration). Acts only with
    /// `thrusters.saturate`; Paper B's cases have no limit. Default true.
    pub anti_windup: bool,
    /// The PID's gains (`base_controller = "pid"` only).
    pub pid: RovPidConfig,
}

impl Default for RovControllerConfig {
    fn default() -> Self {
        Self {
            lambda: [0.86; 4],
            phi: [0.05; 4],
            gamma: [1000.0; 4],
            eta: [0.1; 4],
            mass_min_scale: [0.75; 4],
            mass_max_scale: [1.25; 4],
            damping_scale: [0.8; 4],
            model_coriolis: true,
            p_gain: 0.3,
            p_offset: [5.0; 4],
            centers: vec![-3.0, -1.0, -0.5, 0.0, 0.5, 1.0, 3.0],
            period: 0.002,
            wrap_yaw: true,
            anti_windup: true,
            pid: RovPidConfig::default(),
        }
    }
}

impl RovControllerConfig {
    /// Checks gains, bounds, centres and the period (relative to `physics_dt`).
    pub fn validate(&self, prefix: &str, physics_dt: f64) -> CoreResult<()> {
        check_positive(&format!("{prefix}lambda"), &self.lambda)?;
        check_positive(&format!("{prefix}phi"), &self.phi)?;
        check_non_negative(&format!("{prefix}gamma"), &self.gamma)?;
        check_non_negative(&format!("{prefix}eta"), &self.eta)?;
        check_positive(&format!("{prefix}mass_min_scale"), &self.mass_min_scale)?;
        check_positive(&format!("{prefix}mass_max_scale"), &self.mass_max_scale)?;
        for i in 0..4 {
            if self.mass_max_scale[i] < self.mass_min_scale[i] {
                return Err(CoreError::config(
                    format!("{prefix}mass_max_scale[{i}]"),
                    format!(
                        "must be >= mass_min_scale[{i}] ({}), got {}",
                        self.mass_min_scale[i], self.mass_max_scale[i]
                    ),
                ));
            }
        }
        check_non_negative(&format!("{prefix}damping_scale"), &self.damping_scale)?;
        check_non_negative(&format!("{prefix}p_gain"), &[self.p_gain])?;
        check_non_negative(&format!("{prefix}p_offset"), &self.p_offset)?;
        check_centers(&format!("{prefix}centers"), &self.centers)?;
        check_positive(&format!("{prefix}period"), &[self.period])?;
        let ratio = self.period / physics_dt;
        if (ratio - ratio.round()).abs() > 1e-6 * ratio.max(1.0) || ratio.round() < 1.0 || ratio > 1e6 {
            return Err(CoreError::config(
                format!("{prefix}period"),
                format!(
                    "must be a whole number of physics steps (physics_dt = {physics_dt}), got {}",
                    self.period
                ),
            ));
        }
        self.pid.validate(&format!("{prefix}pid."))
    }

    /// Physics steps per controller update.
    pub fn steps_per_update(&self, physics_dt: f64) -> u64 {
        (self.period / physics_dt).round().max(1.0) as u64
    }

    /// The controller's design model from the nominal parameters: m_hat = sqrt(m_min m_max)
    /// (Eq. 12), h_hat = damping_scale x nominal, and G_i = sqrt(m_max / m_min).
    pub fn design_model(&self, nominal: &RovParams) -> (RovParams, [f64; 4]) {
        let est = RovParams {
            mass: std::array::from_fn(|i| nominal.mass[i] * (self.mass_min_scale[i] * self.mass_max_scale[i]).sqrt()),
            quadratic_damping: std::array::from_fn(|i| nominal.quadratic_damping[i] * self.damping_scale[i]),
            linear_damping: std::array::from_fn(|i| nominal.linear_damping[i] * self.damping_scale[i]),
            coriolis: self.model_coriolis,
        };
        let g = std::array::from_fn(|i| (self.mass_max_scale[i] / self.mass_min_scale[i]).sqrt());
        (est, g)
    }
}

/// The SMC or AFSMC of one episode.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RovController {
    pub(super) kind: RovBaseController,
    pub(super) est: RovParams,
    pub(super) g: [f64; 4],
    pub(super) lambda: [f64; 4],
    /// The configured slopes, which `schedule_gains` scales.
    pub(super) design_lambda: [f64; 4],
    /// Factor on the switching gain K_i (1 unless scheduled).
    pub(super) switching_scale: [f64; 4],
    pub(super) phi: [f64; 4],
    pub(super) eta: [f64; 4],
    pub(super) p_gain: f64,
    pub(super) p_offset: [f64; 4],
    pub(super) wrap_yaw: bool,
    pub(super) dt: f64,
    pub(super) fuzzy: Option<[AdaptiveTsk; 4]>,
    pub(super) anti_windup: bool,
    /// DOFs (inertial x, y, z, psi) whose thrusters saturated at the latest physics step.
    pub(super) saturated: [bool; 4],
    /// The PID's gains and state (`RovBaseController::Pid` only; a state saved before
    /// it has none).
    #[serde(default)]
    pub(super) pid: Option<(RovPidConfig, PidLaw<4>)>,
}

impl RovController {
    /// The fields that change during an episode (paths in its JSON form); with
    /// `scheduled` (the gains mode) the scheduled slopes and switching factors too.
    pub fn evolving(scheduled: bool) -> Vec<String> {
        let pid = PidLaw::<4>::EVOLVING.map(|p| p.replacen("pid/", "pid/1/", 1));
        let adaptive = ["fuzzy/#/d_hat", "fuzzy/#/psi", "saturated"]
            .map(String::from)
            .into_iter()
            .chain(pid);
        let gains = if scheduled {
            &["lambda", "switching_scale"][..]
        } else {
            &[]
        };
        adaptive.chain(gains.iter().map(|p| p.to_string())).collect()
    }

    /// Builds `kind` around the nominal parameters. `kind` must not be `None`.
    pub fn new(kind: RovBaseController, cfg: &RovControllerConfig, nominal: &RovParams) -> CoreResult<Self> {
        if kind == RovBaseController::None {
            return Err(CoreError::config(
                "base_controller",
                "\"none\" has no controller to build",
            ));
        }
        let (est, g) = cfg.design_model(nominal);
        let fuzzy = (kind == RovBaseController::Afsmc)
            .then(|| std::array::from_fn(|i| AdaptiveTsk::new(&cfg.centers, cfg.gamma[i])));
        Ok(Self {
            kind,
            est,
            g,
            lambda: cfg.lambda,
            design_lambda: cfg.lambda,
            switching_scale: [1.0; 4],
            phi: cfg.phi,
            eta: cfg.eta,
            p_gain: cfg.p_gain,
            p_offset: cfg.p_offset,
            wrap_yaw: cfg.wrap_yaw,
            dt: cfg.period,
            fuzzy,
            anti_windup: cfg.anti_windup,
            saturated: [false; 4],
            pid: (kind == RovBaseController::Pid).then(|| (cfg.pid.clone(), cfg.pid.law())),
        })
    }

    /// The oracle ([`RovBaseController::Oracle`]): `cfg`'s slopes, layers and switching
    /// constants on the true coefficients `truth`, with no model spread (G = 1) and no
    /// fuzzy compensator. Inside the boundary layer it is computed torque with
    /// derivative gain lambda_i + K_i / (m_i phi_i) and proportional gain
    /// lambda_i K_i / (m_i phi_i).
    pub fn oracle(cfg: &RovControllerConfig, truth: &RovParams) -> CoreResult<Self> {
        let smc = Self::new(RovBaseController::Smc, cfg, truth)?;
        Ok(Self {
            kind: RovBaseController::Oracle,
            est: *truth,
            g: [1.0; 4],
            ..smc
        })
    }

    /// Which controller this is.
    pub fn kind(&self) -> RovBaseController {
        self.kind
    }

    /// The design model (m_hat, h_hat, k_hat switch).
    pub fn design_model(&self) -> &RovParams {
        &self.est
    }

    /// Which DOFs saturated at the latest physics step; with `anti_windup` their
    /// adaptive laws hold still at the next update.
    pub fn set_saturated(&mut self, saturated: [bool; 4]) {
        self.saturated = saturated;
    }

    /// Gain scheduling: lambda_i = lambda_i,design * `lambda[i]` and K_i times
    /// `switching[i]` from the next update on. Factors of exactly 1 give the
    /// configured controller bit for bit.
    pub fn schedule_gains(&mut self, lambda: [f64; 4], switching: [f64; 4]) {
        self.lambda = std::array::from_fn(|i| self.design_lambda[i] * lambda[i]);
        self.switching_scale = switching;
    }

    /// D_hat(0) = 0, and the configured gains.
    pub fn reset(&mut self) {
        self.saturated = [false; 4];
        self.lambda = self.design_lambda;
        self.switching_scale = [1.0; 4];
        if let Some(f) = self.fuzzy.as_mut() {
            f.iter_mut().for_each(AdaptiveTsk::reset);
        }
        if let Some((_, law)) = self.pid.as_mut() {
            law.reset();
        }
    }

    /// The fuzzy rule outputs D_hat_i per DOF (`None` for the SMC).
    pub fn rule_outputs(&self) -> Option<[&[f64]; 4]> {
        self.fuzzy
            .as_ref()
            .map(|f| std::array::from_fn(|i| f[i].rule_outputs()))
    }

    /// tau_bar for `state` tracking `r`; advances the adaptive laws by one period.
    pub fn compute(&mut self, state: &RovState, r: &RovRefPoint) -> RovControlTerms {
        if let Some((cfg, law)) = self.pid.as_mut() {
            let frozen = std::array::from_fn(|i| self.anti_windup && self.saturated[i]);
            let pose = [state[0], state[1], state[2], state[3]];
            let total = pid::command(
                law,
                cfg,
                (&pose, &r.pose),
                (&self.est.mass, self.wrap_yaw),
                self.dt,
                frozen,
            );
            return RovControlTerms {
                total,
                model: total,
                ..RovControlTerms::default()
            };
        }
        let (c, x) = (self.constants(), self.inputs(state, r));
        let sets = self
            .fuzzy
            .as_ref()
            .map_or(0, |f| f.iter().map(|t| t.centers.len()).max().unwrap_or(0));
        if sets <= MAX_SETS {
            update(One, &c, self.fuzzy.as_mut(), &x, true, &mut [0.0; MAX_SETS])
        } else {
            // Only a hand-edited state has more sets than the configuration allows.
            update(One, &c, self.fuzzy.as_mut(), &x, true, &mut vec![0.0; sets])
        }
    }

    /// Whether the lanes can run this controller (the PID runs on the scalar path only).
    pub fn runs_on_lanes(kind: RovBaseController) -> bool {
        kind != RovBaseController::Pid
    }

    /// What an update reads of this controller besides its TSK compensators and gains.
    pub(super) fn constants(&self) -> SlidingConstants<f64> {
        SlidingConstants {
            model: RovCoefficients::of(&self.est),
            g: self.g,
            phi: self.phi,
            eta: self.eta,
            p_gain: self.p_gain,
            p_offset: self.p_offset,
            wrap_yaw: if self.wrap_yaw { 1.0 } else { 0.0 },
            dt: self.dt,
        }
    }

    /// An update's inputs for `state` tracking `r`.
    pub(super) fn inputs(&self, state: &RovState, r: &RovRefPoint) -> SlidingInputs<f64> {
        SlidingInputs {
            state: *state,
            pose: r.pose,
            velocity: r.velocity,
            acceleration: r.acceleration,
            lambda: self.lambda,
            switching: self.switching_scale,
            frozen: std::array::from_fn(|i| {
                if self.anti_windup && self.saturated[i] {
                    1.0
                } else {
                    0.0
                }
            }),
        }
    }
}

/// sat(y) = y for |y| <= 1, sgn(y) otherwise (NaN stays NaN).
pub fn sat(y: f64) -> f64 {
    y.clamp(-1.0, 1.0)
}

impl crate::sim::Controller for RovController {
    type State = RovState;
    type Target = RovRefPoint;
    type Terms = RovControlTerms;

    fn reset(&mut self) {
        RovController::reset(self);
    }

    fn period(&self) -> f64 {
        self.dt
    }

    fn compute(&mut self, state: &RovState, target: &RovRefPoint) -> RovControlTerms {
        RovController::compute(self, state, target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at_rest(pose: [f64; 4]) -> RovRefPoint {
        RovRefPoint {
            pose,
            velocity: [0.0; 4],
            acceleration: [0.0; 4],
        }
    }

    #[test]
    fn design_model_follows_b6() {
        let (est, g) = RovControllerConfig::default().design_model(&RovParams::default());
        assert!((est.mass[0] - 77.46).abs() < 0.01 && (est.mass[3] - 7.746).abs() < 0.001);
        assert!((g[0] - 1.291).abs() < 1e-3);
        assert!((est.quadratic_damping[1] - 140.0).abs() < 1e-12);
    }

    #[test]
    fn first_command_of_case_1_saturates_the_switching_term() {
        let mut c = RovController::new(
            RovBaseController::Smc,
            &RovControllerConfig::default(),
            &RovParams::default(),
        )
        .unwrap();
        let t = c.compute(&[0.0; 8], &at_rest([2.5, 2.0, 0.0, std::f64::consts::FRAC_PI_2]));
        // K = P + eta G m_hat = 5 + 0.1 * 1.291 * 77.46 in x; pushes towards the target.
        assert!(
            (t.total[0] - (5.0 + 0.1 * 1.2910 * 77.46)).abs() < 0.01,
            "{:?}",
            t.total
        );
        assert!(t.total[1] > 0.0 && t.total[3] > 0.0 && t.total[2] == 0.0);
        assert_eq!(t.fuzzy, [0.0; 4]);
    }

    #[test]
    fn afsmc_learns_a_constant_offset_inside_the_layer() {
        let mut c = RovController::new(
            RovBaseController::Afsmc,
            &RovControllerConfig::default(),
            &RovParams::default(),
        )
        .unwrap();
        // A persistent negative s makes d_hat grow (D_hat' = -gamma s Psi).
        let mut state = [0.0; 8];
        state[6] = -0.01;
        let r = at_rest([0.0; 4]);
        let first = c.compute(&state, &r).fuzzy[2];
        let mut last = 0.0;
        for _ in 0..100 {
            last = c.compute(&state, &r).fuzzy[2];
        }
        assert_eq!(first, 0.0);
        assert!(last > 0.0);
        c.reset();
        assert_eq!(c.compute(&state, &r).fuzzy[2], 0.0);
    }

    #[test]
    fn scheduled_gains_scale_lambda_and_k_and_reset_restores_them() {
        let nominal = RovParams::default();
        let cfg = RovControllerConfig::default();
        let mut c = RovController::new(RovBaseController::Smc, &cfg, &nominal).unwrap();
        let state: RovState = [0.3, -0.2, 0.1, 0.2, 0.1, 0.05, -0.02, 0.01];
        let r = at_rest([0.0; 4]);
        let neutral = c.compute(&state, &r);
        c.schedule_gains([2.0, 1.0, 1.0, 1.0], [1.0, 3.0, 1.0, 1.0]);
        let scheduled = c.compute(&state, &r);
        let e0 = state[0];
        assert!((scheduled.s[0] - neutral.s[0] - cfg.lambda[0] * e0).abs() < 1e-12);
        assert_eq!(scheduled.s[1], neutral.s[1]);
        assert!((scheduled.gain[1] - 3.0 * neutral.gain[1]).abs() < 1e-12 * neutral.gain[1].abs().max(1.0));
        c.reset();
        assert_eq!(c.compute(&state, &r), neutral);
    }

    #[test]
    fn validation_names_fields() {
        let mut cfg = RovControllerConfig::default();
        cfg.mass_max_scale[2] = 0.5;
        let err = cfg.validate("controller.", 0.001).unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "controller.mass_max_scale[2]"));
        let cfg = RovControllerConfig {
            period: 0.0025,
            ..RovControllerConfig::default()
        };
        let err = cfg.validate("controller.", 0.001).unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "controller.period"));
    }
}
