//! The learned controller in the Rust closed loop: each agent step the policy picks
//! the action from the observation and the env runs its physics substeps (with the
//! base controller underneath when the env has one, the action then being its residual).

use super::MlpPolicy;
use crate::error::CoreResult;
use crate::sim::{Env, EnvInfo, Task};
use crate::StepOutcome;

/// An env of task `T` driven by an [`MlpPolicy`].
///
/// The policy sees the observation rounded to float32, as the Python env hands it to
/// SB3 (the agent was trained on those), so a Rust episode retraces the Python one.
/// The policy's side of a step allocates nothing (its buffers are the runner's and the
/// policy's, sized once); the env's step is the core's own (with a Paper A base it
/// currently allocates in the fuzzy compensators' basis functions).
#[derive(Debug, Clone)]
pub struct PolicyRunner<T: Task> {
    env: Env<T>,
    policy: MlpPolicy,
    obs: Vec<f64>,
    input: Vec<f64>,
    action: Vec<f64>,
}

impl<T: Task> PolicyRunner<T> {
    /// Puts `policy` in charge of `env`; fails if it was exported for another env or
    /// other spaces ([`MlpPolicy::check_env`]). Reset before stepping.
    pub fn new(policy: MlpPolicy, env: Env<T>) -> CoreResult<Self> {
        policy.check_env::<T>(env.config())?;
        let (n_obs, n_act) = (env.observation_dim(), env.action_dim());
        Ok(Self {
            env,
            policy,
            obs: vec![0.0; n_obs],
            input: vec![0.0; n_obs],
            action: vec![0.0; n_act],
        })
    }

    /// The policy's own env ([`MlpPolicy::make_env`]) under it.
    pub fn from_policy(policy: MlpPolicy) -> CoreResult<Self> {
        let env = policy.make_env::<T>()?;
        Self::new(policy, env)
    }

    /// Starts an episode ([`Env::reset`]).
    pub fn reset(&mut self, seed: Option<u64>) -> CoreResult<&EnvInfo<T>> {
        self.env.reset(seed, &mut self.obs)
    }

    /// One agent step: the policy's action on the current observation, then the env's step.
    pub fn step(&mut self) -> CoreResult<(StepOutcome, &EnvInfo<T>)> {
        self.choose()?;
        self.env.step(&self.action, &mut self.obs)
    }

    /// The policy's action on the current observation, rounded to float32 first.
    fn choose(&mut self) -> CoreResult<()> {
        for (x, o) in self.input.iter_mut().zip(&self.obs) {
            *x = f64::from(*o as f32);
        }
        self.policy.act(&self.input, &mut self.action)
    }

    /// Resets with `seed` and steps until the episode ends, calling `on_step` after
    /// every step with the action applied, the outcome and the info; returns the number of steps.
    pub fn run_episode(
        &mut self,
        seed: Option<u64>,
        mut on_step: impl FnMut(&[f64], &StepOutcome, &EnvInfo<T>),
    ) -> CoreResult<u64> {
        self.reset(seed)?;
        let mut steps = 0;
        loop {
            self.choose()?;
            let (out, info) = self.env.step(&self.action, &mut self.obs)?;
            steps += 1;
            on_step(&self.action, &out, info);
            if out.terminated || out.truncated {
                return Ok(steps);
            }
        }
    }

    /// The current observation (float64, as the env wrote it).
    pub fn observation(&self) -> &[f64] {
        &self.obs
    }

    /// The last action the policy chose.
    pub fn action(&self) -> &[f64] {
        &self.action
    }

    /// The env.
    pub fn env(&self) -> &Env<T> {
        &self.env
    }

    /// The policy.
    pub fn policy(&self) -> &MlpPolicy {
        &self.policy
    }
}
