//! `AUVDepth-v0` on the env skeleton: the REMUS closed loop under the depth-tracking
//! task. Everything but the task's own pieces (residual mapping, observation, reward
//! terms, envelope, info) is the generic [`crate::sim::Env`].

use super::closed_loop::{ClosedLoop, Sample, SubstepRecord};
use super::config::{ActionMode, DepthConfig};
use super::episode::EpisodeDraw;
use super::task::{self, Termination};
use crate::error::CoreResult;
use crate::sim::info::{InfoFields, TaskInfo, Value};
use crate::sim::restore::under;
use crate::sim::task::ObjectiveInputs;
use crate::sim::SubstepTally;
use crate::sim::ZeroOrderHold;
use crate::sim::{Action, Diverged, Env, EnvInfo, RewardTerms, Task, TaskConfig, MAX_ACTION};
use crate::vehicles::remus::control::{ControlTerms, DepthTarget, PaperAController};
use crate::vehicles::remus::lanes::{self, RemusLoop};
use crate::vehicles::remus::plant::{ActuatedPlant, Substep};
use crate::vehicles::remus::sensors::{sensing, Sensors};

/// The depth task's own info fields; [`crate::sim::StepInfo`] adds the common ones.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct DepthFields {
    /// z [m].
    pub depth: f64,
    /// z_d [m] (without any residual reference shift).
    pub depth_ref: f64,
    /// theta [rad].
    pub pitch: f64,
    /// [x, z, theta, u, w, q].
    pub state: [f64; 6],
    /// Base-controller terms at the last physics step (zeros without a base).
    pub base: ControlTerms,
    /// With `sensing` on: the state the base controller and the agent see (the sensors'
    /// estimate of `state`); reported as `measured_state`.
    #[serde(default)]
    pub measured: Option<[f64; 6]>,
}

impl InfoFields for DepthFields {
    fn fields(&self, has_base: bool, f: &mut dyn FnMut(&str, Value<'_>)) {
        f("depth", Value::Float(self.depth));
        f("depth_ref", Value::Float(self.depth_ref));
        f("pitch", Value::Float(self.pitch));
        f("state", Value::Floats(&self.state));
        if let Some(m) = &self.measured {
            f("measured_state", Value::Floats(m));
        }
        if has_base {
            let b = &self.base;
            f("base_command", Value::Floats(&b.total));
            f("base_computed_torque", Value::Floats(&b.computed_torque));
            f("base_y_f", Value::Float(b.y_f));
            f("base_tau_f", Value::Floats(&b.tau_f));
            f("base_b_minus_hat", Value::Floats(&b.b_minus_hat));
            f("base_b_plus_hat", Value::Floats(&b.b_plus_hat));
        }
    }
}

impl TaskInfo for DepthFields {
    const REWARD_TERMS: &'static [&'static str] = task::REWARD_TERMS;
}

/// The info of `AUVDepth-v0` after reset or step (the Python `info`): [`DepthFields`]
/// and the fields every task reports.
pub type DepthInfo = EnvInfo<DepthTask>;

/// The depth-tracking task on the REMUS.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DepthTask;

/// One depth-control environment.
pub type DepthEnv = Env<DepthTask>;

impl Task for DepthTask {
    type Config = DepthConfig;
    type Loop = ClosedLoop;
    type Residual = DepthResidual;
    type Record = SubstepRecord;
    type Termination = Termination;
    type Info = DepthFields;
    type Sample = Sample;

    const ENV_ID: &'static str = "AUVDepth-v0";

    fn observation_dim(cfg: &DepthConfig) -> usize {
        task::observation_dim(cfg)
    }

    fn dead_band_channels(_: &DepthConfig) -> usize {
        3
    }

    fn episode(cfg: &DepthConfig, seed: u64) -> CoreResult<ClosedLoop> {
        ClosedLoop::new(cfg, EpisodeDraw::new(cfg, seed)?)
    }

    fn residual(cfg: &DepthConfig, action: &Action) -> DepthResidual {
        action_effect(cfg, action)
    }

    fn zero_residual(_: &DepthConfig) -> DepthResidual {
        DepthResidual::default()
    }

    fn begin_agent_step(lp: &mut ClosedLoop, residual: &DepthResidual) {
        if let Some((kp, kv)) = residual.gains {
            lp.schedule_gains(kp, kv);
        }
    }

    fn substep(lp: &mut ClosedLoop, residual: &DepthResidual) -> Result<SubstepRecord, Diverged> {
        RemusLoop::substep(lp, residual)
    }

