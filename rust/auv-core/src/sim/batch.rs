//! N environments of one kind stepped together, with autoreset and optional worker
//! threads. Env i of a batch is the same object a single env is, seeded the same way,
//! so it walks through bit-identical episodes.

use rayon::prelude::*;

use crate::error::{CoreError, CoreResult};
use crate::sim::env_core::{EnvCore, StepOutcome};
use crate::sim::outputs::{write_f32, Outputs};
use crate::sim::restore;
use crate::sim::simd::{Kernel, LANES};

/// When an ended episode is reset (Gymnasium's `AutoresetMode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AutoresetMode {
    /// The step after the end resets the env and ignores its action (Gymnasium's default).
    NextStep,
    /// The ending step resets at once; the final observation and info are kept aside.
    SameStep,
    /// Never resets by itself: the caller resets ended envs (Gymnasium's `reset_mask`);
    /// stepping an ended env is an error, raised before any env moves.
    Disabled,
}

/// Results of env i for the latest reset or step.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Slot<I> {
    /// Observation.
    pub obs: Vec<f64>,
    /// Reward (0 on a reset).
    pub reward: f64,
    /// Terminated flag.
    pub terminated: bool,
    /// Truncated flag (the env's own limit or the batch's `max_episode_steps`).
    pub truncated: bool,
    /// Info of the latest reset or step.
    pub info: Option<I>,
    /// `NextStep`: whether this step was an autoreset.
    pub was_reset: bool,
    /// `SameStep`: the final observation and info of an episode that ended this step.
    pub final_obs: Vec<f64>,
    /// See `final_obs`.
    pub final_info: Option<I>,
    /// `SameStep`: whether `final_obs`/`final_info` belong to this step.
    pub has_final: bool,
    steps: u64,
    needs_reset: bool,
}

impl<I> Slot<I> {
    fn new(obs_dim: usize) -> Self {
        Self {
            obs: vec![0.0; obs_dim],
            reward: 0.0,
            terminated: false,
            truncated: false,
            info: None,
            was_reset: false,
            final_obs: vec![0.0; obs_dim],
            final_info: None,
            has_final: false,
            steps: 0,
            needs_reset: true,
        }
    }
}

/// A batch of environments.
pub struct Batch<E: EnvCore> {
    envs: Vec<(E, Slot<E::Info>)>,
    obs_dim: usize,
    action_dim: usize,
    mode: AutoresetMode,
    max_episode_steps: Option<u64>,
    pool: Option<rayon::ThreadPool>,
    /// The lane kernel's instruction set; `None`: the scalar path.
    kernel: Option<Kernel>,
}

