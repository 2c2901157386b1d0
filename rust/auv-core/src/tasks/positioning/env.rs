//! `ROVPositioning-v0` on the env skeleton: the ROV closed loop under the positioning
//! task. Everything but the task's own pieces (residual mapping, observation, reward
//! terms, envelope, info) is the generic [`crate::sim::Env`].

use super::closed_loop::{ClosedLoop, Residual, Sample, SubstepRecord};
use super::config::RovConfig;
use super::episode::EpisodeDraw;
use super::task::{self, Termination};
use super::task_config::ActionMode;
use crate::error::CoreResult;
use crate::sim::info::{InfoFields, TaskInfo, Value};
use crate::sim::restore::under;
use crate::sim::task::ObjectiveInputs;
use crate::sim::ZeroOrderHold;
use crate::sim::{Action, Diverged, Env, EnvInfo, RewardTerms, Task, TaskConfig, MAX_ACTION};
use crate::vehicles::rov::allocation::THRUSTERS;
use crate::vehicles::rov::control::RovControlTerms;
use crate::vehicles::rov::control::RovController;
use crate::vehicles::rov::model::{pose, wrap_angle};
use crate::vehicles::rov::plant::RovPlant;
use crate::vehicles::rov::sensors::{sensing, Sensors};

/// The positioning task's own info fields; [`crate::sim::StepInfo`] adds the common
/// ones (its command fields: `tau_command`, `thrust_command`, `thrust_applied`).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct RovFields {
    /// [x, y, z, psi] [m, m, m, rad].
    pub pose: [f64; 4],
    /// Reference pose x_d [m, m, m, rad].
    pub pose_ref: [f64; 4],
    /// [x, y, z, psi, v_x, v_y, v_z, w_z].
    pub state: [f64; 8],
    /// Base-controller terms (inertial frame) at the last update (zeros without a base).
    pub base: RovControlTerms,
    /// With `sensing` on: the state the base controller and the agent see (the sensors'
    /// estimate of `state`); reported as `measured_state`.
    #[serde(default)]
    pub measured: Option<[f64; 8]>,
}

impl InfoFields for RovFields {
    fn fields(&self, has_base: bool, f: &mut dyn FnMut(&str, Value<'_>)) {
        f("pose", Value::Floats(&self.pose));
        f("pose_ref", Value::Floats(&self.pose_ref));
        f("state", Value::Floats(&self.state));
        if let Some(m) = &self.measured {
            f("measured_state", Value::Floats(m));
        }
        if has_base {
            let b = &self.base;
            f("base_command", Value::Floats(&b.total));
            f("base_model", Value::Floats(&b.model));
            f("base_fuzzy", Value::Floats(&b.fuzzy));
            f("base_switching", Value::Floats(&b.switching));
            f("base_gain", Value::Floats(&b.gain));
            f("base_s", Value::Floats(&b.s));
        }
    }
}

impl TaskInfo for RovFields {
    const REWARD_TERMS: &'static [&'static str] = task::REWARD_TERMS;
}

/// The info of `ROVPositioning-v0` after reset or step (the Python `info`):
/// [`RovFields`] and the fields every task reports.
pub type RovInfo = EnvInfo<RovTask>;

/// The positioning task on Paper B's ROV.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RovTask;

/// One ROV positioning environment.
pub type RovEnv = Env<RovTask>;

impl Task for RovTask {
    type Config = RovConfig;
    type Loop = ClosedLoop;
    type Residual = Residual;
    type Record = SubstepRecord;
    type Termination = Termination;
    type Info = RovFields;
    type Sample = Sample;

    const ENV_ID: &'static str = "ROVPositioning-v0";

    fn observation_dim(cfg: &RovConfig) -> usize {
        task::observation_dim(cfg)
    }

    fn dead_band_channels(_: &RovConfig) -> usize {
        THRUSTERS
    }

    fn episode(cfg: &RovConfig, seed: u64) -> CoreResult<ClosedLoop> {
        ClosedLoop::new(cfg, EpisodeDraw::new(cfg, seed)?)
    }

    fn residual(cfg: &RovConfig, action: &Action) -> Residual {
        action_effect(cfg, action)
    }

