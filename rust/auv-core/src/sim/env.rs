//! The env skeleton: seeding, reset, the agent step with its physics substeps,
//! divergence, truncation and termination, the reward terms and the info, written
//! once for every [`Task`]. `Env<T>` is what the batch and the binding drive.

use super::config::TaskConfig;
use super::info::StepInfo;
use super::objective::{RewardKind, StepMeasures};
use super::reward::RewardTerms;
use super::sections::ObservationSection;
use super::simd::{Kernel, LANES};
use super::tally::{run_each, run_substeps, SubstepTally};
use super::task::{Action, StepRecord, Task, Termination, MAX_ACTION};
use crate::error::{CoreError, CoreResult};
use crate::plan::Planner;
use crate::rng::SeedSequence;
use crate::sim::env_core::{EnvCore, StepOutcome};

/// The info of an env of task `T` (the Python `info`): the common fields around the task's own.
pub type EnvInfo<T> = StepInfo<<T as Task>::Info, <T as Task>::Record, <T as Task>::Termination>;

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(bound = "")]
struct Episode<T: Task> {
    lp: T::Loop,
    prev_action: Action,
    steps: u64,
    done: bool,
    info: EnvInfo<T>,
    /// The MPC base's planner, where the configuration has one ([`TaskConfig::mpc`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mpc: Option<Planner>,
    /// The latest observation, where the configuration has an `observation.history`:
    /// the current frame, then the earlier ones, newest first.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    stack: Vec<f64>,
}

impl<T: Task> Clone for Episode<T> {
    fn clone(&self) -> Self {
        Self {
            lp: self.lp.clone(),
            prev_action: self.prev_action,
            steps: self.steps,
            done: self.done,
            info: self.info,
            mpc: self.mpc.clone(),
            stack: self.stack.clone(),
        }
    }
}

impl<T: Task> std::fmt::Debug for Episode<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Episode")
            .field("steps", &self.steps)
            .field("done", &self.done)
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

/// The info fields a step changes (all but the episode seed and the reward kind,
/// which the episode fixes).
const INFO_EVOLVING: &[&str] = &[
    "time",
    "task",
    "last",
    "disturbance",
    "command_tv",
    "applied_tv",
    "dead_band_fraction",
    "reward",
    "termination",
];

/// One environment of task `T`.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(bound = "")]
pub struct Env<T: Task> {
    cfg: T::Config,
    substeps: usize,
    max_steps: u64,
    action_dim: usize,
    seeds: SeedSequence,
    episode: Option<Episode<T>>,
}

impl<T: Task> Clone for Env<T> {
    fn clone(&self) -> Self {
        Self {
            cfg: self.cfg.clone(),
            substeps: self.substeps,
            max_steps: self.max_steps,
            action_dim: self.action_dim,
            seeds: self.seeds.clone(),
            episode: self.episode.clone(),
        }
    }
}

impl<T: Task> std::fmt::Debug for Env<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Env")
            .field("cfg", &self.cfg)
            .field("episode", &self.episode)
            .finish_non_exhaustive()
    }
}

impl<T: Task> Env<T> {
    /// Validates `cfg` and builds an env that must be reset before stepping.
    pub fn new(cfg: T::Config) -> CoreResult<Self> {
        T::validate(&cfg)?;
        if let Some(mpc) = cfg.mpc() {
            mpc.validate_as("mpc")?;
        }
        let timing = T::timing(&cfg);
        Ok(Self {
            substeps: timing.substeps(),
            max_steps: timing.max_steps(),
            action_dim: T::action_dim(&cfg),
            cfg,
            seeds: SeedSequence::new(0),
            episode: None,
        })
    }

    /// The validated configuration.
    pub fn config(&self) -> &T::Config {
        &self.cfg
    }