impl<E: EnvCore> Batch<E> {
    /// `num_envs` copies of `prototype`. `threads > 1` steps them on that many workers.
    pub fn new(
        prototype: E,
        num_envs: usize,
        mode: AutoresetMode,
        max_episode_steps: Option<u64>,
        threads: usize,
    ) -> CoreResult<Self> {
        if num_envs == 0 {
            return Err(CoreError::config("num_envs", "must be at least 1"));
        }
        if max_episode_steps == Some(0) {
            return Err(CoreError::config("max_episode_steps", "must be at least 1"));
        }
        let pool = if threads > 1 {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| CoreError::config("threads", format!("cannot start {threads} worker threads: {e}")))?;
            Some(pool)
        } else {
            None
        };
        let (obs_dim, action_dim) = (prototype.observation_dim(), prototype.action_dim());
        let envs = (0..num_envs).map(|_| (prototype.clone(), Slot::new(obs_dim))).collect();
        Ok(Self {
            envs,
            obs_dim,
            action_dim,
            mode,
            max_episode_steps,
            pool,
            kernel: Some(Kernel::detect()),
        })
    }

    /// Steps on the envs' lane kernel where they have one, under `kernel` (the
    /// default: the widest instruction set the CPU has), or with `None` always one env
    /// after the other (the scalar reference path).
    pub fn set_kernel(&mut self, kernel: Option<Kernel>) {
        self.kernel = kernel;
    }

    /// The path a step runs: `"<kernel>-lanes8-<isa>"` (the envs' lane kernel, `LANES`
    /// envs per call, under that instruction set) or `"scalar"`.
    pub fn kernel(&self) -> String {
        match (self.lane_kernel(), self.kernel) {
            (Some(name), Some(k)) => format!("{name}-lanes{LANES}-{}", k.isa()),
            _ => "scalar".to_string(),
        }
    }

    fn lane_kernel(&self) -> Option<&'static str> {
        self.kernel?;
        self.envs.first().and_then(|(e, _)| e.lane_kernel())
    }

    /// Number of envs.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false: a batch has at least one env.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Observation length of one env.
    pub fn observation_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action length of one env.
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// The autoreset mode.
    pub fn mode(&self) -> AutoresetMode {
        self.mode
    }

    /// The per-env results of the latest call.
    pub fn slots(&self) -> impl ExactSizeIterator<Item = &Slot<E::Info>> {
        self.envs.iter().map(|(_, s)| s)
    }

    /// Every env with its latest results, as JSON with the format version (for
    /// pickling mid-episode).
    pub fn state_json(&self) -> CoreResult<String>
    where
        E: serde::Serialize,
        E::Info: serde::Serialize,
    {
        let envs = restore::to_tree(&self.envs, "state.envs")?;
        restore::to_versioned_json(serde_json::json!({ "envs": envs }))
    }

    /// Restores a state from [`state_json`](Self::state_json) of a batch with the same
    /// configuration and size (format version 0, a bare list of envs, too). Every env is
    /// checked ([`EnvCore::check_restored`]) and so is its slot; the batch is unchanged
    /// on error.
    pub fn set_state_json(&mut self, state: &str, same_config: impl Fn(&E, &E) -> bool) -> CoreResult<()>
    where
        E: serde::de::DeserializeOwned,
        E::Info: serde::de::DeserializeOwned,
    {
        let value = match restore::parse_versioned(state)? {
            serde_json::Value::Object(mut m) => m
                .remove("envs")
                .ok_or_else(|| restore::state_error("state.envs", "is missing"))?,
            list => list,
        };
        let envs: Vec<(E, Slot<E::Info>)> =
            serde_json::from_value(value).map_err(|e| restore::state_error("state.envs", e.to_string()))?;
        if envs.len() != self.envs.len() {
            return Err(restore::state_error(
                "state.envs",
                format!("holds {} envs, this batch {}", envs.len(), self.envs.len()),
            ));
        }
        for (i, ((a, slot), (b, _))) in envs.iter().zip(&self.envs).enumerate() {
            if !same_config(a, b) {
                return Err(restore::state_error(
                    format!("state.envs[{i}].cfg"),
                    "was saved from a batch with another configuration",
                ));
            }
            a.check_restored().map_err(|e| restore::in_env(e, i))?;
            self.check_slot(slot, a.observation_clip())
                .map_err(|e| restore::in_env(e, i))?;
        }
        self.envs = envs;
        Ok(())
    }

    /// The invariants of a restored slot: observation lengths, values within the clip,
    /// the step counter within the batch's limit.
    fn check_slot(&self, slot: &Slot<E::Info>, clip: f64) -> CoreResult<()> {
        for (name, obs) in [("obs", &slot.obs), ("final_obs", &slot.final_obs)] {
            if obs.len() != self.obs_dim {
                return Err(restore::state_error(
                    format!("state.slot.{name}"),
                    format!("has {} entries, the observation {}", obs.len(), self.obs_dim),
                ));
            }
            if let Some(j) = obs.iter().position(|x| !restore::within(*x, clip)) {
                return Err(restore::state_error(
                    format!("state.slot.{name}[{j}]"),
                    format!("is {}, outside the observation clip {clip}", obs[j]),
                ));
            }
        }
        if let Some(limit) = self.max_episode_steps {
            if slot.steps > limit {
                return Err(restore::state_error(
                    "state.slot.steps",
                    format!("is {}, past the batch's max_episode_steps {limit}", slot.steps),
                ));
            }
        }
        Ok(())
    }

    /// Env `i` itself (for inspection).
    pub fn env(&self, i: usize) -> Option<&E> {
        self.envs.get(i).map(|(e, _)| e)
    }

    /// Resets the envs where `mask[i]` holds (all when `mask` is `None`); `seeds[i]`
    /// restarts env i's seed sequence, `None` continues it.
    pub fn reset(&mut self, seeds: &[Option<u64>], mask: Option<&[bool]>) -> CoreResult<()> {
        self.reset_into(seeds, mask, Outputs::default())
    }

    /// [`reset`](Self::reset), writing every env's observation and info (and zero
    /// rewards and flags) into `out`, whose buffers have `len()` rows (or are empty).
    pub fn reset_into(&mut self, seeds: &[Option<u64>], mask: Option<&[bool]>, out: Outputs<'_>) -> CoreResult<()> {
        if seeds.len() != self.envs.len() {
            return Err(CoreError::config(
                "seed",
                format!("expected {} seeds, got {}", self.envs.len(), seeds.len()),
            ));
        }
        if let Some(m) = mask {
            if m.len() != self.envs.len() {
                return Err(CoreError::config(
                    "reset_mask",
                    format!("expected {} entries, got {}", self.envs.len(), m.len()),
                ));
            }
        }
        let mode = self.mode;
        self.run(out, move |c, chunk, out| {
            for (k, (env, slot)) in chunk.iter_mut().enumerate() {
                let i = c * LANES + k;
                if mask.is_none_or(|m| m[i]) {
                    reset_slot(env, slot, seeds[i])?;
                }
                write_row(out, k, env, slot, mode);
            }
            Ok(())
        })
    }

    /// Steps every env with its row of `actions` (row-major, `len * action_dim`).
    /// All actions are checked before any env moves, so an error leaves the batch as it was.
    pub fn step(&mut self, actions: &[f64]) -> CoreResult<()> {
        self.step_into(actions, Outputs::default())
    }

    /// [`step`](Self::step), writing every env's results into `out`, whose buffers
    /// have `len()` rows (or are empty): each worker writes the rows of the envs it stepped.
    pub fn step_into(&mut self, actions: &[f64], out: Outputs<'_>) -> CoreResult<()> {
        let (n, a) = (self.envs.len(), self.action_dim);
        if actions.len() != n * a {
            return Err(CoreError::Action {
                reason: format!("expected actions of shape ({n}, {a}), got {} values", actions.len()),
            });
        }
        if let Some(k) = actions.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::Action {
                reason: format!(
                    "actions[{}, {}] is {}; actions must be finite",
                    k / a,
                    k % a,
                    actions[k]
                ),
            });
        }
        if self.mode == AutoresetMode::Disabled {
            if let Some(i) = self.envs.iter().position(|(_, s)| s.needs_reset) {
                return Err(CoreError::BatchEnvOver { env: i });
            }
        }
        let (mode, limit) = (self.mode, self.max_episode_steps);
        let kernel = self.lane_kernel().and(self.kernel);
        self.run(out, move |c, chunk, out| {
            step_chunk(chunk, &actions[c * LANES * a..], a, mode, limit, kernel.as_ref())?;
            for (k, (env, slot)) in chunk.iter_mut().enumerate() {
                write_row(out, k, env, slot, mode);
            }
            Ok(())
        })
    }

    /// Runs `work` on every chunk of [`LANES`] envs with its piece of `out`, on the
    /// worker threads if there are any.
    fn run(
        &mut self,
        out: Outputs<'_>,
        work: impl Fn(usize, &mut [(E, Slot<E::Info>)], &mut Outputs<'_>) -> CoreResult<()> + Send + Sync,
    ) -> CoreResult<()> {
        let chunks = self.envs.len().div_ceil(LANES);
        let pieces = out.split(LANES, self.obs_dim, chunks);
        let envs = &mut self.envs;
        match &self.pool {
            Some(pool) => pool.install(|| {
                envs.par_chunks_mut(LANES)
                    .zip(pieces.into_par_iter())
                    .enumerate()
                    .map(|(c, (chunk, mut out))| work(c, chunk, &mut out))
                    .collect::<CoreResult<()>>()
            }),
            None => envs
                .chunks_mut(LANES)
                .zip(pieces)
                .enumerate()
                .try_for_each(|(c, (chunk, mut out))| work(c, chunk, &mut out)),
        }
    }
}

