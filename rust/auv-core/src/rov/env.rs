//! `ROVPositioning` bookkeeping: seeding, reset, the agent step with its physics
//! substeps, truncation and termination (mirrors `depth::env`).

use super::allocation::THRUSTERS;
use super::closed_loop::{ClosedLoop, Residual};
use super::config::RovConfig;
use super::control::RovControlTerms;
use super::episode::EpisodeDraw;
use super::model::pose;
use super::task::{self, Termination};
use super::task_config::ActionMode;
use crate::env::{EnvCore, StepOutcome};
use crate::error::{CoreError, CoreResult};
use crate::rng::SeedSequence;

/// Physical quantities of the latest reset or step (the Python `info`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RovInfo {
    /// Simulated time [s].
    pub time: f64,
    /// [x, y, z, psi] [m, m, m, rad].
    pub pose: [f64; 4],
    /// Reference pose x_d [m, m, m, rad].
    pub pose_ref: [f64; 4],
    /// [x, y, z, psi, v_x, v_y, v_z, w_z].
    pub state: [f64; 8],
    /// Requested body-frame force at the last physics step [N, N, N, N m] (zeros after reset).
    pub tau_command: [f64; 4],
    /// Thruster commands u = Omega|Omega| at the last physics step [units].
    pub thrust_command: [f64; THRUSTERS],
    /// Thrust after limit and dead zone at the last physics step [N].
    pub thrust_applied: [f64; THRUSTERS],
    /// Disturbance averaged over the step's physics steps [N, N, N, N m].
    pub disturbance: [f64; 4],
    /// Sum over the step's physics steps of |u - u_prev|_1 [units].
    pub command_tv: f64,
    /// Fraction of (physics step, thruster) pairs of the step whose command sat inside the dead band.
    pub dead_band_fraction: f64,
    /// Base-controller terms (inertial frame) at the last update (zeros without a base).
    pub base: RovControlTerms,
    /// Why the episode terminated, if it did.
    pub termination: Option<Termination>,
    /// The episode seed that determined this episode.
    pub episode_seed: u64,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Episode {
    lp: ClosedLoop,
    prev_action: [f64; THRUSTERS],
    steps: u64,
    done: bool,
    info: RovInfo,
}

/// One ROV positioning environment.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RovEnv {
    cfg: RovConfig,
    substeps: usize,
    max_steps: u64,
    action_dim: usize,
    seeds: SeedSequence,
    episode: Option<Episode>,
}

impl RovEnv {
    /// Validates `cfg` and builds an env that must be reset before stepping.
    pub fn new(cfg: RovConfig) -> CoreResult<Self> {
        cfg.validate()?;
        Ok(Self {
            substeps: cfg.substeps(),
            max_steps: cfg.max_steps(),
            action_dim: cfg.action_dim(),
            cfg,
            seeds: SeedSequence::new(0),
            episode: None,
        })
    }

    /// The validated configuration.
    pub fn config(&self) -> &RovConfig {
        &self.cfg
    }

    /// Replaces the configuration for the episodes to come, keeping the seed sequence,
    /// so `reset(None)` continues it; the current episode ends (reset before stepping).
    /// The observation and action lengths must stay those of the current configuration.
    pub fn set_config(&mut self, cfg: RovConfig) -> CoreResult<()> {
        let fresh = Self::new(cfg)?;
        crate::env::check_same_spaces(
            (self.observation_dim(), self.action_dim()),
            (fresh.observation_dim(), fresh.action_dim()),
        )?;
        *self = Self {
            seeds: self.seeds.clone(),
            ..fresh
        };
        Ok(())
    }

    /// Observation length.
    pub fn observation_dim(&self) -> usize {
        task::observation_dim(&self.cfg)
    }

    /// Action length (4 forces or 8 thruster commands).
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// Starts a new episode. `Some(seed)` restarts the seed sequence first; either
    /// way the episode uses the sequence's next seed. Writes the first observation.
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> CoreResult<&RovInfo> {
        crate::env::check_obs_len(obs, self.observation_dim())?;
        if let Some(s) = seed {
            self.seeds = SeedSequence::new(s);
        }
        let episode_seed = self.seeds.next_episode_seed();
        let lp = ClosedLoop::new(&self.cfg, EpisodeDraw::new(&self.cfg, episode_seed)?)?;
        let state = *lp.plant().state();
        let info = RovInfo {
            time: 0.0,
            pose: pose(&state),
            pose_ref: lp.reference().at(0.0).pose,
            state,
            tau_command: [0.0; 4],
            thrust_command: [0.0; THRUSTERS],
            thrust_applied: [0.0; THRUSTERS],
            disturbance: [0.0; 4],
            command_tv: 0.0,
            dead_band_fraction: 0.0,
            base: RovControlTerms::default(),
            termination: None,
            episode_seed,
        };
        let ep = self.episode.insert(Episode {
            lp,
            prev_action: [0.0; THRUSTERS],
            steps: 0,
            done: false,
            info,
        });
        write_observation(&self.cfg, ep, self.action_dim, obs);
        Ok(&ep.info)
    }