    /// Replaces the configuration for the episodes to come, keeping the seed sequence,
    /// so `reset(None)` continues it; the current episode ends (reset before stepping).
    /// The observation and action lengths must stay those of the current configuration.
    pub fn set_config(&mut self, cfg: T::Config) -> CoreResult<()> {
        let fresh = Self::new(cfg)?;
        crate::sim::env_core::check_same_spaces(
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
        Self::observation_dim_of(&self.cfg)
    }

    /// Observation length of an env with configuration `cfg`: the task's frame, times
    /// one plus the `observation.history`.
    pub fn observation_dim_of(cfg: &T::Config) -> usize {
        T::observation_dim(cfg) * (1 + cfg.observation_section().history())
    }

    /// Action length.
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// Starts a new episode. `Some(seed)` restarts the seed sequence first; either
    /// way the episode uses the sequence's next seed. Writes the first observation.
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> CoreResult<&EnvInfo<T>> {
        crate::sim::env_core::check_obs_len(obs, self.observation_dim())?;
        if let Some(s) = seed {
            self.seeds = SeedSequence::new(s);
        }
        let episode_seed = self.seeds.next_episode_seed();
        let lp = T::episode(&self.cfg, episode_seed)?;
        let info = Self::first_info(&self.cfg, &lp, episode_seed);
        let mpc = self
            .cfg
            .mpc()
            .map(|m| Planner::for_episode(m, self.action_dim, episode_seed))
            .transpose()?;
        let ep = self.episode.insert(Episode {
            lp,
            prev_action: [0.0; MAX_ACTION],
            steps: 0,
            done: false,
            info,
            mpc,
            stack: Vec::new(),
        });
        Self::observe(&self.cfg, ep, self.action_dim, obs, true);
        Ok(&ep.info)
    }

    /// One agent step with a normalized action in [-1, 1]^n (finite values outside
    /// are clipped). Writes the next observation into `obs`.
    pub fn step(&mut self, action: &[f64], obs: &mut [f64]) -> CoreResult<(StepOutcome, &EnvInfo<T>)> {
        let (action, residual) = self.begin_step(action, obs)?;
        let mut tally = SubstepTally::default();
        if let Some(ep) = self.episode.as_mut() {
            run_substeps::<T>(&mut ep.lp, &residual, self.substeps, &mut tally);
        }
        let out = self.finish_step(&action, tally, obs)?;
        Ok((out, &self.episode.as_ref().ok_or(CoreError::ResetNeeded)?.info))
    }

    /// Steps several envs of this task at once: their physics on the task's lane
    /// kernel when it has one for this configuration, else one after the other. Each
    /// result (and the observation, info and state it leaves) is what [`Env::step`]
    /// gives for that env alone, bit for bit. At most [`LANES`] envs per call.
    pub fn step_lanes(
        kernel: &Kernel,
        envs: &mut [&mut Self],
        actions: &[&[f64]],
        obs: &mut [&mut [f64]],
    ) -> Vec<CoreResult<StepOutcome>> {
        let begun: Vec<CoreResult<(Action, T::Residual)>> = envs
            .iter_mut()
            .zip(actions)
            .zip(obs.iter_mut())
            .map(|((env, a), o)| env.begin_step(a, o))
            .collect();
        let substeps = envs.first().map_or(0, |e| e.substeps);
        let lanes = envs.first().is_some_and(|e| e.lane_kernel().is_some());
        let residuals: Vec<T::Residual> = begun.iter().filter_map(|b| b.as_ref().ok().map(|(_, r)| *r)).collect();
        let mut tallies = vec![SubstepTally::default(); residuals.len()];
        let mut loops: Vec<&mut T::Loop> = envs
            .iter_mut()
            .zip(&begun)
            .filter(|(_, b)| b.is_ok())
            .filter_map(|(env, _)| env.episode.as_mut().map(|ep| &mut ep.lp))
            .collect();
        for ((lp, r), t) in loops
            .chunks_mut(LANES)
            .zip(residuals.chunks(LANES))
            .zip(tallies.chunks_mut(LANES))
        {
            if lanes {
                T::substeps_lanes(kernel, lp, r, substeps, t);
            } else {
                run_each::<T>(lp, r, substeps, t);
            }
        }
        drop(loops);
        let mut tallies = tallies.into_iter();
        envs.iter_mut()
            .zip(begun)
            .zip(obs.iter_mut())
            .map(|((env, b), o)| {
                let (action, _) = b?;
                let tally = tallies.next().unwrap_or_default();
                env.finish_step(&action, tally, o)
            })
            .collect()
    }

    /// Whether [`Env::step_lanes`] runs this env's physics on a lane kernel, and which.
    pub fn lane_kernel(&self) -> Option<&'static str> {
        T::lane_kernel(&self.cfg)
    }

    /// What a causal planner rolls out in place of this env ([`Task::causal_model`]):
    /// the true vehicle in its true state, the external force held at its mean over
    /// the latest agent step (zero after reset), no sensor noise and no event to come, the
    /// episode's count, reward and seed sequence as they are.
    pub fn causal_model(&self) -> CoreResult<Self> {
        let ep = self.episode.as_ref().ok_or(CoreError::ResetNeeded)?;
        let (cfg, lp) = T::causal_model(&self.cfg, &ep.lp, ep.info.disturbance())
            .ok_or_else(|| CoreError::config("planner", format!("{} has no causal model to plan on", T::ENV_ID)))?;
        Ok(self.with_model(cfg, lp, ep))
    }

