//! Paper A's four controllers (Examples 1-4): computed torque, optionally with the
//! adaptive fuzzy trajectory compensator (AFTC) and/or the adaptive fuzzy dead-zone
//! compensator (DZC). They use the nominal model; the plant keeps its own.

use nalgebra::{Matrix2, Vector3};
use serde::{Deserialize, Serialize};

use super::computed_torque::CtModel;
use super::dead_zone_compensator::DeadZoneCompensator;
use super::fuzzy::{GaussianGrid, MAX_SETS};
use super::gain::Gain;
use super::lyapunov;
use super::pid::{self, PidConfig};
use super::trajectory_compensator::TrajectoryCompensator;
pub use super::update::ControlTerms;
use super::update::{update, LawConstants, Parts, UpdateInputs};
use crate::config::{check_non_negative, check_positive};
use crate::control::pid::PidLaw;
use crate::error::{CoreError, CoreResult};
use crate::sim::lane_exp::LaneExp;
use crate::sim::real::One;
use crate::vehicles::remus::{RemusModel, RemusParams, RemusState};

/// Which of Paper A's controllers (or none) runs as the base.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BaseController {
    /// No base controller: the agent commands the forces directly.
    None,
    /// Example 1: conventional computed torque.
    Ct,
    /// Example 2: computed torque + trajectory compensator.
    CtAftc,
    /// Example 3: computed torque + dead-zone compensator.
    CtDzc,
    /// Example 4: both compensators.
    CtAftcDzc,
    /// Not Paper A's: a PID per DOF with a filtered derivative and anti-windup
    /// (`pid.rs`), the controller most vehicles fly.
    Pid,
    /// Not a baseline: computed torque on the episode's true plant (coefficients,
    /// Coriolis terms) with the exact inverse of its true dead zone. It shows the
    /// headroom that perfect model knowledge leaves; no disturbance knowledge.
    Oracle,
}

impl BaseController {
    /// All four controllers, in example order.
    pub const PAPER_A: [BaseController; 4] = [
        BaseController::Ct,
        BaseController::CtAftc,
        BaseController::CtDzc,
        BaseController::CtAftcDzc,
    ];

    /// The user-facing name (`"ct-aftc-dzc"`, ...).
    pub fn name(&self) -> &'static str {
        match self {
            BaseController::None => "none",
            BaseController::Ct => "ct",
            BaseController::CtAftc => "ct-aftc",
            BaseController::CtDzc => "ct-dzc",
            BaseController::CtAftcDzc => "ct-aftc-dzc",
            BaseController::Pid => "pid",
            BaseController::Oracle => "oracle",
        }
    }

    fn has_aftc(&self) -> bool {
        matches!(self, BaseController::CtAftc | BaseController::CtAftcDzc)
    }

    fn has_dzc(&self) -> bool {
        matches!(self, BaseController::CtDzc | BaseController::CtAftcDzc)
    }
}

/// Trajectory-compensator parameters (A.4 Example 2, A.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrajectoryCompensatorConfig {
    /// Adaptation gain Gamma1 (Eq. 17). Paper A: 20.
    pub gamma: f64,
    /// Centres of the Gaussian sets on e1 = z_d - z [m], ascending (NB..PB).
    pub centers_e: Vec<f64>,
    /// Centres on e1' [m/s], ascending.
    pub centers_e_dot: Vec<f64>,
    /// Widths sigma of the sets on e1 and e1' (mu = exp(-((x - c)/sigma)^2)).
    pub sigma: [f64; 2],
}

impl Default for TrajectoryCompensatorConfig {
    fn default() -> Self {
        let c = vec![-1.0, -0.5, 0.0, 0.5, 1.0];
        Self {
            gamma: 20.0,
            centers_e: c.clone(),
            centers_e_dot: c,
            sigma: [0.5, 0.5],
        }
    }
}

