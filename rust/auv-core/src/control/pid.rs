//! A PID per channel with a filtered derivative and conditional integration:
//! `a_i = kp_i e_i + ki_i integral(e_i) + kv_i d_i`, where d_i is the error's
//! difference quotient through a first-order filter of time constant
//! `derivative_filter` (0: the raw quotient), and the integral holds still on a
//! channel flagged frozen (its actuator saturated: anti-windup). The vehicles map the
//! correction a to forces through their nominal inertia (`vehicles/*/control`).

// Channel indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use serde::{Deserialize, Serialize};

/// One episode's PID state over `N` channels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PidLaw<const N: usize> {
    #[serde(with = "crate::serde_array")]
    ki: [f64; N],
    derivative_filter: f64,
    /// integral(e) per channel.
    #[serde(with = "crate::serde_array")]
    integral: [f64; N],
    /// The filtered derivative of e per channel.
    #[serde(with = "crate::serde_array")]
    derivative: [f64; N],
    /// e at the previous update (meaningful once `started`).
    #[serde(with = "crate::serde_array")]
    last_error: [f64; N],
    started: bool,
}

impl<const N: usize> PidLaw<N> {
    /// The paths of the fields that change during an episode (in a saved state, under
    /// the controller's `pid`).
    pub const EVOLVING: [&'static str; 4] = ["pid/integral", "pid/derivative", "pid/last_error", "pid/started"];

    /// A PID at rest with integral gains `ki` and the derivative's filter time constant [s].
    pub fn new(ki: [f64; N], derivative_filter: f64) -> Self {
        Self {
            ki,
            derivative_filter,
            integral: [0.0; N],
            derivative: [0.0; N],
            last_error: [0.0; N],
            started: false,
        }
    }

    /// Back at rest (episode start).
    pub fn reset(&mut self) {
        *self = Self::new(self.ki, self.derivative_filter);
    }

    /// The correction for the error `e` with gains `kp`, `kv`, one period `dt` after
    /// the previous update; advances the integral (except on `frozen` channels) and the
    /// derivative's filter. The first update of an episode has no derivative yet.
    pub fn correction(&mut self, e: [f64; N], (kp, kv): ([f64; N], [f64; N]), dt: f64, frozen: [bool; N]) -> [f64; N] {
        let alpha = dt / (self.derivative_filter + dt);
        if self.started {
            for i in 0..N {
                let raw = (e[i] - self.last_error[i]) / dt;
                self.derivative[i] += alpha * (raw - self.derivative[i]);
            }
        }
        (self.last_error, self.started) = (e, true);
        let a = std::array::from_fn(|i| kp[i] * e[i] + self.ki[i] * self.integral[i] + kv[i] * self.derivative[i]);
        for i in 0..N {
            if !frozen[i] {
                self.integral[i] += e[i] * dt;
            }
        }
        a
    }

    /// integral(e) per channel.
    pub fn integral(&self) -> [f64; N] {
        self.integral
    }

    /// The filtered derivative per channel.
    pub fn derivative(&self) -> [f64; N] {
        self.derivative
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_terms_and_conditional_integration() {
        let mut pid = PidLaw::new([1.0, 2.0], 0.0);
        let gains = ([10.0, 20.0], [1.0, 1.0]);
        // First update: P only (no integral yet, no previous error).
        assert_eq!(pid.correction([1.0, 2.0], gains, 0.1, [false; 2]), [10.0, 40.0]);
        // The error halves: P of the new error, I of the first, D = (e - e_prev) / dt.
        let a = pid.correction([0.5, 1.0], gains, 0.1, [false, true]);
        let expected = [10.0 * 0.5 + 1.0 * 0.1 - 5.0, 20.0 * 1.0 + 2.0 * 0.2 - 10.0];
        for i in 0..2 {
            assert!((a[i] - expected[i]).abs() < 1e-12, "{a:?} vs {expected:?}");
        }
        // The second channel's integral held still while frozen.
        let integral = pid.integral();
        assert!((integral[0] - 0.15).abs() < 1e-15 && (integral[1] - 0.2).abs() < 1e-15);
    }

    #[test]
    fn the_derivative_filter_is_first_order_with_its_time_constant() {
        let (dt, mut pid) = (0.01, PidLaw::new([0.0], 1.0));
        // An error ramping at 1 /s: d approaches 1 as 1 - exp(-t / T).
        for k in 0..=100 {
            pid.correction([k as f64 * dt], ([0.0], [1.0]), dt, [false]);
        }
        let alpha: f64 = dt / (1.0 + dt);
        let expected = 1.0 - (1.0 - alpha).powi(100);
        assert!((pid.derivative()[0] - expected).abs() < 1e-9, "{:?}", pid.derivative());
        assert!((expected - (1.0 - (-1.0f64).exp())).abs() < 0.01);
        pid.reset();
        assert_eq!(pid, PidLaw::new([0.0], 1.0));
    }
}