    /// A copy of this env in episode `ep` with the model `cfg`, `lp` in its place; the
    /// model has no MPC of its own (it is what an MPC plans on).
    fn with_model(&self, cfg: T::Config, lp: T::Loop, ep: &Episode<T>) -> Self {
        let episode = Episode {
            lp,
            prev_action: ep.prev_action,
            steps: ep.steps,
            done: ep.done,
            info: ep.info,
            mpc: None,
            stack: ep.stack.clone(),
        };
        Self {
            cfg: cfg.without_mpc(),
            substeps: self.substeps,
            max_steps: self.max_steps,
            action_dim: self.action_dim,
            seeds: self.seeds.clone(),
            episode: Some(episode),
        }
    }

    /// What a model-predictive controller rolls out in place of this env
    /// ([`Task::nominal_model`]): the controller's nominal plant and dead zone at the
    /// measured state, no sensors, external force or event; the episode's count, reward
    /// and seed sequence as they are.
    pub fn nominal_model(&self) -> CoreResult<Self> {
        let ep = self.episode.as_ref().ok_or(CoreError::ResetNeeded)?;
        let (cfg, lp) = T::nominal_model(&self.cfg, &ep.lp)?
            .ok_or_else(|| CoreError::config("planner", format!("{} has no nominal model to plan on", T::ENV_ID)))?;
        Ok(self.with_model(cfg, lp, ep))
    }

    /// The info of the latest reset or step.
    pub fn info(&self) -> Option<&EnvInfo<T>> {
        self.episode.as_ref().map(|ep| &ep.info)
    }

    /// Checks the call and the action; the clipped action and its residual.
    fn begin_step(&mut self, action: &[f64], obs: &[f64]) -> CoreResult<(Action, T::Residual)> {
        crate::sim::env_core::check_obs_len(obs, self.observation_dim())?;
        let action = crate::sim::env_core::parse_action::<MAX_ACTION>(action, self.action_dim)?;
        let ep = self.episode.as_mut().ok_or(CoreError::ResetNeeded)?;
        if ep.done {
            return Err(CoreError::EpisodeOver);
        }
        let action = self.add_mpc(action)?;
        let ep = self.episode.as_mut().ok_or(CoreError::ResetNeeded)?;
        let residual = T::residual(&self.cfg, &action);
        T::begin_agent_step(&mut ep.lp, &residual);
        Ok((action, residual))
    }

    /// `action` plus the residual the MPC base plans on [`Env::nominal_model`] (the sum
    /// clipped to [-1, 1]), where the configuration has an MPC; else `action`.
    fn add_mpc(&mut self, action: Action) -> CoreResult<Action> {
        let Some(mut planner) = self.episode.as_mut().and_then(|ep| ep.mpc.take()) else {
            return Ok(action);
        };
        let planned = self.nominal_model().and_then(|model| planner.act(&model));
        if let Some(ep) = self.episode.as_mut() {
            ep.mpc = Some(planner);
        }
        let mut sum = action;
        for (a, p) in sum.iter_mut().zip(planned?) {
            *a = (*a + p).clamp(-1.0, 1.0);
        }
        Ok(sum)
    }