    /// One agent step with a normalized action in [-1, 1]^n (finite values outside
    /// are clipped). Writes the next observation into `obs`.
    pub fn step(&mut self, action: &[f64], obs: &mut [f64]) -> CoreResult<(StepOutcome, &RovInfo)> {
        crate::env::check_obs_len(obs, self.observation_dim())?;
        let n = self.action_dim;
        let action = crate::env::parse_action::<THRUSTERS>(action, n)?;
        let cfg = &self.cfg;
        let ep = self.episode.as_mut().ok_or(CoreError::ResetNeeded)?;
        if ep.done {
            return Err(CoreError::EpisodeOver);
        }
        let residual = action_effect(cfg, &action);
        let mut last = None;
        let mut dist_sum = [0.0; 4];
        let (mut tv, mut in_band, mut done_substeps) = (0.0, 0u32, 0u32);
        let mut diverged = false;
        for _ in 0..self.substeps {
            match ep.lp.substep(&residual) {
                Ok(rec) => {
                    for (sum, d) in dist_sum.iter_mut().zip(rec.disturbance) {
                        *sum += d;
                    }
                    tv += rec.command_change;
                    in_band += rec.channels_in_band;
                    done_substeps += 1;
                    last = Some(rec);
                }
                Err(_) => {
                    diverged = true;
                    break;
                }
            }
        }
        ep.steps += 1;
        let state = *ep.lp.plant().state();
        let t = ep.lp.plant().time();
        let r = ep.lp.reference().at(t);
        let termination = if diverged {
            Some(Termination::Diverged)
        } else {
            task::check_envelope(cfg, &state, &r)
        };
        let reward = if diverged {
            1.0 - cfg.reward.total_weight()
        } else {
            task::reward(cfg, &state, &r, &action[..n], &ep.prev_action[..n])
        };
        let terminated = termination.is_some();
        let truncated = !terminated && ep.steps >= self.max_steps;
        ep.done = terminated || truncated;
        ep.prev_action = action;
        let count = f64::from(done_substeps.max(1));
        let prev = ep.info;
        ep.info = RovInfo {
            time: t,
            pose: pose(&state),
            pose_ref: r.pose,
            state,
            tau_command: last.map_or(prev.tau_command, |l| l.tau_command),
            thrust_command: last.map_or(prev.thrust_command, |l| l.thrust_command),
            thrust_applied: last.map_or(prev.thrust_applied, |l| l.thrust_applied),
            disturbance: dist_sum.map(|d| d / count),
            command_tv: tv,
            dead_band_fraction: f64::from(in_band) / (THRUSTERS as f64 * count),
            base: *ep.lp.terms(),
            termination,
            episode_seed: prev.episode_seed,
        };
        write_observation(cfg, ep, n, obs);
        Ok((
            StepOutcome {
                reward,
                terminated,
                truncated,
            },
            &ep.info,
        ))
    }

    /// The closed loop of the current episode, if one has started.
    pub fn closed_loop(&self) -> Option<&ClosedLoop> {
        self.episode.as_ref().map(|e| &e.lp)
    }
}

impl EnvCore for RovEnv {
    type Info = RovInfo;

    fn observation_dim(&self) -> usize {
        RovEnv::observation_dim(self)
    }

    fn action_dim(&self) -> usize {
        RovEnv::action_dim(self)
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> CoreResult<&RovInfo> {
        RovEnv::reset(self, seed, obs)
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> CoreResult<(StepOutcome, &RovInfo)> {
        RovEnv::step(self, action, obs)
    }
}

/// Observation of the episode's current state; the base output is expressed in
/// action units (force / action.force_scale or command / action.thruster_scale).
fn write_observation(cfg: &RovConfig, ep: &Episode, n: usize, obs: &mut [f64]) {
    let lp = &ep.lp;
    let mut buf = [0.0; THRUSTERS];
    match cfg.action_mode {
        ActionMode::Force => {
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
        lp.plant().state(),
        lp.reference(),
        lp.plant().time(),
        &ep.prev_action[..n],
        base,
        obs,
    );
}

/// What the agent adds at every physics step for `action`.
fn action_effect(cfg: &RovConfig, a: &[f64; THRUSTERS]) -> Residual {
    match (cfg.action_mode, cfg.has_base()) {
        (ActionMode::Force, false) => Residual::Force(std::array::from_fn(|i| a[i] * cfg.action.force_scale[i])),
        (ActionMode::Force, true) => Residual::Force(std::array::from_fn(|i| a[i] * cfg.residual.force_scale[i])),
        (ActionMode::Thrusters, false) => Residual::Thrusters(a.map(|x| x * cfg.action.thruster_scale)),
        (ActionMode::Thrusters, true) => Residual::Thrusters(a.map(|x| x * cfg.residual.thruster_scale)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rov::closed_loop::simulate;
    use crate::rov::config::Scenario;
    use crate::rov::control::RovBaseController;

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
                assert_eq!(info.state, s.state, "{mode:?} step {k}");
                assert_eq!(info.thrust_command, s.record.thrust_command);
                assert_eq!(info.base, s.terms);
            }
        }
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
        assert!(info.base.total[0] > 0.0 && info.dead_band_fraction <= 1.0);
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
