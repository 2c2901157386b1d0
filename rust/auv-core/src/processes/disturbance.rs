//! External disturbance forces on `N` generalized-force channels, drawn from the
//! episode's disturbance stream. A sample is held constant over one physics step
//! (through all four RK4 stages). Each vehicle's config draws the episode's
//! parameters (`DisturbanceParams`) and hands over the stream; the process is the same.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::rng;
use crate::sim::real::Real;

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

/// One episode's parameters (after any per-episode draw).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceParams<const N: usize> {
    /// The process.
    pub kind: DisturbanceKind,
    /// Per-channel size (the channel's force unit): sinusoid amplitude, uniform
    /// half-width or Gauss-Markov standard deviation, each >= 0.
    pub amplitude: [f64; N],
    /// Sinusoid angular frequency [rad/s].
    pub frequency: f64,
    /// Sinusoid phases [rad].
    pub phase: [f64; N],
    /// Gauss-Markov correlation time [s], > 0.
    pub time_constant: f64,
}

/// A sinusoid's state as [`Disturbance::sinusoid`] exports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SinusoidState<const N: usize> {
    /// Per-channel amplitude.
    pub amplitude: [f64; N],
    /// Angular frequency [rad/s].
    pub frequency: f64,
    /// sin and cos of each phase.
    pub phase_trig: [(f64, f64); N],
    /// sin and cos of frequency * dt.
    pub step_trig: (f64, f64),
    /// sin and cos of frequency * t at the next sample.
    pub carrier: (f64, f64),
    /// Samples taken so far (the carrier is recomputed exactly every 1024).
    pub samples: u64,
}

/// One episode's disturbance process on `N` channels.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Disturbance<const N: usize> {
    kind: DisturbanceKind,
    #[serde(with = "crate::serde_array")]
    amplitude: [f64; N],
    frequency: f64,
    /// sin and cos of each phase, so a sample needs one sin_cos instead of N sines.
    #[serde(with = "crate::serde_array")]
    phase_trig: [(f64, f64); N],
    /// sin and cos of frequency * dt: the rotation that advances sin(w t) by one step.
    step_trig: (f64, f64),
    /// sin and cos of frequency * t at the next sample, advanced by `step_trig`.
    carrier: (f64, f64),
    /// Samples taken so far (the carrier is recomputed exactly every 1024).
    samples: u64,
    /// exp(-dt / time_constant) for the exact Gauss-Markov discretization.
    decay: f64,
    /// Gauss-Markov state.
    #[serde(with = "crate::serde_array")]
    state: [f64; N],
    rng: ChaCha8Rng,
}

impl<const N: usize> Disturbance<N> {
    /// The process with parameters `p` for physics step `dt` [s]; `rng` is the
    /// episode's disturbance stream after the parameter draws (a Gauss-Markov process
    /// takes its stationary initial state from it first, then every sample).
    pub fn new(p: &DisturbanceParams<N>, mut rng: ChaCha8Rng, dt: f64) -> Self {
        let mut state = [0.0; N];
        if p.kind == DisturbanceKind::GaussMarkov {
            // Start from the stationary distribution so statistics do not depend on time.
            for (s, a) in state.iter_mut().zip(p.amplitude) {
                *s = a * normal(&mut rng);
            }
        }
        Self {
            kind: p.kind,
            amplitude: p.amplitude,
            frequency: p.frequency,
            phase_trig: p.phase.map(f64::sin_cos),
            step_trig: (p.frequency * dt).sin_cos(),
            carrier: (0.0, 1.0),
            samples: 0,
            decay: (-dt / p.time_constant).exp(),
            state,
            rng,
        }
    }

    /// A constant force `value` (a planner's model of a disturbance it cannot foresee,
    /// held at its last estimate): a sinusoid of zero frequency whose carrier and phase
    /// make every sample exactly `value`, so the lane kernels run it as they are.
    pub fn constant(value: [f64; N], dt: f64, rng: ChaCha8Rng) -> Self {
        Self {
            kind: DisturbanceKind::Sinusoid,
            amplitude: value,
            frequency: 0.0,
            // sin and cos of pi / 2, exactly: a sample is amplitude * (0 * 0 + 1 * 1).
            phase_trig: [(1.0, 0.0); N],
            step_trig: (0.0, 1.0),
            carrier: (0.0, 1.0),
            samples: 0,
            decay: (-dt).exp(),
            state: [0.0; N],
            rng,
        }
    }