    /// Termination, truncation, reward, info and observation after the physics steps
    /// of `tally`.
    fn finish_step(
        &mut self,
        action: &Action,
        tally: SubstepTally<T::Record>,
        obs: &mut [f64],
    ) -> CoreResult<StepOutcome> {
        let n = self.action_dim;
        let action = *action;
        let cfg = &self.cfg;
        let ep = self.episode.as_mut().ok_or(CoreError::ResetNeeded)?;
        let SubstepTally {
            last,
            dist_sum,
            tv,
            applied_tv,
            in_band,
            done: done_substeps,
            diverged,
        } = tally;
        ep.steps += 1;
        let termination = if diverged {
            Some(T::Termination::DIVERGED)
        } else {
            T::check_envelope(cfg, &ep.lp)
        };
        let terminated = termination.is_some();
        let truncated = !terminated && ep.steps >= self.max_steps;
        let last = last.unwrap_or(ep.info.last);
        let (reward, reward_kind) = match T::objective(cfg, &ep.lp) {
            Some(o) => {
                let timing = cfg.timing();
                let remaining = if terminated {
                    (timing.episode_time - T::time(&ep.lp)).max(0.0)
                } else {
                    0.0
                };
                let (costs, n) = o.costs(&StepMeasures {
                    dt: timing.control_dt,
                    applied_tv,
                    applied: last.applied(),
                    remaining,
                });
                (RewardTerms::objective(&costs[..n]), o.kind)
            }
            None if diverged => (T::diverged_reward(cfg), RewardKind::ShapedV0),
            None => (
                T::reward(cfg, &ep.lp, &action[..n], &ep.prev_action[..n]),
                RewardKind::ShapedV0,
            ),
        };
        ep.done = terminated || truncated;
        ep.prev_action = action;
        let count = f64::from(done_substeps.max(1));
        ep.info = StepInfo {
            time: T::time(&ep.lp),
            task: T::info(cfg, &ep.lp),
            last,
            disturbance: dist_sum.map(|d| d / count),
            command_tv: tv,
            applied_tv,
            dead_band_fraction: f64::from(in_band) / (T::dead_band_channels(cfg) as f64 * count),
            reward,
            reward_kind,
            termination,
            episode_seed: ep.info.episode_seed,
        };
        Self::observe(cfg, ep, n, obs, false);
        Ok(StepOutcome {
            reward: reward.total,
            terminated,
            truncated,
        })
    }

    /// Writes episode `ep`'s observation into `obs`: the task's frame of the current
    /// state, then, with an `observation.history`, the earlier frames, newest first.
    /// The first observation of an episode (`first`) repeats its frame in the history.
    fn observe(cfg: &T::Config, ep: &mut Episode<T>, action_dim: usize, obs: &mut [f64], first: bool) {
        let frame = T::observation_dim(cfg);
        let history = cfg.observation_section().history();
        T::observe(cfg, &ep.lp, &ep.prev_action[..action_dim], &mut obs[..frame]);
        if history == 0 {
            return;
        }
        if first || ep.stack.len() != obs.len() {
            ep.stack = obs[..frame].repeat(history + 1);
        } else {
            ep.stack.copy_within(..frame * history, frame);
            ep.stack[..frame].copy_from_slice(&obs[..frame]);
        }
        obs.copy_from_slice(&ep.stack);
    }

    /// Checks a saved history: its length, every value within the clip, and the
    /// current frame equal to the one the restored state gives.
    fn check_stack(&self, ep: &Episode<T>) -> CoreResult<()> {
        use super::restore::state_error;
        let history = self.cfg.observation_section().history();
        let dim = self.observation_dim();
        let want = if history == 0 { 0 } else { dim };
        if ep.stack.len() != want {
            return Err(state_error(
                "state.episode.stack",
                format!(
                    "has {} entries, but observation.history = {history} gives {want}",
                    ep.stack.len()
                ),
            ));
        }
        let clip = T::observation_clip(&self.cfg);
        if let Some(i) = ep.stack.iter().position(|v| !super::restore::within(*v, clip)) {
            return Err(state_error(
                format!("state.episode.stack[{i}]"),
                format!("is {}, outside the observation clip {clip}", ep.stack[i]),
            ));
        }
        if history > 0 {
            let frame = T::observation_dim(&self.cfg);
            let mut current = vec![0.0; frame];
            T::observe(&self.cfg, &ep.lp, &ep.prev_action[..self.action_dim], &mut current);
            if let Some(i) = (0..frame).find(|&i| current[i].to_bits() != ep.stack[i].to_bits()) {
                return Err(state_error(
                    format!("state.episode.stack[{i}]"),
                    format!("is {}, but the saved state observes {}", ep.stack[i], current[i]),
                ));
            }
        }
        Ok(())
    }