fn reset_slot<E: EnvCore>(env: &mut E, slot: &mut Slot<E::Info>, seed: Option<u64>) -> CoreResult<()> {
    let info = *env.reset(seed, &mut slot.obs)?;
    slot.info = Some(info);
    slot.reward = 0.0;
    slot.terminated = false;
    slot.truncated = false;
    slot.was_reset = true;
    slot.has_final = false;
    slot.steps = 0;
    slot.needs_reset = false;
    Ok(())
}

/// Row `k` of `out` from a slot after a reset or step (rows past the buffers are skipped).
fn write_row<E: EnvCore>(out: &mut Outputs<'_>, k: usize, env: &E, slot: &Slot<E::Info>, mode: AutoresetMode) {
    let d = slot.obs.len();
    if let Some(row) = out.obs.get_mut(k * d..(k + 1) * d) {
        write_f32(row, &slot.obs);
    }
    for (buf, v) in [
        (&mut *out.terminated, slot.terminated),
        (&mut *out.truncated, slot.truncated),
    ] {
        if let Some(x) = buf.get_mut(k) {
            *x = v;
        }
    }
    if let Some(x) = out.reward.get_mut(k) {
        *x = slot.reward;
    }
    let same_step = mode == AutoresetMode::SameStep;
    if let Some(x) = out.flag.get_mut(k) {
        *x = if same_step { slot.has_final } else { slot.was_reset };
    }
    let has_base = env.has_base();
    let empty = |like: Option<&E::Info>| like.map(E::empty_info);
    if let Some(info) = slot.info.as_ref() {
        out.info.write(k, info, has_base);
    }
    if same_step {
        if let Some(row) = out.final_obs.get_mut(k * d..(k + 1) * d) {
            if slot.has_final {
                write_f32(row, &slot.final_obs);
            } else {
                row.fill(0.0);
            }
        }
        match (slot.has_final, slot.final_info.as_ref()) {
            (true, Some(info)) => out.final_info.write(k, info, has_base),
            _ => {
                if let Some(info) = empty(slot.info.as_ref()) {
                    out.final_info.write(k, &info, has_base);
                }
            }
        }
    }
}