    /// The fields that change as the process runs (paths in its JSON form).
    pub const EVOLVING: &'static [&'static str] = &["state", "carrier", "samples", "rng/word_pos"];

    /// The invariant of a restored process (`field` is its path): a sinusoid's carried
    /// sin and cos agree with its time (`samples` physics steps of `dt`).
    pub fn check_restored(&self, dt: f64, field: &str) -> crate::error::CoreResult<()> {
        if self.kind != DisturbanceKind::Sinusoid {
            return Ok(());
        }
        let (s, c) = (self.frequency * self.samples as f64 * dt).sin_cos();
        crate::sim::restore::check_close(
            &format!("{field}.carrier"),
            &[self.carrier.0, self.carrier.1],
            &[s, c],
            1e-6,
        )
    }

    /// The force held over the physics step that starts at time `t` [s]; advances the
    /// process. Samples must come once per physics step, in order (t = k dt).
    #[inline]
    pub fn sample(&mut self, t: f64) -> [f64; N] {
        match self.kind {
            DisturbanceKind::None => [0.0; N],
            DisturbanceKind::Sinusoid => {
                // sin(w t) advances by a fixed rotation per step; an exact evaluation every
                // 1024 steps keeps rounding from accumulating.
                let (s, c) = if self.samples.is_multiple_of(1024) {
                    (self.frequency * t).sin_cos()
                } else {
                    self.carrier
                };
                self.carrier = advance_carrier((s, c), self.step_trig);
                self.samples += 1;
                std::array::from_fn(|i| sinusoid(self.amplitude[i], (s, c), self.phase_trig[i]))
            }
            DisturbanceKind::Uniform => std::array::from_fn(|i| rng::symmetric(&mut self.rng, self.amplitude[i])),
            DisturbanceKind::GaussMarkov => {
                let out = self.state;
                let gain = (1.0 - self.decay * self.decay).sqrt();
                for i in 0..N {
                    self.state[i] = self.decay * self.state[i] + self.amplitude[i] * gain * normal(&mut self.rng);
                }
                out
            }
        }
    }

    /// The sinusoid's parameters and carrier, for lane kernels that advance several
    /// processes at once exactly as [`Disturbance::sample`] does; `None` for other kinds.
    pub fn sinusoid(&self) -> Option<SinusoidState<N>> {
        (self.kind == DisturbanceKind::Sinusoid).then_some(SinusoidState {
            amplitude: self.amplitude,
            frequency: self.frequency,
            phase_trig: self.phase_trig,
            step_trig: self.step_trig,
            carrier: self.carrier,
            samples: self.samples,
        })
    }

    /// Stores a sinusoid's carrier and sample count advanced by a lane kernel.
    pub fn set_sinusoid_carrier(&mut self, carrier: (f64, f64), samples: u64) {
        (self.carrier, self.samples) = (carrier, samples);
    }

    /// The process kind.
    pub fn kind(&self) -> DisturbanceKind {
        self.kind
    }

    /// The per-channel size actually drawn for this episode.
    pub fn amplitude(&self) -> [f64; N] {
        self.amplitude
    }
}

/// `amplitude * sin(w t + phi)` from the carrier (sin, cos of w t) and (sin, cos) of
/// the phase phi: sin(w t) cos(phi) + cos(w t) sin(phi).
#[inline(always)]
pub fn sinusoid<R: Real>(amplitude: R, carrier: (R, R), phase: (R, R)) -> R {
    let ((s, c), (sp, cp)) = (carrier, phase);
    amplitude * (s * cp + c * sp)
}

/// The carrier (sin, cos of w t) one physics step on: rotated by (sin, cos of w dt).
#[inline(always)]
pub fn advance_carrier<R: Real>(carrier: (R, R), step: (R, R)) -> (R, R) {
    let ((s, c), (sh, ch)) = (carrier, step);
    (s * ch + c * sh, c * ch - s * sh)
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Stream;

    fn params<const N: usize>(kind: DisturbanceKind, amplitude: [f64; N]) -> DisturbanceParams<N> {
        DisturbanceParams {
            kind,
            amplitude,
            frequency: 0.5,
            phase: [0.0; N],
            time_constant: 5.0,
        }
    }

    #[test]
    fn a_constant_process_gives_its_value_exactly_at_every_step() {
        let value = [3.25, -0.1, 1e-7];
        let mut d = Disturbance::constant(value, 1e-3, rng::stream(0, Stream::Disturbance));
        // Past the carrier's exact re-evaluation at 1024 steps, too.
        for k in 0..3000 {
            assert_eq!(d.sample(k as f64 * 1e-3), value, "step {k}");
        }
    }

    #[test]
    fn sinusoid_follows_the_direct_formula() {
        let p = DisturbanceParams {
            phase: [0.3, -1.0, 2.0],
            ..params(DisturbanceKind::Sinusoid, [1.0, 5.0, 1.0])
        };
        let mut d = Disturbance::new(&p, rng::stream(0, Stream::Disturbance), 1e-3);
        // The rotated carrier stays within rounding of the direct formula over 30 s.
        for k in 0..30_000 {
            let t = k as f64 * 1e-3;
            for (i, fi) in d.sample(t).iter().enumerate() {
                let exact = p.amplitude[i] * (0.5 * t + p.phase[i]).sin();
                assert!((fi - exact).abs() < 1e-12 * p.amplitude[i], "step {k}: {fi} vs {exact}");
            }
        }
    }

    #[test]
    fn uniform_is_bounded_and_seeded_for_any_channel_count() {
        let p = params(DisturbanceKind::Uniform, [3.0; 5]);
        let mut a = Disturbance::new(&p, rng::stream(42, Stream::Disturbance), 1e-3);
        let mut b = Disturbance::new(&p, rng::stream(42, Stream::Disturbance), 1e-3);
        for k in 0..2_000 {
            let x = a.sample(k as f64 * 1e-3);
            assert_eq!(x, b.sample(k as f64 * 1e-3));
            assert!(x.iter().all(|v| v.abs() <= 3.0));
        }
        let text = serde_json::to_string(&a).unwrap();
        let mut c: Disturbance<5> = serde_json::from_str(&text).unwrap();
        assert_eq!(c.sample(2.0), a.sample(2.0));
    }
}