    /// Checks a restored env against what its configuration and episode seed
    /// determine ([`super::restore`]): the derived sizes, the step counters, the
    /// previous action, the closed loop against the one its seed draws, the task's own
    /// invariants and the info's shape. Never panics; the error names the field.
    pub fn check_restored(&self) -> CoreResult<()> {
        use super::restore::{check_against_draw, state_error, to_tree};
        let fresh = Self::new(self.cfg.clone())?;
        for (name, saved, derived) in [
            ("substeps", self.substeps as u64, fresh.substeps as u64),
            ("max_steps", self.max_steps, fresh.max_steps),
            ("action_dim", self.action_dim as u64, fresh.action_dim as u64),
        ] {
            if saved != derived {
                return Err(state_error(
                    format!("state.{name}"),
                    format!("is {saved}, but its configuration gives {derived}"),
                ));
            }
        }
        let Some(ep) = self.episode.as_ref() else {
            return Ok(());
        };
        if ep.steps > self.max_steps || (!ep.done && ep.steps == self.max_steps) {
            return Err(state_error(
                "state.episode.steps",
                format!(
                    "is {} with done = {}, outside an episode of {} steps",
                    ep.steps, ep.done, self.max_steps
                ),
            ));
        }
        if let Some(i) = ep
            .prev_action
            .iter()
            .enumerate()
            .position(|(i, a)| !super::restore::within(*a, 1.0) || (i >= self.action_dim && *a != 0.0))
        {
            return Err(state_error(
                format!("state.episode.prev_action[{i}]"),
                format!(
                    "is {}: a clipped action lies in [-1, 1], zero past action_dim",
                    ep.prev_action[i]
                ),
            ));
        }
        let drawn = T::episode(&self.cfg, ep.info.episode_seed)?;
        check_against_draw(
            &to_tree(&ep.lp, "state.episode.lp")?,
            &to_tree(&drawn, "state.episode.lp")?,
            &T::evolving(&self.cfg),
            "state.episode.lp",
        )?;
        let (done_steps, due) = (T::physics_steps(&ep.lp), ep.steps * self.substeps as u64);
        if done_steps > due || (!ep.done && done_steps != due) {
            return Err(state_error(
                "state.episode.lp",
                format!(
                    "has run {done_steps} physics steps, but {} agent steps of {} give {due}",
                    ep.steps, self.substeps
                ),
            ));
        }
        T::check_restored(&ep.lp)?;
        self.check_stack(ep)?;
        match (self.cfg.mpc(), ep.mpc.as_ref()) {
            (None, None) => {}
            (Some(cfg), Some(p)) => {
                p.check_restored(cfg, self.action_dim, ep.info.episode_seed, "state.episode.mpc")?
            }
            (cfg, _) => {
                return Err(state_error(
                    "state.episode.mpc",
                    format!(
                        "is {}, but the configuration {} an MPC",
                        if cfg.is_some() { "missing" } else { "present" },
                        if cfg.is_some() { "has" } else { "has no" }
                    ),
                ))
            }
        }
        let first = Self::first_info(&self.cfg, &drawn, ep.info.episode_seed);
        check_against_draw(
            &to_tree(&ep.info, "state.episode.info")?,
            &to_tree(&first, "state.episode.info")?,
            INFO_EVOLVING,
            "state.episode.info",
        )
    }

    /// The info after reset of the episode `lp` drawn with `episode_seed`.
    fn first_info(cfg: &T::Config, lp: &T::Loop, episode_seed: u64) -> EnvInfo<T> {
        let reward_kind = T::objective(cfg, lp).map_or(RewardKind::ShapedV0, |o| o.kind);
        StepInfo {
            time: T::time(lp),
            task: T::info(cfg, lp),
            episode_seed,
            reward_kind,
            ..StepInfo::default()
        }
    }

    /// The closed loop of the current episode, if one has started.
    pub fn closed_loop(&self) -> Option<&T::Loop> {
        self.episode.as_ref().map(|e| &e.lp)
    }
}

impl<T: Task> EnvCore for Env<T> {
    type Info = EnvInfo<T>;

    fn observation_dim(&self) -> usize {
        Env::observation_dim(self)
    }

    fn action_dim(&self) -> usize {
        Env::action_dim(self)
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> CoreResult<&EnvInfo<T>> {
        Env::reset(self, seed, obs)
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> CoreResult<(StepOutcome, &EnvInfo<T>)> {
        Env::step(self, action, obs)
    }

    fn info(&self) -> Option<&EnvInfo<T>> {
        Env::info(self)
    }

    fn has_base(&self) -> bool {
        T::has_base(&self.cfg)
    }

    fn observation_clip(&self) -> f64 {
        T::observation_clip(&self.cfg)
    }

    fn check_restored(&self) -> CoreResult<()> {
        Env::check_restored(self)
    }

    fn empty_info(like: &EnvInfo<T>) -> EnvInfo<T> {
        like.empty_like()
    }

    fn lane_kernel(&self) -> Option<&'static str> {
        Env::lane_kernel(self)
    }

    fn step_lanes(
        kernel: &Kernel,
        envs: &mut [&mut Self],
        actions: &[&[f64]],
        obs: &mut [&mut [f64]],
    ) -> Vec<CoreResult<StepOutcome>> {
        Env::step_lanes(kernel, envs, actions, obs)
    }
}
