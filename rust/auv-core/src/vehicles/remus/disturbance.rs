//! External disturbance forces tau_d [N, N, N m], drawn from the episode's
//! disturbance stream. A sample is held constant over one physics step (through
//! all four RK4 stages), as Paper B does with its per-step random force.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};
use crate::rng::{self, Stream};

/// Which disturbance process acts on the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceKind {
    /// No disturbance.
    None,
    /// `amplitude_i * sin(frequency * t + phase_i)` (Paper A, A.3).
    Sinusoid,
    /// i.i.d. `U(-amplitude_i, amplitude_i)` at every physics step (Paper B, B.3).
    Uniform,
    /// First-order Gauss-Markov process with stationary standard deviation
    /// `amplitude_i` and correlation time `time_constant`: a slowly varying current.
    GaussMarkov,
}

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

/// One episode's disturbance process.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Disturbance {
    kind: DisturbanceKind,
    amplitude: [f64; 3],
    frequency: f64,
    /// sin and cos of each phase, so a sample needs one sin_cos instead of three sines.
    phase_trig: [(f64, f64); 3],
    /// sin and cos of frequency * dt: the rotation that advances sin(w t) by one step.
    step_trig: (f64, f64),
    /// sin and cos of frequency * t at the next sample, advanced by `step_trig`.
    carrier: (f64, f64),
    /// Samples taken so far (the carrier is recomputed exactly every 1024).
    samples: u64,
    /// exp(-dt / time_constant) for the exact Gauss-Markov discretization.
    decay: f64,
    /// Gauss-Markov state.
    state: [f64; 3],
    rng: ChaCha8Rng,
}

impl Disturbance {
    /// The process of the episode with seed `seed`, for physics step `dt`.
    pub fn new(cfg: &DisturbanceConfig, seed: u64, dt: f64) -> Self {
        let mut rng = rng::stream(seed, Stream::Disturbance);
        let (mut amplitude, mut frequency, mut phase) = (cfg.amplitude, cfg.frequency, cfg.phase);
        if cfg.randomize {
            let [lo, hi] = cfg.amplitude_scale_range;
            for a in amplitude.iter_mut() {
                *a *= rng::uniform(&mut rng, lo, hi);
            }
            let [lo, hi] = cfg.frequency_scale_range;
            frequency *= rng::uniform(&mut rng, lo, hi);
            for p in phase.iter_mut() {
                *p = rng::uniform(&mut rng, 0.0, std::f64::consts::TAU);
            }
        }
        let mut state = [0.0; 3];
        if cfg.kind == DisturbanceKind::GaussMarkov {
            // Start from the stationary distribution so statistics do not depend on time.
            for (s, a) in state.iter_mut().zip(amplitude) {
                *s = a * normal(&mut rng);
            }
        }
        Self {
            kind: cfg.kind,
            amplitude,
            frequency,

            phase_trig: phase.map(f64::sin_cos),
            step_trig: (frequency * dt).sin_cos(),
            carrier: (0.0, 1.0),
            samples: 0,
            decay: (-dt / cfg.time_constant).exp(),
            state,
            rng,
        }
    }

    /// The force held over the physics step that starts at time `t`; advances the
    /// process. Samples must come once per physics step, in order (t = k dt).
    pub fn sample(&mut self, t: f64) -> [f64; 3] {
        match self.kind {
            DisturbanceKind::None => [0.0; 3],
            DisturbanceKind::Sinusoid => {
                // sin(w t) advances by a fixed rotation per step; an exact evaluation every
                // 1024 steps keeps rounding from accumulating.
                let (s, c) = if self.samples % 1024 == 0 {
                    (self.frequency * t).sin_cos()
                } else {
                    self.carrier
                };
                let (sh, ch) = self.step_trig;
                self.carrier = (s * ch + c * sh, c * ch - s * sh);
                self.samples += 1;
                // sin(w t + phi) = sin(w t) cos(phi) + cos(w t) sin(phi)
                std::array::from_fn(|i| {
                    let (sp, cp) = self.phase_trig[i];
                    self.amplitude[i] * (s * cp + c * sp)
                })
            }
            DisturbanceKind::Uniform => std::array::from_fn(|i| rng::symmetric(&mut self.rng, self.amplitude[i])),
            DisturbanceKind::GaussMarkov => {
                let out = self.state;
                let gain = (1.0 - self.decay * self.decay).sqrt();
                for i in 0..3 {
                    self.state[i] = self.decay * self.state[i] + self.amplitude[i] * gain * normal(&mut self.rng);
                }
                out
            }
        }
    }

    /// The per-channel size actually drawn for this episode.
    pub fn amplitude(&self) -> [f64; 3] {
        self.amplitude
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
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
        let mut d = Disturbance::new(&cfg(DisturbanceKind::Sinusoid), 0, 1e-3);
        let t = 1.3_f64;
        let f = d.sample(t);
        assert_eq!(f, [(0.5 * t).sin(), 5.0 * (0.5 * t).sin(), (0.5 * t).sin()]);
        let c = DisturbanceConfig {
            phase: [0.3, -1.0, 2.0],
            ..cfg(DisturbanceKind::Sinusoid)
        };
        let mut d = Disturbance::new(&c, 0, 1e-3);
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
        let mut a = Disturbance::new(&c, 42, 1e-3);
        let mut b = Disturbance::new(&c, 42, 1e-3);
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
        let mut d = Disturbance::new(&c, 3, dt);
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