    fn lane_kernel(cfg: &DepthConfig) -> Option<&'static str> {
        // The lanes run neither sensors, events, the sea nor the PID; such loops run the
        // scalar path.
        let lanes = PaperAController::runs_on_lanes(cfg.base_controller);
        (lanes && !(cfg.sensing.enabled || cfg.events.any() || cfg.sea.any())).then_some("remus")
    }

    fn substeps_lanes(
        kernel: &crate::sim::simd::Kernel,
        loops: &mut [&mut ClosedLoop],
        residuals: &[DepthResidual],
        substeps: usize,
        tallies: &mut [SubstepTally<SubstepRecord>],
    ) {
        lanes::substeps_lanes(kernel, loops, residuals, substeps, tallies);
    }

    fn causal_model(cfg: &DepthConfig, lp: &ClosedLoop, external: &[f64]) -> Option<(DepthConfig, ClosedLoop)> {
        let external: [f64; 3] = external.try_into().ok()?;
        let mut model = cfg.clone();
        // What the model leaves out, off in its config too (so it may run on lanes).
        model.events = Default::default();
        model.sea = Default::default();
        Some((model, lp.causal_model(external)))
    }

    fn nominal_model(cfg: &DepthConfig, lp: &ClosedLoop) -> CoreResult<Option<(DepthConfig, ClosedLoop)>> {
        let mut model = cfg.clone();
        model.sensing.enabled = false;
        model.events = Default::default();
        model.sea = Default::default();
        Ok(Some((model, lp.nominal_model(cfg)?)))
    }

    fn observe(cfg: &DepthConfig, lp: &ClosedLoop, prev_action: &[f64], obs: &mut [f64]) {
        let base = cfg.has_base().then_some(&lp.terms().total);
        let (state, t) = (lp.seen_state(), lp.plant().time());
        task::observe(cfg, state, lp.reference(), t, prev_action, base, obs);
    }

    fn reward(cfg: &DepthConfig, lp: &ClosedLoop, action: &[f64], prev_action: &[f64]) -> RewardTerms {
        let t = lp.plant().time();
        let (_, u_ref) = lp.reference().along_track(t);
        let z_ref = lp.reference().at(t).z;
        task::reward(cfg, lp.plant().state(), z_ref, u_ref, action, prev_action)
    }

    fn diverged_reward(cfg: &DepthConfig) -> RewardTerms {
        task::diverged_reward(cfg)
    }

    fn objective<'a>(cfg: &'a DepthConfig, lp: &ClosedLoop) -> Option<ObjectiveInputs<'a>> {
        cfg.reward.kind.is_objective().then(|| {
            let z_ref = lp.reference().at(lp.plant().time()).z;
            let scale = if cfg.saturation.enabled {
                cfg.saturation.limit
            } else {
                cfg.action.scale
            };
            let mut effort_scale = [1.0; MAX_ACTION];
            effort_scale[..3].copy_from_slice(&scale);
            ObjectiveInputs {
                kind: cfg.reward.kind,
                weights: &cfg.reward.tracking,
                error: z_ref - lp.plant().state()[1],
                attitude: lp.plant().state()[2],
                error_bound: cfg.envelope.max_depth_error,
                effort_scale,
            }
        })
    }

    fn check_envelope(cfg: &DepthConfig, lp: &ClosedLoop) -> Option<Termination> {
        let z_ref = lp.reference().at(lp.plant().time()).z;
        task::check_envelope(cfg, lp.plant().state(), z_ref)
    }

    fn evolving(cfg: &DepthConfig) -> Vec<String> {
        let scheduled = matches!(cfg.action_mode, ActionMode::Gains);
        let base = ZeroOrderHold::<PaperAController>::evolving(&PaperAController::evolving(scheduled));
        let mut paths = under("plant", &ActuatedPlant::evolving());
        paths.extend(under("base", &base));
        paths.extend(["last_command", "last_applied"].map(String::from));
        paths.extend(under("sensors", Sensors::<6>::EVOLVING));
        paths
    }

    fn physics_steps(lp: &ClosedLoop) -> u64 {
        lp.plant().steps()
    }

    fn check_restored(lp: &ClosedLoop) -> CoreResult<()> {
        lp.plant().check_restored("state.episode.lp.plant")?;
        sensing::check_restored(lp.sensors(), lp.plant().steps(), "state.episode.lp.sensors")
    }

    fn time(lp: &ClosedLoop) -> f64 {
        lp.plant().time()
    }

    fn info(_: &DepthConfig, lp: &ClosedLoop) -> DepthFields {
        let state = *lp.plant().state();
        DepthFields {
            depth: state[1],
            depth_ref: lp.reference().at(lp.plant().time()).z,
            pitch: state[2],
            state,
            base: *lp.terms(),
            measured: lp.sensors().map(|_| *lp.seen_state()),
        }
    }

    fn sample(lp: &ClosedLoop, record: SubstepRecord) -> Sample {
        let t = lp.plant().time();
        Sample {
            time: t,
            state: *lp.plant().state(),
            depth_ref: lp.reference().at(t).z,
            record,
            terms: *lp.terms(),
        }
    }
}

