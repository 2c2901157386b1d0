//! The three times of an env: physics (RK4) step, agent step and episode length.

/// Physics step, agent step and episode length [s] (validated by `config::check_timing`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Physics (RK4) step [s].
    pub physics_dt: f64,
    /// Agent step [s]: a whole number of physics steps.
    pub control_dt: f64,
    /// Episode length [s]; the episode is truncated when it is reached.
    pub episode_time: f64,
}

impl Timing {
    /// The timing of a config's `physics_dt`, `control_dt` and `episode_time` [s].
    pub fn of(physics_dt: f64, control_dt: f64, episode_time: f64) -> Self {
        Self {
            physics_dt,
            control_dt,
            episode_time,
        }
    }

    /// Physics steps per agent step.
    pub fn substeps(&self) -> usize {
        (self.control_dt / self.physics_dt).round().max(1.0) as usize
    }

    /// Agent steps per episode.
    pub fn max_steps(&self) -> u64 {
        (self.episode_time / self.control_dt - 1e-9).ceil().max(1.0) as u64
    }

    /// Physics steps between updates of a controller running every `period` [s]
    /// (at least 1: a period below the physics step updates every step).
    pub fn steps_per_update(&self, period: f64) -> u64 {
        (period / self.physics_dt).round().max(1.0) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_whole_steps() {
        let t = Timing {
            physics_dt: 0.001,
            control_dt: 0.05,
            episode_time: 20.0,
        };
        assert_eq!((t.substeps(), t.max_steps()), (50, 400));
    }
}