/// Dead-zone-compensator parameters (A.4 Example 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeadZoneCompensatorConfig {
    /// Adaptation gain Gamma2 (Eq. 19). Paper A: 250.
    pub gamma: f64,
    /// e-modification leakage kappa (Eq. 19). Paper A: 0.2; 0 lets the estimates converge.
    pub kappa: f64,
    /// Width sigma_dz of the memberships X+- = 1 - exp(-+tau/sigma_dz) [N or N m].
    pub sigma: f64,
    /// Use sigma_i = R_i instead of sigma = (J M^-1)^T R (valid for small pitch).
    pub channelwise: bool,
}

impl Default for DeadZoneCompensatorConfig {
    fn default() -> Self {
        Self {
            gamma: 250.0,
            kappa: 0.2,
            sigma: 0.1,
            channelwise: false,
        }
    }
}

/// Gains and options shared by the four controllers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PaperAConfig {
    /// Proportional gain kp [1/s^2]: one number for all DOF, or [surge, heave, pitch]. Paper A: 10.
    pub kp: Gain,
    /// Derivative gain kv [1/s], as `kp`. Paper A: 10.
    pub kv: Gain,
    /// diag(Q) of the Lyapunov equation A^T P + P A = -Q. Paper A: [500, 500].
    /// With the trajectory compensator the depth error settles along
    /// p12 e1 + p22 e1' = 0, at the rate kv q1 / (q1 + kp q2): keep it near the CT slow
    /// pole when raising kp (see trajectory_compensator.rs).
    pub q: [f64; 2],
    /// Controller period [s]: a whole number of physics steps (zero-order hold).
    pub period: f64,
    /// Desired pitch theta_d [rad].
    pub pitch_ref: f64,
    /// Must be false: the controller's model is Paper A's, without Coriolis terms
    /// (`true` is refused rather than silently ignored; the plant keeps its terms).
    pub model_coriolis: bool,
    /// The trajectory compensator.
    pub trajectory: TrajectoryCompensatorConfig,
    /// The dead-zone compensator.
    pub dead_zone: DeadZoneCompensatorConfig,
    /// The PID's integral gain and derivative filter (`base_controller = "pid"` only;
    /// its P and D gains are `kp` and `kv`).
    pub pid: PidConfig,
    /// Freeze the adaptive laws on a channel while the command applied there
    /// saturated at the previous physics step (conditional integration), so the
    /// estimates cannot wind up against an actuator limit. Acts only when
    /// `saturation.enabled`; the paper scenario has no limits.
    pub anti_windup: bool,
}

impl Default for PaperAConfig {
    fn default() -> Self {
        Self {
            kp: Gain::Same(10.0),
            kv: Gain::Same(10.0),
            q: [500.0, 500.0],
            period: 0.001,
            pitch_ref: 0.0,
            model_coriolis: false,
            trajectory: TrajectoryCompensatorConfig::default(),
            dead_zone: DeadZoneCompensatorConfig::default(),
            pid: PidConfig::default(),
            anti_windup: true,
        }
    }
}