/// One step of a chunk of at most `LANES` envs: autoresets first, then every other
/// env, together on the lane kernel (with `kernel`) or one after the other (`None`),
/// then each slot's bookkeeping.
fn step_chunk<E: EnvCore>(
    chunk: &mut [(E, Slot<E::Info>)],
    actions: &[f64],
    a: usize,
    mode: AutoresetMode,
    limit: Option<u64>,
    kernel: Option<&Kernel>,
) -> CoreResult<()> {
    let mut stepping = [false; LANES];
    for (k, (env, slot)) in chunk.iter_mut().enumerate() {
        if mode == AutoresetMode::NextStep && slot.needs_reset {
            reset_slot(env, slot, None)?;
        } else if slot.needs_reset {
            return Err(CoreError::ResetNeeded);
        } else if kernel.is_some() {
            stepping[k] = true;
        } else {
            let out = env.step(&actions[k * a..(k + 1) * a], &mut slot.obs)?.0;
            finish_slot(env, slot, out, mode, limit)?;
        }
    }
    let Some(kernel) = kernel.filter(|_| stepping.contains(&true)) else {
        return Ok(());
    };
    let mut envs = Vec::with_capacity(LANES);
    let mut obs = Vec::with_capacity(LANES);
    let mut rows = Vec::with_capacity(LANES);
    for (k, (env, slot)) in chunk.iter_mut().enumerate() {
        if stepping[k] {
            envs.push(env);
            obs.push(slot.obs.as_mut_slice());
            rows.push(&actions[k * a..(k + 1) * a]);
        }
    }
    let outcomes = E::step_lanes(kernel, &mut envs, &rows, &mut obs);
    drop((envs, obs));
    let mut outcomes = outcomes.into_iter();
    for (k, (env, slot)) in chunk.iter_mut().enumerate() {
        if stepping[k] {
            let out = outcomes.next().ok_or(CoreError::ResetNeeded)??;
            finish_slot(env, slot, out, mode, limit)?;
        }
    }
    Ok(())
}