impl RemusLoop for ClosedLoop {
    type Residual = DepthResidual;

    fn begin(&mut self, residual: &DepthResidual) -> Result<[f64; 3], Diverged> {
        self.command(&residual.force, residual.ref_shift)
    }

    fn plant_mut(&mut self) -> &mut ActuatedPlant {
        ClosedLoop::plant_mut(self)
    }

    #[inline(always)]
    fn end(&mut self, command: [f64; 3], sub: Substep) -> SubstepRecord {
        self.record(command, sub)
    }

    const CHANGE_CHANNELS: &'static [usize] = &[0, 1, 2];
    const BAND_CHANNELS: &'static [usize] = &[0, 1, 2];

    fn constant_command(&mut self, residual: &DepthResidual) -> Option<Result<[f64; 3], Diverged>> {
        (!self.base_active()).then(|| self.begin(residual))
    }

    fn baselines(&self) -> (Option<[f64; 3]>, Option<[f64; 3]>) {
        ClosedLoop::baselines(self)
    }

    fn base(&self) -> Option<&PaperAController> {
        self.controller()
    }

    fn base_mut(&mut self) -> Option<&mut PaperAController> {
        self.controller_mut()
    }

    fn base_target(&mut self, residual: &DepthResidual) -> Option<DepthTarget> {
        self.due_target(residual.ref_shift)
    }

    fn hold_terms(&mut self, terms: ControlTerms) {
        ClosedLoop::hold_terms(self, terms);
    }

    fn held_terms(&self) -> ControlTerms {
        *self.terms()
    }

    fn residual_force(&self, residual: &DepthResidual) -> [f64; 3] {
        residual.force
    }

    fn set_baselines(&mut self, command: [f64; 3], applied: [f64; 3]) {
        ClosedLoop::set_baselines(self, command, applied);
    }
}

/// The force added at every physics step and the depth-reference shift for `action`.
fn action_effect(cfg: &DepthConfig, action: &Action) -> DepthResidual {
    let neutral = DepthResidual::default();
    if !cfg.has_base() {
        let force = std::array::from_fn(|i| action[i] * cfg.action.scale[i]);
        return DepthResidual { force, ..neutral };
    }
    match cfg.action_mode {
        ActionMode::Force => DepthResidual {
            force: std::array::from_fn(|i| action[i] * cfg.residual.force_scale[i]),
            ..neutral
        },
        ActionMode::Reference => DepthResidual {
            ref_shift: action[0] * cfg.residual.reference_scale,
            ..neutral
        },
        ActionMode::Gains => {
            // a = 0 gives exactly 1 (powf(0) = 1), so the neutral action is the base itself.
            let factor = |a: f64| cfg.residual.gain_range.powf(a);
            DepthResidual {
                gains: Some((
                    std::array::from_fn(|i| factor(action[i])),
                    std::array::from_fn(|i| factor(action[3 + i])),
                )),
                ..neutral
            }
        }
    }
}