impl PaperAConfig {
    /// Checks gains, memberships and the period (relative to `physics_dt`).
    pub fn validate(&self, prefix: &str, physics_dt: f64) -> CoreResult<()> {
        check_positive(&format!("{prefix}kp"), &self.kp.values())?;
        check_positive(&format!("{prefix}kv"), &self.kv.values())?;
        check_positive(&format!("{prefix}q"), &self.q)?;
        check_positive(&format!("{prefix}period"), &[self.period])?;
        let ratio = self.period / physics_dt;
        if (ratio - ratio.round()).abs() > 1e-6 * ratio.max(1.0) || ratio.round() < 1.0 {
            return Err(CoreError::config(
                format!("{prefix}period"),
                format!(
                    "must be a whole number of physics steps (physics_dt = {physics_dt}), got {}",
                    self.period
                ),
            ));
        }
        if !self.pitch_ref.is_finite() {
            return Err(CoreError::config(format!("{prefix}pitch_ref"), "must be finite"));
        }
        if self.model_coriolis {
            // The computed-torque law is Paper A's: M and D only. Accepting `true` would
            // silently change nothing, so it is refused until the law has the terms.
            return Err(CoreError::config(
                format!("{prefix}model_coriolis"),
                "true is not supported: the controller's computed torque uses Paper A's design \
                 model, which has no Coriolis terms (the plant keeps them: plant.coriolis)",
            ));
        }
        let t = &self.trajectory;
        check_non_negative(&format!("{prefix}trajectory.gamma"), &[t.gamma])?;
        check_positive(&format!("{prefix}trajectory.sigma"), &t.sigma)?;
        for (name, c) in [("centers_e", &t.centers_e), ("centers_e_dot", &t.centers_e_dot)] {
            let field = format!("{prefix}trajectory.{name}");
            if c.is_empty() || c.len() > 15 {
                return Err(CoreError::config(
                    field,
                    format!("needs 1 to 15 centres, got {}", c.len()),
                ));
            }
            if c.iter().any(|v| !v.is_finite()) || c.windows(2).any(|w| w[0] >= w[1]) {
                return Err(CoreError::config(
                    field,
                    "centres must be finite and strictly ascending",
                ));
            }
        }
        let d = &self.dead_zone;
        check_non_negative(&format!("{prefix}dead_zone.gamma"), &[d.gamma])?;
        check_non_negative(&format!("{prefix}dead_zone.kappa"), &[d.kappa])?;
        check_positive(&format!("{prefix}dead_zone.sigma"), &[d.sigma])?;
        self.pid.validate(&format!("{prefix}pid."))
    }

    /// Physics steps per controller update.
    pub fn steps_per_update(&self, physics_dt: f64) -> u64 {
        (self.period / physics_dt).round().max(1.0) as u64
    }
}

/// What the base tracks at one instant: x_d = u_d t, z_d and derivatives.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DepthTarget {
    /// x_d [m].
    pub x: f64,
    /// x_d' [m/s].
    pub x_dot: f64,
    /// z_d [m].
    pub z: f64,
    /// z_d' [m/s].
    pub z_dot: f64,
    /// z_d'' [m/s^2].
    pub z_ddot: f64,
}

/// One of Paper A's Examples 1-4.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PaperAController {
    pub(super) kind: BaseController,
    pub(super) model: RemusModel,
    pub(super) kp: Vector3<f64>,
    pub(super) kv: Vector3<f64>,
    /// The configured gains, which `scale_gains` multiplies.
    nominal_gains: (Vector3<f64>, Vector3<f64>),
    pub(super) pitch_ref: f64,
    pub(super) dt: f64,
    pub(super) aftc: Option<TrajectoryCompensator>,
    pub(super) dzc: Option<DeadZoneCompensator>,
    /// The oracle's exact dead-zone inverse: the true (b-, b+).
    pub(super) inverse: Option<([f64; 3], [f64; 3])>,
    pub(super) anti_windup: bool,
    /// Channels whose applied command saturated at the latest physics step.
    pub(super) saturated: [bool; 3],
    /// The PID's state (`BaseController::Pid` only; a state saved before it has none).
    #[serde(default)]
    pub(super) pid: Option<PidLaw<3>>,
}

