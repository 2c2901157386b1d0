//! The ROV's `disturbance` config section: Paper B's 4-channel body-frame disturbance
//! d [N, N, N, N m] (B.3), the generic [`crate::processes::disturbance::Disturbance`]
//! plus a constant bias, held over one physics step (all RK4 stages).

use serde::{Deserialize, Serialize};

use crate::config::{check_non_negative, check_positive, check_range};
use crate::error::{CoreError, CoreResult};
use crate::processes::disturbance::{Disturbance, DisturbanceKind, DisturbanceParams};
use crate::rng::{self, Stream};

/// Which random process acts on the vehicle (on top of the constant `bias`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RovDisturbanceKind {
    /// No random part.
    None,
    /// i.i.d. U(-amplitude_i, amplitude_i) at every physics step (B-7).
    Uniform,
    /// First-order Gauss-Markov process, stationary std `amplitude_i`, correlation time `time_constant`.
    GaussMarkov,
}

/// Disturbance parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RovDisturbanceConfig {
    /// The random process. Default uniform.
    pub kind: RovDisturbanceKind,
    /// Per-channel size [N, N, N, N m]: uniform half-width or Gauss-Markov std, >= 0. Default 3 (B.3).
    pub amplitude: [f64; 4],
    /// Gauss-Markov correlation time [s], > 0. Default 5.
    pub time_constant: f64,
    /// Constant part (tether pull, current) [N, N, N, N m]. Default 0.
    pub bias: [f64; 4],
    /// Draw per episode: amplitudes times U(amplitude_scale_range), bias plus U(-bias_range, bias_range). Default false.
    pub randomize: bool,
    /// Randomized: range of the per-channel amplitude multiplier, >= 0. Default [0.5, 1.5].
    pub amplitude_scale_range: [f64; 2],
    /// Randomized: half-width of the per-channel bias draw [N, N, N, N m], >= 0. Default 0.
    pub bias_range: [f64; 4],
}

impl Default for RovDisturbanceConfig {
    fn default() -> Self {
        Self {
            kind: RovDisturbanceKind::Uniform,
            amplitude: [3.0; 4],
            time_constant: 5.0,
            bias: [0.0; 4],
            randomize: false,
            amplitude_scale_range: [0.5, 1.5],
            bias_range: [0.0; 4],
        }
    }
}

impl RovDisturbanceConfig {
    /// Rejects negative sizes, non-positive time constants and bad ranges.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        check_non_negative(&format!("{prefix}amplitude"), &self.amplitude)?;
        check_positive(&format!("{prefix}time_constant"), &[self.time_constant])?;
        if let Some(i) = self.bias.iter().position(|b| !b.is_finite()) {
            return Err(CoreError::config(format!("{prefix}bias[{i}]"), "must be finite"));
        }
        check_range(
            &format!("{prefix}amplitude_scale_range"),
            self.amplitude_scale_range,
            0.0,
        )?;
        check_non_negative(&format!("{prefix}bias_range"), &self.bias_range)?;
        Ok(())
    }
}

impl RovDisturbanceConfig {
    /// The process of the episode with seed `seed`, for physics step `dt` [s]. Parameter
    /// draws (amplitudes, then biases) come first on the stream, then the samples.
    pub fn process(&self, seed: u64, dt: f64) -> RovDisturbance {
        let mut rng = rng::stream(seed, Stream::Disturbance);
        let (mut amplitude, mut bias) = (self.amplitude, self.bias);
        if self.randomize {
            let [lo, hi] = self.amplitude_scale_range;
            for a in amplitude.iter_mut() {
                *a *= rng::uniform(&mut rng, lo, hi);
            }
            for (b, r) in bias.iter_mut().zip(self.bias_range) {
                *b += rng::symmetric(&mut rng, r);
            }
        }
        let kind = match self.kind {
            RovDisturbanceKind::None => DisturbanceKind::None,
            RovDisturbanceKind::Uniform => DisturbanceKind::Uniform,
            RovDisturbanceKind::GaussMarkov => DisturbanceKind::GaussMarkov,
        };
        let params = DisturbanceParams {
            kind,
            amplitude,
            frequency: 0.0,
            phase: [0.0; 4],
            time_constant: self.time_constant,
        };
        RovDisturbance {
            random: Disturbance::new(&params, rng, dt),
            bias,
        }
    }
}

/// One episode's disturbance d: the generic random process plus the constant bias.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RovDisturbance {
    random: Disturbance<4>,
    bias: [f64; 4],
}

impl RovDisturbance {
    /// A constant `value` [N, N, N, N m] (a causal planner's model: the disturbance held
    /// at its estimate now): no random part, all of it bias.
    pub fn constant(value: [f64; 4], dt: f64) -> Self {
        let none = DisturbanceParams {
            kind: DisturbanceKind::None,
            amplitude: [0.0; 4],
            frequency: 0.0,
            phase: [0.0; 4],
            time_constant: 1.0,
        };
        Self {
            random: Disturbance::new(&none, crate::rng::stream(0, crate::rng::Stream::Disturbance), dt),
            bias: value,
        }
    }

    /// The invariant of a restored disturbance ([`Disturbance::check_restored`]).
    pub fn check_restored(&self, dt: f64, field: &str) -> crate::error::CoreResult<()> {
        self.random.check_restored(dt, &format!("{field}.random"))
    }

    /// The disturbance held over the physics step that starts at `t` [s]; advances the process.
    #[inline]
    pub fn sample(&mut self, t: f64) -> [f64; 4] {
        let random = self.random.sample(t);
        std::array::from_fn(|i| random[i] + self.bias[i])
    }

    /// The per-channel size drawn for this episode.
    pub fn amplitude(&self) -> [f64; 4] {
        self.random.amplitude()
    }

    /// The constant part drawn for this episode.
    pub fn bias(&self) -> [f64; 4] {
        self.bias
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_is_bounded_seeded_and_centred() {
        let cfg = RovDisturbanceConfig::default();
        let mut a = cfg.process(1, 1e-3);
        let mut b = cfg.process(1, 1e-3);
        let mut sum = [0.0; 4];
        for _ in 0..20_000 {
            let x = a.sample(0.0);
            assert_eq!(x, b.sample(0.0));
            assert!(x.iter().all(|v| v.abs() <= 3.0));
            for i in 0..4 {
                sum[i] += x[i];
            }
        }
        assert!(sum.iter().all(|s| (s / 20_000.0).abs() < 0.1));
    }

    #[test]
    fn randomized_bias_is_drawn_and_added() {
        let cfg = RovDisturbanceConfig {
            kind: RovDisturbanceKind::None,
            randomize: true,
            bias_range: [2.0; 4],
            ..RovDisturbanceConfig::default()
        };
        let mut d = cfg.process(9, 1e-3);
        let b = d.bias();
        assert!(b.iter().all(|v| v.abs() <= 2.0) && b != [0.0; 4]);
        assert_eq!(d.sample(0.0), b);
    }

    #[test]
    fn validation_names_fields() {
        let cfg = RovDisturbanceConfig {
            amplitude: [3.0, 3.0, -1.0, 3.0],
            ..RovDisturbanceConfig::default()
        };
        let err = cfg.validate("disturbance.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "disturbance.amplitude[2]"));
    }
}