/// A slot's bookkeeping after its env stepped: flags, info and the autoreset.
fn finish_slot<E: EnvCore>(
    env: &mut E,
    slot: &mut Slot<E::Info>,
    out: StepOutcome,
    mode: AutoresetMode,
    limit: Option<u64>,
) -> CoreResult<()> {
    slot.info = Some(*env.info().ok_or(CoreError::ResetNeeded)?);
    slot.steps += 1;
    slot.reward = out.reward;
    slot.terminated = out.terminated;
    slot.truncated = out.truncated || limit.is_some_and(|m| slot.steps >= m);
    slot.was_reset = false;
    slot.has_final = false;
    let ended = slot.terminated || slot.truncated;
    match mode {
        AutoresetMode::NextStep | AutoresetMode::Disabled => slot.needs_reset = ended,
        AutoresetMode::SameStep if ended => {
            slot.final_obs.copy_from_slice(&slot.obs);
            slot.final_info = slot.info;
            let reset_info = *env.reset(None, &mut slot.obs)?;
            slot.info = Some(reset_info);
            slot.steps = 0;
            slot.has_final = true;
        }
        AutoresetMode::SameStep => {}
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::depth::{DepthConfig, DepthEnv, Scenario};

    type Transition = (Vec<f64>, f64, bool, bool);

    fn single_run(seed: u64, steps: usize) -> Vec<Transition> {
        let mut env = DepthEnv::new(DepthConfig::preset(Scenario::Randomized)).unwrap();
        let mut obs = vec![0.0; env.observation_dim()];
        env.reset(Some(seed), &mut obs).unwrap();
        let mut out = vec![(obs.clone(), 0.0, false, false)];
        let mut needs_reset = false;
        for k in 0..steps {
            if needs_reset {
                env.reset(None, &mut obs).unwrap();
                out.push((obs.clone(), 0.0, false, false));
                needs_reset = false;
                continue;
            }
            let a = [0.9, (k as f64 * 0.7).sin(), -0.8];
            let (o, _) = env.step(&a, &mut obs).unwrap();
            out.push((obs.clone(), o.reward, o.terminated, o.truncated));
            needs_reset = o.terminated || o.truncated;
        }
        out
    }

    #[test]
    fn env_i_matches_a_single_env_across_autoresets_for_any_thread_count() {
        let steps = 450;
        let proto = DepthEnv::new(DepthConfig::preset(Scenario::Randomized)).unwrap();
        for threads in [1, 3] {
            let mut batch = Batch::new(proto.clone(), 4, AutoresetMode::NextStep, None, threads).unwrap();
            let seeds: Vec<Option<u64>> = (0..4).map(|i| Some(100 + i)).collect();
            batch.reset(&seeds, None).unwrap();
            let mut got: Vec<Vec<Transition>> = batch
                .slots()
                .map(|s| vec![(s.obs.clone(), 0.0, false, false)])
                .collect();
            for k in 0..steps {
                let a = [0.9, (k as f64 * 0.7).sin(), -0.8];
                let actions: Vec<f64> = (0..4).flat_map(|_| a).collect();
                batch.step(&actions).unwrap();
                for (g, s) in got.iter_mut().zip(batch.slots()) {
                    g.push((s.obs.clone(), s.reward, s.terminated, s.truncated));
                }
            }
            for (i, g) in got.iter().enumerate() {
                assert_eq!(g, &single_run(100 + i as u64, steps), "env {i}, threads {threads}");
            }
            assert!(got.iter().flatten().any(|t| t.2 || t.3), "no episode ended");
        }
    }

    #[test]
    fn same_step_keeps_the_final_observation_and_resets_at_once() {
        let mut cfg = DepthConfig::preset(Scenario::Paper);
        cfg.episode_time = 0.1; // two steps
        let mut batch = Batch::new(DepthEnv::new(cfg).unwrap(), 2, AutoresetMode::SameStep, None, 1).unwrap();
        batch.reset(&[Some(1), Some(2)], None).unwrap();
        batch.step(&[0.0; 6]).unwrap();
        assert!(batch.slots().all(|s| !s.has_final));
        batch.step(&[0.0; 6]).unwrap();
        for s in batch.slots() {
            assert!(s.truncated && s.has_final);
            assert_eq!(s.info.map(|i| i.time), Some(0.0), "obs/info are the reset's");
            assert!((s.final_info.map_or(0.0, |i| i.time) - 0.1).abs() < 1e-12);
            assert_ne!(s.final_obs, s.obs);
        }
    }

    #[test]
    fn max_episode_steps_truncates_and_bad_actions_leave_the_batch_untouched() {
        let proto = DepthEnv::new(DepthConfig::default()).unwrap();
        let mut batch = Batch::new(proto, 2, AutoresetMode::NextStep, Some(3), 1).unwrap();
        batch.reset(&[Some(0), Some(1)], None).unwrap();
        for _ in 0..3 {
            batch.step(&[0.0; 6]).unwrap();
        }
        assert!(batch.slots().all(|s| s.truncated));
        let before: Vec<Vec<f64>> = batch.slots().map(|s| s.obs.clone()).collect();
        let mut bad = [0.0; 6];
        bad[4] = f64::NAN;
        let err = batch.step(&bad).unwrap_err();
        assert!(matches!(err, CoreError::Action { ref reason } if reason.contains("actions[1, 1]")));
        assert_eq!(before, batch.slots().map(|s| s.obs.clone()).collect::<Vec<_>>());
        batch.step(&[0.0; 6]).unwrap();
        assert!(batch.slots().all(|s| s.was_reset));
    }
}
