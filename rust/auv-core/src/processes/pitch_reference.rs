//! A sinusoidal pitch reference theta_d(t) = offset + A sin(2 pi t / T + phase), with
//! its analytic rate, drawn per episode when randomized.

use std::f64::consts::TAU;

use crate::rng::{self, Stream};

/// One episode's pitch reference.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PitchReference {
    /// Mean pitch [rad].
    pub offset: f64,
    /// Amplitude [rad].
    pub amplitude: f64,
    /// Angular frequency 2 pi / T [rad/s].
    pub omega: f64,
    /// Phase [rad].
    pub phase: f64,
}

impl PitchReference {
    /// `amplitude` and a zero phase, or (randomized) U(0, amplitude) and U(0, 2 pi)
    /// from the episode's Reference stream.
    pub fn new(offset: f64, amplitude: f64, period: f64, randomize: bool, seed: u64) -> Self {
        let (amplitude, phase) = if randomize {
            let mut r = rng::stream(seed, Stream::Reference);
            (rng::uniform(&mut r, 0.0, amplitude), rng::uniform(&mut r, 0.0, TAU))
        } else {
            (amplitude, 0.0)
        };
        Self {
            offset,
            amplitude,
            omega: TAU / period,
            phase,
        }
    }

    /// (theta_d [rad], theta_d' [rad/s]) at time `t` [s].
    pub fn at(&self, t: f64) -> (f64, f64) {
        let (sin, cos) = (self.omega * t + self.phase).sin_cos();
        (self.offset + self.amplitude * sin, self.amplitude * self.omega * cos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_is_the_derivative() {
        let r = PitchReference::new(0.1, 0.2, 10.0, true, 3);
        let h = 1e-6;
        let (a, rate) = r.at(1.0);
        let (b, _) = r.at(1.0 + h);
        assert!(((b - a) / h - rate).abs() < 1e-6);
        assert!(r.amplitude <= 0.2 && r.amplitude >= 0.0);
    }
}