/// What the agent changes at every physics step of an agent step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DepthResidual {
    /// Added to the base command (or the whole command without a base) [N, N, N m].
    pub force: [f64; 3],
    /// Shift of the depth the base tracks [m].
    pub ref_shift: f64,
    /// Gain factors (kp, kv per DOF) of the base (`action_mode = "gains"`).
    pub gains: Option<([f64; 3], [f64; 3])>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::CoreError;
    use crate::sim::env_core::StepOutcome;
    use crate::tasks::depth::config::Scenario;

    fn run(seed: u64, actions: &[[f64; 3]]) -> Vec<(Vec<f64>, StepOutcome, DepthInfo)> {
        let mut env = DepthEnv::new(DepthConfig::preset(Scenario::Randomized)).unwrap();
        let mut obs = vec![0.0; env.observation_dim()];
        env.reset(Some(seed), &mut obs).unwrap();
        actions
            .iter()
            .map(|a| {
                let (o, i) = env.step(a, &mut obs).unwrap();
                (obs.clone(), o, *i)
            })
            .collect()
    }

    #[test]
    fn same_seed_same_episode_bit_for_bit() {
        let actions: Vec<[f64; 3]> = (0..40).map(|k| [0.1, (k as f64 * 0.3).sin(), -0.2]).collect();
        let a = run(11, &actions);
        let b = run(11, &actions);
        let c = run(12, &actions);
        assert_eq!(a, b);
        assert_ne!(a[5].0, c[5].0);
    }

    #[test]
    fn step_before_reset_and_bad_actions_are_errors() {
        let mut env = DepthEnv::new(DepthConfig::default()).unwrap();
        let mut obs = vec![0.0; env.observation_dim()];
        assert_eq!(env.step(&[0.0; 3], &mut obs).unwrap_err(), CoreError::ResetNeeded);
        env.reset(Some(0), &mut obs).unwrap();
        assert!(matches!(
            env.step(&[0.0, f64::NAN, 0.0], &mut obs),
            Err(CoreError::Action { .. })
        ));
        assert!(matches!(env.step(&[0.0; 2], &mut obs), Err(CoreError::Action { .. })));
    }

    #[test]
    fn episode_truncates_at_episode_time() {
        let mut cfg = DepthConfig::preset(Scenario::Paper);
        // Open loop the Munk moment pitches the vehicle away: widen the envelope.
        cfg.envelope.max_depth_error = 1e3;
        cfg.envelope.max_pitch = 1e3;
        cfg.envelope.max_pitch_rate = 1e3;
        let mut env = DepthEnv::new(cfg).unwrap();
        let mut obs = vec![0.0; env.observation_dim()];
        env.reset(Some(0), &mut obs).unwrap();
        let mut steps = 0;
        loop {
            let (out, info) = env.step(&[0.3, 0.0, 0.0], &mut obs).unwrap();
            steps += 1;
            assert!(obs.iter().all(|v| v.is_finite()));
            if out.terminated || out.truncated {
                assert!(out.truncated, "terminated early: {:?}", info.termination);
                assert!((info.time - 20.0).abs() < 1e-9);
                break;
            }
        }
        assert_eq!(steps, 400);
        assert_eq!(env.step(&[0.0; 3], &mut obs).unwrap_err(), CoreError::EpisodeOver);
    }

    #[test]
    fn divergence_terminates_with_finite_observations() {
        let mut cfg = DepthConfig::default();
        cfg.action.scale = [1e300; 3];
        let mut env = DepthEnv::new(cfg).unwrap();
        let mut obs = vec![0.0; env.observation_dim()];
        env.reset(Some(0), &mut obs).unwrap();
        let (out, info) = env.step(&[1.0, 1.0, 1.0], &mut obs).unwrap();
        assert!(out.terminated);
        assert_eq!(info.termination, Some(Termination::Diverged));
        assert!(obs.iter().all(|v| v.is_finite()));
        assert!(out.reward.is_finite());
    }

    fn trajectory(mode: ActionMode, action: &[f64], steps: usize) -> Vec<[f64; 6]> {
        let cfg: DepthConfig = crate::sim::TaskConfig::resolve(
            "benchmark",
            r#"{"base_controller": "ct-aftc-dzc", "action_mode": "force"}"#,
        )
        .unwrap();
        let cfg = DepthConfig {
            action_mode: mode,
            ..cfg
        };
        let mut env = DepthEnv::new(cfg).unwrap();
        let mut obs = vec![0.0; env.observation_dim()];
        env.reset(Some(4), &mut obs).unwrap();
        (0..steps)
            .map(|_| env.step(action, &mut obs).unwrap().1.task.state)
            .collect()
    }

    #[test]
    fn neutral_gains_reproduce_the_base_bit_for_bit() {
        let base = trajectory(ActionMode::Force, &[0.0; 3], 60);
        assert_eq!(trajectory(ActionMode::Gains, &[0.0; 6], 60), base);
        assert_ne!(
            trajectory(ActionMode::Gains, &[0.5, 0.5, 0.5, -0.5, -0.5, -0.5], 60),
            base
        );
    }

    #[test]
    fn gain_factors_span_the_configured_range() {
        let cfg = DepthConfig {
            base_controller: crate::vehicles::remus::control::BaseController::Ct,
            action_mode: ActionMode::Gains,
            ..DepthConfig::default()
        };
        let mut action = [0.0; crate::sim::MAX_ACTION];
        action[..6].copy_from_slice(&[1.0, -1.0, 0.0, 0.5, -0.5, 1.0]);
        let (kp, kv) = action_effect(&cfg, &action).gains.unwrap();
        assert_eq!(kp, [4.0, 0.25, 1.0]);
        assert_eq!(kv, [2.0, 0.5, 4.0]);
    }
}
