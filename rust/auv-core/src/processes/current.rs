//! A water current that changes during the episode, written once for any vehicle: a
//! velocity in the inertial (NED) frame on `D` axes that holds an initial value, then
//! at a random time ramps linearly to a final value (a ramp of zero steps is a step).
//! The vehicle turns it into force through its damping on the relative velocity.

use serde::{Deserialize, Serialize};

use crate::error::CoreResult;
use crate::processes::events::{draw_step, validate_range, validate_time_range};
use crate::rng::{self, Stream};

/// The largest current component a config may ask for [m/s].
pub const MAX_CURRENT: f64 = 5.0;
/// The longest ramp a config may ask for [s].
pub const MAX_RAMP: f64 = 1e4;

/// A current on `D` inertial axes (the REMUS's [x, z], the ROV's [x, y, z]).
///
/// Every key is required in JSON: a configuration is always merged into its preset's
/// complete form first (serde's `default` does not take const generics).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentConfig<const D: usize> {
    /// Whether a current acts. Default false.
    pub enabled: bool,
    /// Each axis's velocity before the change [m/s], uniform in its range within +-5.
    #[serde(with = "crate::serde_array")]
    pub initial_range: [[f64; 2]; D],
    /// Each axis's velocity after the change [m/s], uniform in its range within +-5.
    #[serde(with = "crate::serde_array")]
    pub final_range: [[f64; 2]; D],
    /// When the change starts [s], uniform in this range.
    pub change_time_range: [f64; 2],
    /// How long it ramps [s], uniform in this range within [0, 1e4]; 0 is a step.
    pub ramp_duration_range: [f64; 2],
}

impl<const D: usize> CurrentConfig<D> {
    /// Checks every value (whether or not enabled); the error names the key.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        for (key, ranges) in [
            ("initial_range", &self.initial_range),
            ("final_range", &self.final_range),
        ] {
            for (i, &r) in ranges.iter().enumerate() {
                validate_range(&format!("{prefix}{key}[{i}]"), r, -MAX_CURRENT, MAX_CURRENT)?;
            }
        }
        validate_time_range(&format!("{prefix}change_time_range"), self.change_time_range)?;
        validate_range(
            &format!("{prefix}ramp_duration_range"),
            self.ramp_duration_range,
            0.0,
            MAX_RAMP,
        )
    }

    /// The current of episode `seed` (its own stream: the initial velocity, the final
    /// one, the change's time, then its ramp) with physics step `dt` [s]; `None` when
    /// disabled.
    pub fn process(&self, seed: u64, dt: f64) -> Option<Current<D>> {
        self.enabled.then(|| {
            let mut r = rng::stream(seed, Stream::Current);
            let initial = self.initial_range.map(|[lo, hi]| rng::uniform(&mut r, lo, hi));
            let fin = self.final_range.map(|[lo, hi]| rng::uniform(&mut r, lo, hi));
            let at_step = draw_step(&mut r, self.change_time_range, dt);
            let [lo, hi] = self.ramp_duration_range;
            let ramp_steps = (rng::uniform(&mut r, lo, hi) / dt).round() as u64;
            Current {
                initial,
                fin,
                at_step,
                ramp_steps,
            }
        })
    }
}

/// One episode's current.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Current<const D: usize> {
    /// The velocity before the change [m/s].
    #[serde(with = "crate::serde_array")]
    pub initial: [f64; D],
    /// The velocity after it [m/s].
    #[serde(rename = "final", with = "crate::serde_array")]
    pub fin: [f64; D],
    /// The first physics step of the change.
    pub at_step: u64,
    /// Its length in physics steps (0: a step).
    pub ramp_steps: u64,
}

impl<const D: usize> Current<D> {
    /// The inertial velocity [m/s] over physics step `step`.
    #[inline]
    pub fn velocity(&self, step: u64) -> [f64; D] {
        if step < self.at_step {
            return self.initial;
        }
        let done = step - self.at_step;
        if done >= self.ramp_steps {
            return self.fin;
        }
        let f = done as f64 / self.ramp_steps as f64;
        std::array::from_fn(|i| self.initial[i] + f * (self.fin[i] - self.initial[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> CurrentConfig<2> {
        CurrentConfig {
            enabled: true,
            initial_range: [[-0.2, 0.2], [0.0, 0.0]],
            final_range: [[0.3, 0.5], [-0.1, 0.1]],
            change_time_range: [5.0, 10.0],
            ramp_duration_range: [0.0, 4.0],
        }
    }

    #[test]
    fn holds_ramps_and_holds_again() {
        let c = Current {
            initial: [0.1, 0.0],
            fin: [0.5, -0.2],
            at_step: 100,
            ramp_steps: 40,
        };
        assert_eq!(c.velocity(0), [0.1, 0.0]);
        assert_eq!(c.velocity(99), [0.1, 0.0]);
        assert_eq!(c.velocity(100), [0.1, 0.0]);
        let mid = c.velocity(120);
        assert!((mid[0] - 0.3).abs() < 1e-15 && (mid[1] + 0.1).abs() < 1e-15);
        assert_eq!(c.velocity(140), [0.5, -0.2]);
        assert_eq!(c.velocity(10_000), [0.5, -0.2]);
        let step = Current { ramp_steps: 0, ..c };
        assert_eq!(step.velocity(99), [0.1, 0.0]);
        assert_eq!(step.velocity(100), [0.5, -0.2]);
    }

    #[test]
    fn draws_are_seeded_and_within_their_ranges() {
        let c = cfg();
        for seed in 0..100 {
            let d = c.process(seed, 0.001).unwrap();
            assert_eq!(d, c.process(seed, 0.001).unwrap());
            assert!(d.initial[0].abs() <= 0.2 && d.initial[1] == 0.0);
            assert!((0.3..=0.5).contains(&d.fin[0]) && d.fin[1].abs() <= 0.1);
            assert!((5000..=10_000).contains(&d.at_step) && d.ramp_steps <= 4000);
        }
        assert!(CurrentConfig { enabled: false, ..c }.process(0, 0.001).is_none());
    }

    #[test]
    fn bad_values_name_their_key() {
        let bad = CurrentConfig {
            final_range: [[0.0, 9.0], [0.0, 0.0]],
            ..cfg()
        };
        let err = bad.validate("sea.current.").unwrap_err().to_string();
        assert!(err.contains("sea.current.final_range[0]"), "{err}");
        let bad = CurrentConfig {
            ramp_duration_range: [-1.0, 0.0],
            ..cfg()
        };
        let err = bad.validate("sea.current.").unwrap_err().to_string();
        assert!(err.contains("sea.current.ramp_duration_range"), "{err}");
    }
}