    fn zero_residual(cfg: &RovConfig) -> Residual {
        Residual::zero(cfg.action_mode)
    }

    fn begin_agent_step(lp: &mut ClosedLoop, residual: &Residual) {
        lp.schedule_gains(residual);
    }

    fn substep(lp: &mut ClosedLoop, residual: &Residual) -> Result<SubstepRecord, Diverged> {
        lp.substep(residual)
    }

    fn lane_kernel(cfg: &RovConfig) -> Option<&'static str> {
        // The lanes run neither sensors, events, the sea nor the PID; such loops run the
        // scalar path.
        let lanes = crate::vehicles::rov::control::RovController::runs_on_lanes(cfg.base_controller);
        (lanes && !(cfg.sensing.enabled || cfg.events.any() || cfg.sea.any())).then_some("rov")
    }

    fn substeps_lanes(
        kernel: &crate::sim::simd::Kernel,
        loops: &mut [&mut ClosedLoop],
        residuals: &[Residual],
        substeps: usize,
        tallies: &mut [crate::sim::SubstepTally<SubstepRecord>],
    ) {
        crate::vehicles::rov::lanes::substeps_lanes(kernel, loops, residuals, substeps, tallies);
    }

    fn causal_model(cfg: &RovConfig, lp: &ClosedLoop, external: &[f64]) -> Option<(RovConfig, ClosedLoop)> {
        let external: [f64; 4] = external.try_into().ok()?;
        let lp = lp.causal_model(external);
        let mut model = cfg.clone();
        // What the model leaves out, off in its config too (so it may run on lanes); a
        // fault that has happened stays, and keeps the model on the scalar path.
        model.events.payload.enabled = false;
        model.events.thruster_fault.enabled = lp.plant().events().fault.is_some();
        model.sea = Default::default();
        Some((model, lp))
    }

    fn nominal_model(cfg: &RovConfig, lp: &ClosedLoop) -> CoreResult<Option<(RovConfig, ClosedLoop)>> {
        let mut model = cfg.clone();
        model.sensing.enabled = false;
        model.events = Default::default();
        model.sea = Default::default();
        Ok(Some((model, lp.nominal_model(cfg)?)))
    }

    fn observe(cfg: &RovConfig, lp: &ClosedLoop, prev_action: &[f64], obs: &mut [f64]) {
        write_observation(cfg, lp, prev_action, obs);
    }

    fn reward(cfg: &RovConfig, lp: &ClosedLoop, action: &[f64], prev_action: &[f64]) -> RewardTerms {
        let r = lp.reference().at(lp.plant().time());
        task::reward(cfg, lp.plant().state(), &r, action, prev_action)
    }

    fn diverged_reward(cfg: &RovConfig) -> RewardTerms {
        task::diverged_reward(cfg)
    }

    fn objective<'a>(cfg: &'a RovConfig, lp: &ClosedLoop) -> Option<ObjectiveInputs<'a>> {
        cfg.reward.kind.is_objective().then(|| {
            let p = pose(lp.plant().state());
            let r = lp.reference().at(lp.plant().time()).pose;
            let position: f64 = (0..3).map(|i| (r[i] - p[i]) * (r[i] - p[i])).sum::<f64>().sqrt();
            let t = &cfg.thrusters;
            let scale = if t.saturate {
                t.command_limit
            } else {
                cfg.action.thruster_scale
            };
            ObjectiveInputs {
                kind: cfg.reward.kind,
                weights: &cfg.reward.tracking,
                // The 4 DOF have no attitude beyond the yaw, which is in the error.
                attitude: 0.0,
                // 1 m per rad of yaw error: the benchmark's position plus yaw IAE.
                error: position + wrap_angle(r[3] - p[3]).abs(),
                error_bound: cfg.envelope.max_position_error + std::f64::consts::PI,
                effort_scale: [scale; MAX_ACTION],
            }
        })
    }

    fn check_envelope(cfg: &RovConfig, lp: &ClosedLoop) -> Option<Termination> {
        let r = lp.reference().at(lp.plant().time());
        task::check_envelope(cfg, lp.plant().state(), &r)
    }

    fn evolving(cfg: &RovConfig) -> Vec<String> {
        let scheduled = matches!(cfg.action_mode, ActionMode::Gains);
        let base = ZeroOrderHold::<RovController>::evolving(&RovController::evolving(scheduled));
        let mut paths = under("plant", &RovPlant::evolving());
        paths.extend(under("base", &base));
        paths.extend(["base_force", "last_command", "last_applied"].map(String::from));
        paths.extend(under("sensors", Sensors::<8>::EVOLVING));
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

    fn info(_: &RovConfig, lp: &ClosedLoop) -> RovFields {
        let state = *lp.plant().state();
        RovFields {
            pose: pose(&state),
            pose_ref: lp.reference().at(lp.plant().time()).pose,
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
            pose_ref: lp.reference().at(t).pose,
            record,
            terms: *lp.terms(),
        }
    }
}

