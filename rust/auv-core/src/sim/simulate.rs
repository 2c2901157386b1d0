//! A base controller alone (zero residual) for a number of physics steps of the first
//! episode of a master seed, exactly as the env seeds it (`simulate_base`, `simulate_rov`).

use super::config::TaskConfig;
use super::task::Task;
use crate::error::{CoreError, CoreResult};
use crate::rng::SeedSequence;

/// Runs the base controller of `cfg` alone for `steps` physics steps of the first
/// episode of master seed `seed`; stops early if the plant diverges.
pub fn simulate<T: Task>(cfg: &T::Config, seed: u64, steps: u64) -> CoreResult<Vec<T::Sample>> {
    T::validate(cfg)?;
    if cfg.mpc().is_some() {
        return Err(CoreError::config(
            "mpc",
            "a standalone run has the base controller alone; the MPC plans at the agent rate in an env",
        ));
    }
    let episode_seed = SeedSequence::new(seed).next_episode_seed();
    let mut lp = T::episode(cfg, episode_seed)?;
    let zero = T::zero_residual(cfg);
    T::begin_agent_step(&mut lp, &zero);
    let mut out = Vec::with_capacity(steps.min(10_000_000) as usize);
    for _ in 0..steps {
        let Ok(record) = T::substep(&mut lp, &zero) else { break };
        out.push(T::sample(&lp, record));
    }
    Ok(out)
}
