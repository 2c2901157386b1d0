//! `AUVDepth-v0` bookkeeping: seeding, reset, the agent step with its physics
//! substeps, truncation and termination.

use super::closed_loop::ClosedLoop;
use super::config::{DepthConfig, ResidualMode};
use super::episode::EpisodeDraw;
use super::task::{self, Termination};
use crate::control::ControlTerms;
use crate::env::{EnvCore, StepOutcome};
use crate::error::{CoreError, CoreResult};
use crate::rng::SeedSequence;

/// Physical quantities of the latest reset or step (the Python `info`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DepthInfo {
    /// Simulated time [s].
    pub time: f64,
    /// z [m].
    pub depth: f64,
    /// z_d [m] (without any residual reference shift).
    pub depth_ref: f64,
    /// theta [rad].
    pub pitch: f64,
    /// [x, z, theta, u, w, q].
    pub state: [f64; 6],
    /// Command entering the actuators at the last physics step [N, N, N m] (zeros after reset).
    pub tau_command: [f64; 3],
    /// Force after saturation and the dead zone at the last physics step [N, N, N m].
    pub tau_applied: [f64; 3],
    /// Disturbance averaged over the last step's physics steps [N, N, N m].
    pub disturbance: [f64; 3],
    /// Sum over the step's physics steps of |command change|_1 [N]: its share of the total variation.
    pub command_tv: f64,
    /// Fraction of (physics step, channel) pairs of the step whose command sat inside the dead band.
    pub dead_band_fraction: f64,
    /// Base-controller terms at the last physics step (zeros without a base).
    pub base: ControlTerms,
    /// Why the episode terminated, if it did.
    pub termination: Option<Termination>,
    /// The episode seed that determined this episode.
    pub episode_seed: u64,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Episode {
    lp: ClosedLoop,
    prev_action: [f64; 3],
    steps: u64,
    done: bool,
    info: DepthInfo,
}

/// One depth-control environment.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct DepthEnv {
    cfg: DepthConfig,
    substeps: usize,
    max_steps: u64,
    action_dim: usize,
    seeds: SeedSequence,
    episode: Option<Episode>,
}

impl DepthEnv {
    /// Validates `cfg` and builds an env that must be reset before stepping.
    pub fn new(cfg: DepthConfig) -> CoreResult<Self> {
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
    pub fn config(&self) -> &DepthConfig {
        &self.cfg
    }

    /// Replaces the configuration for the episodes to come, keeping the seed sequence,
    /// so `reset(None)` continues it; the current episode ends (reset before stepping).
    /// The observation and action lengths must stay those of the current configuration.
    pub fn set_config(&mut self, cfg: DepthConfig) -> CoreResult<()> {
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

    /// Action length (1 in reference-residual mode, else 3).
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// Starts a new episode. `Some(seed)` restarts the seed sequence first; either
    /// way the episode uses the sequence's next seed. Writes the first observation.
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> CoreResult<&DepthInfo> {
        crate::env::check_obs_len(obs, self.observation_dim())?;
        if let Some(s) = seed {
            self.seeds = SeedSequence::new(s);
        }
        let episode_seed = self.seeds.next_episode_seed();
        let lp = ClosedLoop::new(&self.cfg, EpisodeDraw::new(&self.cfg, episode_seed)?)?;
        let state = *lp.plant().state();
        let info = DepthInfo {
            time: 0.0,
            depth: state[1],
            depth_ref: lp.reference().at(0.0).z,
            pitch: state[2],
            state,
            tau_command: [0.0; 3],
            tau_applied: [0.0; 3],
            disturbance: [0.0; 3],
            command_tv: 0.0,
            dead_band_fraction: 0.0,
            base: ControlTerms::default(),
            termination: None,
            episode_seed,
        };
        let episode = Episode {
            lp,
            prev_action: [0.0; 3],
            steps: 0,
            done: false,
            info,
        };
        let ep = self.episode.insert(episode);
        let base = self.cfg.has_base().then_some(&ep.info.base.total);
        task::observe(
            &self.cfg,
            &state,
            ep.lp.reference(),
            0.0,
            &ep.prev_action[..self.action_dim],
            base,
            obs,
        );
        Ok(&ep.info)
    }

    /// One agent step with a normalized action in [-1, 1]^n (finite values outside
    /// are clipped). Writes the next observation into `obs`.
    pub fn step(&mut self, action: &[f64], obs: &mut [f64]) -> CoreResult<(StepOutcome, &DepthInfo)> {
        crate::env::check_obs_len(obs, self.observation_dim())?;
        let n = self.action_dim;
        let action = crate::env::parse_action::<3>(action, n)?;
        let cfg = &self.cfg;
        let ep = self.episode.as_mut().ok_or(CoreError::ResetNeeded)?;
        if ep.done {
            return Err(CoreError::EpisodeOver);
        }
        let (force, shift) = action_effect(cfg, &action);
        let mut last = None;
        let mut dist_sum = [0.0; 3];
        let (mut tv, mut in_band, mut done_substeps) = (0.0, 0u32, 0u32);
        let mut diverged = false;
        for _ in 0..self.substeps {
            match ep.lp.substep(&force, shift) {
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
        let (_, u_ref) = ep.lp.reference().along_track(t);
        let termination = if diverged {
            Some(Termination::Diverged)
        } else {
            task::check_envelope(cfg, &state, r.z)
        };
        let reward = if diverged {
            1.0 - cfg.reward.total_weight()
        } else {
            task::reward(cfg, &state, r.z, u_ref, &action[..n], &ep.prev_action[..n])
        };
        let terminated = termination.is_some();
        let truncated = !terminated && ep.steps >= self.max_steps;
        ep.done = terminated || truncated;
        ep.prev_action = action;
        let count = f64::from(done_substeps.max(1));
        ep.info = DepthInfo {
            time: t,
            depth: state[1],
            depth_ref: r.z,
            pitch: state[2],
            state,
            tau_command: last.map_or(ep.info.tau_command, |l| l.command),
            tau_applied: last.map_or(ep.info.tau_applied, |l| l.tau_applied),
            disturbance: dist_sum.map(|d| d / count),
            command_tv: tv,
            dead_band_fraction: f64::from(in_band) / (3.0 * count),
            base: *ep.lp.terms(),
            termination,
            episode_seed: ep.info.episode_seed,
        };
        let base = cfg.has_base().then_some(&ep.info.base.total);
        task::observe(cfg, &state, ep.lp.reference(), t, &ep.prev_action[..n], base, obs);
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

impl EnvCore for DepthEnv {
    type Info = DepthInfo;

    fn observation_dim(&self) -> usize {
        DepthEnv::observation_dim(self)
    }

    fn action_dim(&self) -> usize {
        DepthEnv::action_dim(self)
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> CoreResult<&DepthInfo> {
        DepthEnv::reset(self, seed, obs)
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> CoreResult<(StepOutcome, &DepthInfo)> {
        DepthEnv::step(self, action, obs)
    }
}

/// The force added at every physics step and the depth-reference shift for `action`.
fn action_effect(cfg: &DepthConfig, action: &[f64; 3]) -> ([f64; 3], f64) {
    if !cfg.has_base() {
        return (std::array::from_fn(|i| action[i] * cfg.action.scale[i]), 0.0);
    }
    match cfg.residual_mode {
        ResidualMode::Force => (std::array::from_fn(|i| action[i] * cfg.residual.force_scale[i]), 0.0),
        ResidualMode::Reference => ([0.0; 3], action[0] * cfg.residual.reference_scale),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::depth::config::Scenario;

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
}