/// Observation of the episode's current state; the base output is expressed in
/// action units (force / action.force_scale or command / action.thruster_scale).
fn write_observation(cfg: &RovConfig, lp: &ClosedLoop, prev_action: &[f64], obs: &mut [f64]) {
    let n = task::base_output_dim(cfg);
    let mut buf = [0.0; THRUSTERS];
    match cfg.action_mode {
        ActionMode::Force | ActionMode::Gains => {
            for (b, (f, s)) in buf.iter_mut().zip(lp.base_force().iter().zip(cfg.action.force_scale)) {
                *b = f / s;
            }
        }
        ActionMode::Thrusters => {
            for (b, u) in buf.iter_mut().zip(lp.base_commands()) {
                *b = u / cfg.action.thruster_scale;
            }
        }
    }
    let base = cfg.has_base().then_some(&buf[..n]);
    task::observe(
        cfg,
        lp.seen_state(),
        lp.reference(),
        lp.plant().time(),
        prev_action,
        base,
        obs,
    );
}

/// What the agent adds at every physics step for `action`.
fn action_effect(cfg: &RovConfig, a: &Action) -> Residual {
    match (cfg.action_mode, cfg.has_base()) {
        (ActionMode::Force, false) => Residual::Force(std::array::from_fn(|i| a[i] * cfg.action.force_scale[i])),
        (ActionMode::Force, true) => Residual::Force(std::array::from_fn(|i| a[i] * cfg.residual.force_scale[i])),
        (ActionMode::Thrusters, false) => Residual::Thrusters(a.map(|x| x * cfg.action.thruster_scale)),
        (ActionMode::Thrusters, true) => Residual::Thrusters(a.map(|x| x * cfg.residual.thruster_scale)),
        // Validation requires a base in gains mode; without one the factors are unused.
        (ActionMode::Gains, _) => {
            let factor = |x: f64| cfg.residual.gain_range.powf(x);
            Residual::Gains {
                lambda: std::array::from_fn(|i| factor(a[i])),
                switching: std::array::from_fn(|i| factor(a[4 + i])),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::CoreError;
    use crate::sim::env_core::StepOutcome;
    use crate::tasks::positioning::closed_loop::simulate;
    use crate::tasks::positioning::config::Scenario;
    use crate::vehicles::rov::control::RovBaseController;

    fn run(cfg: &RovConfig, seed: u64, actions: &[Vec<f64>]) -> Vec<(Vec<f64>, StepOutcome, RovInfo)> {
        let mut env = RovEnv::new(cfg.clone()).unwrap();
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
        let cfg = RovConfig::preset(Scenario::Randomized);
        let actions: Vec<Vec<f64>> = (0..40).map(|k| vec![0.2, (k as f64 * 0.3).sin(), -0.1, 0.05]).collect();
        let a = run(&cfg, 11, &actions);
        assert_eq!(a, run(&cfg, 11, &actions));
        let c = run(&cfg, 12, &actions);
        assert_ne!(a[5].0, c[5].0);
        assert_ne!(a[0].2.episode_seed, c[0].2.episode_seed);
    }

    #[test]
    fn zero_residual_reproduces_the_controller_alone_bit_for_bit() {
        for (mode, kind) in [
            (ActionMode::Force, RovBaseController::Afsmc),
            (ActionMode::Thrusters, RovBaseController::Smc),
            (ActionMode::Gains, RovBaseController::Afsmc),
            (ActionMode::Gains, RovBaseController::Smc),
            (ActionMode::Force, RovBaseController::Oracle),
        ] {
            let mut cfg = RovConfig::preset(Scenario::Randomized);
            cfg.action_mode = mode;
            cfg.base_controller = kind;
            let steps = 40;
            let zero = vec![vec![0.0; cfg.action_dim()]; steps];
            let env = run(&cfg, 3, &zero);
            let sim = simulate(&cfg, 3, (steps * cfg.substeps()) as u64).unwrap();
            for (k, (_, _, info)) in env.iter().enumerate() {
                let s = &sim[(k + 1) * cfg.substeps() - 1];
                assert_eq!(info.task.state, s.state, "{mode:?} step {k}");
                assert_eq!(info.last.thrust_command, s.record.thrust_command);
                assert_eq!(info.task.base, s.terms);
            }
        }
    }

    #[test]
    fn the_oracle_inverts_the_true_dead_zones_and_models_the_true_plant() {
        let mut cfg = RovConfig::preset(Scenario::Randomized);
        let applied_error = |cfg: &RovConfig| {
            let mut env = RovEnv::new(cfg.clone()).unwrap();
            let mut obs = vec![0.0; env.observation_dim()];
            env.reset(Some(5), &mut obs).unwrap();
            let mut worst: f64 = 0.0;
            for _ in 0..40 {
                let last = env.step(&[0.0; 4], &mut obs).unwrap().1.last;
                for i in 0..4 {
                    let scale = last.tau_command[i].abs().max(1.0);
                    worst = worst.max((last.tau_applied[i] - last.tau_command[i]).abs() / scale);
                }
            }
            (worst, env)
        };
        cfg.base_controller = RovBaseController::Smc;
        let (smc, _) = applied_error(&cfg);
        cfg.base_controller = RovBaseController::Oracle;
        let (oracle, env) = applied_error(&cfg);
        // Paper B's controllers do not invert the dead zone: the force that arrives
        // differs from the one asked for. The oracle's arrives (no command limit here).
        assert!(smc > 1e-2, "smc {smc}");
        assert!(oracle < 1e-9, "oracle {oracle}");
        // Its design model is the episode's drawn plant, not the nominal one.
        use crate::vehicles::rov::lanes::RovLoop;
        let lp = env.closed_loop().unwrap();
        let truth = *lp.plant().model().params();
        let base = lp.base().unwrap();
        assert_eq!(*base.design_model(), truth);
        assert_ne!(truth, cfg.plant);
    }

    #[test]
    fn observation_layout_and_bounds() {
        let mut cfg = RovConfig::preset(Scenario::Case1);
        let dims = |c: &RovConfig| RovEnv::new(c.clone()).unwrap().observation_dim();
        assert_eq!(dims(&cfg), 12 + 8 + 4);
        cfg.base_controller = RovBaseController::Afsmc;
        assert_eq!(dims(&cfg), 12 + 8 + 4 + 4);
        cfg.action_mode = ActionMode::Thrusters;
        assert_eq!(dims(&cfg), 12 + 8 + 8 + 8);
        cfg.action_mode = ActionMode::Gains;
        assert_eq!(dims(&cfg), 12 + 8 + 8 + 4);
        cfg.action_mode = ActionMode::Force;
        let mut env = RovEnv::new(cfg).unwrap();
        let mut obs = vec![0.0; env.observation_dim()];
        env.reset(Some(0), &mut obs).unwrap();
        // Case 1 at t = 0: body-frame pose error (2.5, 2, 0, pi/2) over the unit scales.
        assert_eq!(&obs[..2], &[2.5, 2.0]);
        assert!((obs[3] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let info = *env.step(&[0.0; 4], &mut obs).unwrap().1;
        assert!(obs.iter().all(|v| v.abs() <= 5.0));
        // The base output (last 4) is the held force over action.force_scale.
        let base = env.closed_loop().unwrap().base_force()[0] / 40.0;
        assert_eq!(obs[obs.len() - 4], base);
        assert!(info.task.base.total[0] > 0.0 && info.dead_band_fraction <= 1.0);
    }

    #[test]
    fn gains_mode_scales_lambda_and_the_switching_gain_within_the_range() {
        let mut cfg = RovConfig::preset(Scenario::Case1);
        cfg.base_controller = RovBaseController::Smc;
        cfg.action_mode = ActionMode::Gains;
        let effect = |a: &[f64]| {
            let mut full = [0.0; crate::sim::task::MAX_ACTION];
            full[..8].copy_from_slice(a);
            action_effect(&cfg, &full)
        };
        let Residual::Gains { lambda, switching } = effect(&[1.0, -1.0, 0.5, 0.0, -1.0, 1.0, 0.0, -0.5]) else {
            panic!("gains mode gives a gains residual");
        };
        assert_eq!(lambda, [4.0, 0.25, 2.0, 1.0]);
        assert_eq!(switching, [0.25, 4.0, 1.0, 0.5]);
        // A steeper x slope changes the x sliding variable of the agent step.
        let first = |a: [f64; 8]| {
            let mut env = RovEnv::new(cfg.clone()).unwrap();
            let mut obs = vec![0.0; env.observation_dim()];
            env.reset(Some(0), &mut obs).unwrap();
            env.step(&a, &mut obs).unwrap().1.task.base
        };
        let (neutral, steep) = (first([0.0; 8]), first([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert_ne!(neutral.s[0], steep.s[0]);
        cfg.base_controller = RovBaseController::None;
        assert!(RovEnv::new(cfg.clone()).is_err(), "gains mode needs a base controller");
    }

    #[test]
    fn step_before_reset_and_bad_actions_are_errors() {
        let mut env = RovEnv::new(RovConfig::default()).unwrap();
        let mut obs = vec![0.0; env.observation_dim()];
        assert_eq!(env.step(&[0.0; 4], &mut obs).unwrap_err(), CoreError::ResetNeeded);
        env.reset(Some(0), &mut obs).unwrap();
        assert!(matches!(
            env.step(&[0.0, f64::NAN, 0.0, 0.0], &mut obs),
            Err(CoreError::Action { .. })
        ));
        assert!(matches!(env.step(&[0.0; 8], &mut obs), Err(CoreError::Action { .. })));
        let mut short = vec![0.0; 3];
        assert!(env.reset(None, &mut short).is_err());
    }

    #[test]
    fn episode_truncates_at_episode_time() {
        let mut cfg = RovConfig::preset(Scenario::Case1);
        cfg.episode_time = 2.0;
        cfg.base_controller = RovBaseController::Smc;
        let mut env = RovEnv::new(cfg).unwrap();
        let mut obs = vec![0.0; env.observation_dim()];
        env.reset(Some(0), &mut obs).unwrap();
        let mut steps = 0;
        loop {
            let (out, info) = env.step(&[0.0; 4], &mut obs).unwrap();
            steps += 1;
            assert!((0.0..=1.0).contains(&out.reward));
            if out.terminated || out.truncated {
                assert!(out.truncated, "terminated early: {:?}", info.termination);
                assert!((info.time - 2.0).abs() < 1e-9);
                break;
            }
        }
        assert_eq!(steps, 40);
        assert_eq!(env.step(&[0.0; 4], &mut obs).unwrap_err(), CoreError::EpisodeOver);
    }

    #[test]
    fn divergence_and_envelope_terminate_with_finite_observations() {
        let mut cfg = RovConfig::default();
        cfg.action.force_scale = [1e300; 4];
        let mut env = RovEnv::new(cfg).unwrap();
        let mut obs = vec![0.0; env.observation_dim()];
        env.reset(Some(0), &mut obs).unwrap();
        let (out, info) = env.step(&[1.0; 4], &mut obs).unwrap();
        assert!(out.terminated);
        assert_eq!(info.termination, Some(Termination::Diverged));
        assert!(obs.iter().all(|v| v.is_finite()) && out.reward.is_finite());

        let mut cfg = RovConfig::preset(Scenario::Case1);
        cfg.envelope.max_speed = 0.05;
        let mut env = RovEnv::new(cfg).unwrap();
        env.reset(Some(0), &mut obs).unwrap();
        let end = (0..200).find_map(|_| {
            let (out, info) = env.step(&[1.0, 0.0, 0.0, 0.0], &mut obs).unwrap();
            out.terminated.then_some(info.termination)
        });
        assert_eq!(end, Some(Some(Termination::Speed)));
    }
}