impl PaperAController {
    /// Builds `kind` around the nominal coefficients `nominal`. `kind` must be one
    /// of the four examples (the oracle is built by [`PaperAController::oracle`]).
    pub fn new(kind: BaseController, cfg: &PaperAConfig, nominal: &RemusParams) -> CoreResult<Self> {
        if matches!(kind, BaseController::None | BaseController::Oracle) {
            return Err(CoreError::config(
                "base_controller",
                format!("{:?} is not one of Paper A's examples", kind.name()),
            ));
        }
        let params = RemusParams {
            coriolis: cfg.model_coriolis,
            ..*nominal
        };
        let model = RemusModel::new(&params, "plant.")?;
        let (kp, kv) = (cfg.kp.values(), cfg.kv.values());
        // The compensators act on the errors of each DOF through P of that DOF's loop;
        // the trajectory compensator only on depth (index 1).
        let mut pb = [[0.0; 2]; 3];
        for (j, row) in pb.iter_mut().enumerate() {
            let a = lyapunov::error_dynamics(kp[j], kv[j]);
            let p = lyapunov::solve(&a, &Matrix2::new(cfg.q[0], 0.0, 0.0, cfg.q[1]))?;
            *row = [p[(0, 1)], p[(1, 1)]];
        }
        let t = &cfg.trajectory;
        let aftc = kind.has_aftc().then(|| {
            let grid = GaussianGrid::new([t.centers_e.clone(), t.centers_e_dot.clone()], t.sigma);
            TrajectoryCompensator::new(grid, t.gamma, kp[1], kv[1], pb[1])
        });
        let d = &cfg.dead_zone;
        let dzc = kind
            .has_dzc()
            .then(|| DeadZoneCompensator::new(d.gamma, d.kappa, d.sigma, d.channelwise, pb));
        Ok(Self {
            kind,
            model,
            kp: Vector3::from(kp),
            kv: Vector3::from(kv),
            nominal_gains: (Vector3::from(kp), Vector3::from(kv)),
            pitch_ref: cfg.pitch_ref,
            dt: cfg.period,
            aftc,
            dzc,
            inverse: None,
            anti_windup: cfg.anti_windup,
            saturated: [false; 3],
            pid: (kind == BaseController::Pid).then(|| cfg.pid.law()),
        })
    }

    /// The oracle: computed torque with `cfg`'s gains on the episode's true plant model
    /// `truth` (its coefficients and Coriolis terms) and the exact inverse of its true
    /// dead zone `(b_minus, b_plus)`. Not a baseline: no real controller knows these.
    pub fn oracle(
        cfg: &PaperAConfig,
        nominal: &RemusParams,
        truth: RemusModel,
        dead_zone: ([f64; 3], [f64; 3]),
    ) -> CoreResult<Self> {
        let mut c = Self::new(BaseController::Ct, cfg, nominal)?;
        c.model = truth;
        c.kind = BaseController::Oracle;
        c.inverse = Some(dead_zone);
        Ok(c)
    }

    /// Which example this is.
    pub fn kind(&self) -> BaseController {
        self.kind
    }

    /// The computed-torque gains become the configured ones times `kp` and `kv` per
    /// DOF (gain scheduling); the compensators keep the P of the configured gains.
    pub fn scale_gains(&mut self, kp: [f64; 3], kv: [f64; 3]) {
        self.kp = self.nominal_gains.0.component_mul(&Vector3::from(kp));
        self.kv = self.nominal_gains.1.component_mul(&Vector3::from(kv));
    }

    /// The fields that change during an episode (paths in its JSON form); with
    /// `scheduled` (a gains mode) the gains too.
    pub fn evolving(scheduled: bool) -> Vec<String> {
        let adaptive = [
            "aftc/theta",
            "aftc/xi",
            "aftc/y",
            "aftc/y_dot",
            "dzc/b_minus",
            "dzc/b_plus",
            "saturated",
        ];
        let gains = if scheduled { &["kp", "kv"][..] } else { &[] };
        adaptive
            .iter()
            .chain(&PidLaw::<3>::EVOLVING)
            .chain(gains)
            .map(|p| p.to_string())
            .collect()
    }

    /// Which channels saturated at the latest physics step (from the actuators);
    /// with `anti_windup` the adaptive laws hold still on them at the next update.
    pub fn set_saturated(&mut self, saturated: [bool; 3]) {
        self.saturated = saturated;
    }

    /// The channels [`PaperAController::set_saturated`] set last.
    pub fn saturated(&self) -> [bool; 3] {
        self.saturated
    }

    /// Whether the adaptive laws hold still on saturated channels.
    pub fn anti_windup(&self) -> bool {
        self.anti_windup
    }

