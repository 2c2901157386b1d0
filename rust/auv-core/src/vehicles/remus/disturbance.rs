//! The REMUS's `disturbance` config section: the generic
//! [`crate::processes::disturbance::Disturbance`] on [X, Z, M] (tau_d [N, N, N m]),
//! with Paper A's sinusoid as the default and its per-episode randomization.

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};
use crate::processes::disturbance::DisturbanceParams;
pub use crate::processes::disturbance::{Disturbance, DisturbanceKind};
use crate::rng::{self, Stream};

/// The REMUS disturbance process on [X, Z, M] [N, N, N m].
pub type RemusDisturbance = Disturbance<3>;

/// Disturbance parameters. `amplitude` means the size of the process for every kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisturbanceConfig {
    /// The process.
    pub kind: DisturbanceKind,
    /// Per-channel size [N, N, N m]: sinusoid amplitude, uniform half-width or
    /// Gauss-Markov standard deviation. Each >= 0.
    pub amplitude: [f64; 3],
    /// Sinusoid angular frequency [rad/s], >= 0.
    pub frequency: f64,
    /// Sinusoid phases [rad].
    pub phase: [f64; 3],
    /// Gauss-Markov correlation time [s], > 0.
    pub time_constant: f64,
    /// Draw the parameters per episode: amplitudes times U(amplitude_scale_range),
    /// frequency times U(frequency_scale_range), phases U(0, 2 pi).
    pub randomize: bool,
    /// Range of the per-channel amplitude multiplier when randomized.
    pub amplitude_scale_range: [f64; 2],
    /// Range of the frequency multiplier when randomized.
    pub frequency_scale_range: [f64; 2],
}

impl Default for DisturbanceConfig {
    fn default() -> Self {
        Self {
            kind: DisturbanceKind::Sinusoid,
            amplitude: [1.0, 5.0, 1.0],
            frequency: 0.5,
            phase: [0.0; 3],
            time_constant: 5.0,
            randomize: false,
            amplitude_scale_range: [0.0, 1.5],
            frequency_scale_range: [0.5, 2.0],
        }
    }
}

impl DisturbanceConfig {
    /// Rejects negative amplitudes, non-positive time constants and bad ranges.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        for (i, &a) in self.amplitude.iter().enumerate() {
            if !(a.is_finite() && a >= 0.0) {
                return Err(CoreError::config(
                    format!("{prefix}amplitude[{i}]"),
                    format!("must be finite and >= 0, got {a}"),
                ));
            }
        }
        for (i, &p) in self.phase.iter().enumerate() {
            if !p.is_finite() {
                return Err(CoreError::config(
                    format!("{prefix}phase[{i}]"),
                    format!("must be finite, got {p}"),
                ));
            }
        }
        if !(self.frequency.is_finite() && self.frequency >= 0.0) {
            return Err(CoreError::config(
                format!("{prefix}frequency"),
                format!("must be finite and >= 0, got {}", self.frequency),
            ));
        }
        if !(self.time_constant.is_finite() && self.time_constant > 0.0) {
            return Err(CoreError::config(
                format!("{prefix}time_constant"),
                format!("must be finite and > 0, got {}", self.time_constant),
            ));
        }
        crate::config::check_range(
            &format!("{prefix}amplitude_scale_range"),
            self.amplitude_scale_range,
            0.0,
        )?;
        crate::config::check_range(
            &format!("{prefix}frequency_scale_range"),
            self.frequency_scale_range,
            0.0,
        )?;
        Ok(())
    }
}