    /// Zeroes every adaptive and filter state (at episode start).
    pub fn reset(&mut self) {
        self.saturated = [false; 3];
        if let Some(a) = self.aftc.as_mut() {
            a.reset();
        }
        if let Some(d) = self.dzc.as_mut() {
            d.reset();
        }
        if let Some(p) = self.pid.as_mut() {
            p.reset();
        }
    }

    /// The command for `state` tracking `target`; advances the adaptive states by one period.
    pub fn compute(&mut self, state: &RemusState, target: &DepthTarget) -> ControlTerms {
        let frozen = if self.anti_windup { self.saturated } else { [false; 3] };
        if let Some(law) = self.pid.as_mut() {
            return Self::pid_terms(
                law,
                &self.model,
                (self.kp, self.kv),
                self.pitch_ref,
                self.dt,
                frozen,
                state,
                target,
            );
        }
        let x = self.inputs(state, target);
        let k = self.constants();
        let parts = Parts {
            aftc: self.aftc.as_mut(),
            dzc: self.dzc.as_mut(),
            oracle: self.inverse.is_some(),
        };
        let sets = parts
            .aftc
            .as_ref()
            .map_or(0, |a| a.grid.centers[0].len().max(a.grid.centers[1].len()));
        if sets <= MAX_SETS {
            let mut m = [[0.0; MAX_SETS]; 2];
            let [m1, m2] = &mut m;
            update(One, &k, parts, &x, true, [m1, m2], LaneExp::Libm)
        } else {
            // Only a hand-edited state has more sets than the configuration allows.
            let (mut m1, mut m2) = (vec![0.0; sets], vec![0.0; sets]);
            update(One, &k, parts, &x, true, [&mut m1, &mut m2], LaneExp::Libm)
        }
    }

    /// The PID's update: its command is the whole of the terms.
    #[allow(clippy::too_many_arguments)]
    fn pid_terms(
        law: &mut PidLaw<3>,
        model: &RemusModel,
        (kp, kv): (Vector3<f64>, Vector3<f64>),
        pitch_ref: f64,
        dt: f64,
        frozen: [bool; 3],
        state: &RemusState,
        target: &DepthTarget,
    ) -> ControlTerms {
        let mass = CtModel::of(model).mass;
        let eta_r = [target.x, target.z, pitch_ref];
        let total = pid::command(law, state, eta_r, &mass, (kp.into(), kv.into()), dt, frozen);
        ControlTerms {
            total,
            computed_torque: total,
            ..ControlTerms::default()
        }
    }

    /// Whether the lanes can run this controller (the PID runs on the scalar path only).
    pub fn runs_on_lanes(kind: BaseController) -> bool {
        kind != BaseController::Pid
    }

    /// What an update reads of this controller besides its compensators and gains.
    pub(super) fn constants(&self) -> LawConstants<f64> {
        let (b_minus, b_plus) = self.inverse.unwrap_or(([0.0; 3], [0.0; 3]));
        LawConstants {
            model: CtModel::of(&self.model),
            pitch_ref: self.pitch_ref,
            dt: self.dt,
            inverse: [b_minus, b_plus],
        }
    }

    /// An update's inputs for `state` tracking `target`.
    pub(super) fn inputs(&self, state: &RemusState, target: &DepthTarget) -> UpdateInputs<f64> {
        let frozen = if self.anti_windup { self.saturated } else { [false; 3] };
        UpdateInputs {
            state: *state,
            target: [target.x, target.x_dot, target.z, target.z_dot, target.z_ddot],
            kp: self.kp.into(),
            kv: self.kv.into(),
            frozen: frozen.map(|f| if f { 1.0 } else { 0.0 }),
        }
    }
}

impl crate::sim::Controller for PaperAController {
    type State = RemusState;
    type Target = DepthTarget;
    type Terms = ControlTerms;

    fn reset(&mut self) {
        PaperAController::reset(self);
    }

    fn period(&self) -> f64 {
        self.dt
    }

    fn compute(&mut self, state: &RemusState, target: &DepthTarget) -> ControlTerms {
        PaperAController::compute(self, state, target)
    }
}