impl DisturbanceConfig {
    /// The process of the episode with seed `seed`, for physics step `dt` [s]. When
    /// randomized, the stream draws the amplitudes, the frequency, then the phases.
    pub fn process(&self, seed: u64, dt: f64) -> RemusDisturbance {
        let mut rng = rng::stream(seed, Stream::Disturbance);
        let (mut amplitude, mut frequency, mut phase) = (self.amplitude, self.frequency, self.phase);
        if self.randomize {
            let [lo, hi] = self.amplitude_scale_range;
            for a in amplitude.iter_mut() {
                *a *= rng::uniform(&mut rng, lo, hi);
            }
            let [lo, hi] = self.frequency_scale_range;
            frequency *= rng::uniform(&mut rng, lo, hi);
            for p in phase.iter_mut() {
                *p = rng::uniform(&mut rng, 0.0, std::f64::consts::TAU);
            }
        }
        let params = DisturbanceParams {
            kind: self.kind,
            amplitude,
            frequency,
            phase,
            time_constant: self.time_constant,
        };
        Disturbance::new(&params, rng, dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(kind: DisturbanceKind) -> DisturbanceConfig {
        DisturbanceConfig {
            kind,
            ..DisturbanceConfig::default()
        }
    }

    #[test]
    fn sinusoid_matches_paper_a() {
        let mut d = cfg(DisturbanceKind::Sinusoid).process(0, 1e-3);
        let t = 1.3_f64;
        let f = d.sample(t);
        assert_eq!(f, [(0.5 * t).sin(), 5.0 * (0.5 * t).sin(), (0.5 * t).sin()]);
        let c = DisturbanceConfig {
            phase: [0.3, -1.0, 2.0],
            ..cfg(DisturbanceKind::Sinusoid)
        };
        let mut d = c.process(0, 1e-3);
        // The rotated carrier stays within rounding of the direct formula over 30 s.
        for k in 0..30_000 {
            let t = k as f64 * 1e-3;
            let f = d.sample(t);
            for (i, fi) in f.iter().enumerate() {
                let exact = c.amplitude[i] * (0.5 * t + c.phase[i]).sin();
                assert!((fi - exact).abs() < 1e-12 * c.amplitude[i], "step {k}: {fi} vs {exact}");
            }
        }
    }

    #[test]
    fn uniform_is_bounded_seeded_and_roughly_centered() {
        let c = DisturbanceConfig {
            amplitude: [3.0; 3],
            ..cfg(DisturbanceKind::Uniform)
        };
        let mut a = c.process(42, 1e-3);
        let mut b = c.process(42, 1e-3);
        let mut sum = 0.0;
        for k in 0..20_000 {
            let x = a.sample(k as f64 * 1e-3);
            assert_eq!(x, b.sample(k as f64 * 1e-3));
            assert!(x.iter().all(|v| v.abs() <= 3.0));
            sum += x[0];
        }
        assert!((sum / 20_000.0).abs() < 0.1);
    }

    #[test]
    fn gauss_markov_has_the_configured_variance_and_correlation() {
        let c = DisturbanceConfig {
            amplitude: [2.0, 0.0, 0.0],
            time_constant: 0.05,
            ..cfg(DisturbanceKind::GaussMarkov)
        };
        let dt = 1e-3;
        let mut d = c.process(3, dt);
        let n = 400_000;
        let xs: Vec<f64> = (0..n).map(|k| d.sample(k as f64 * dt)[0]).collect();
        let var = xs.iter().map(|x| x * x).sum::<f64>() / n as f64;
        assert!((var.sqrt() - 2.0).abs() < 0.15, "std {}", var.sqrt());
        // Autocorrelation at one time constant is about exp(-1).
        let lag = 50;
        let cov = xs.windows(lag + 1).map(|w| w[0] * w[lag]).sum::<f64>() / (n - lag) as f64;
        assert!((cov / var - (-1.0_f64).exp()).abs() < 0.08, "rho {}", cov / var);
    }

    #[test]
    fn negative_amplitude_is_rejected_by_name() {
        let c = DisturbanceConfig {
            amplitude: [1.0, -1.0, 0.0],
            ..DisturbanceConfig::default()
        };
        let err = c.validate("disturbance.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "disturbance.amplitude[1]"));
    }
}
