//! Actuator dynamics: each channel's output y follows its command u through a
//! first-order lag, y' = (u - y) / T, optionally with its rate |y'| limited, ahead of
//! the saturation and the dead zone. Written once for any vehicle and for lanes
//! ([`lag_step`] is generic over [`Real`]).
//!
//! The command is held over each physics step (zero-order hold), so the lag is
//! advanced exactly over a step h: y <- y + (1 - exp(-h/T)) (u - y); the rate limit
//! then clips that change to +-rate h. The output starts at rest (0) each episode.

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};
use crate::sim::real::Real;

/// The actuators' response on `N` channels (the REMUS's generalized forces [X, Z, M],
/// the ROV's thruster commands).
///
/// Every key is required in JSON: a configuration is always merged into its preset's
/// complete form first (serde's `default` does not take const generics).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorDynamicsConfig<const N: usize> {
    /// Apply the lag (and the rate limit, when `rate_limited`). Default false: the
    /// actuators respond instantly, as in the papers (every `-v0` and `-v1` env).
    pub enabled: bool,
    /// First-order time constant T of each channel [s], finite and > 0. Default: each
    /// vehicle's (ARCHITECTURE.md, "Actuator dynamics").
    #[serde(with = "crate::serde_array")]
    pub time_constant: [f64; N],
    /// Limit each channel's rate of change to `rate_limit`. Default false.
    pub rate_limited: bool,
    /// Largest rate of change of each channel [its unit per s], finite and > 0.
    #[serde(with = "crate::serde_array")]
    pub rate_limit: [f64; N],
}

impl<const N: usize> ActuatorDynamicsConfig<N> {
    /// Disabled, with these time constants and rate limits for when it is enabled.
    pub fn off(time_constant: [f64; N], rate_limit: [f64; N]) -> Self {
        Self {
            enabled: false,
            time_constant,
            rate_limited: false,
            rate_limit,
        }
    }

    /// Rejects non-finite or non-positive time constants and rate limits (whether or
    /// not enabled, so a config is valid or not whatever its switches).
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        for (key, values) in [("time_constant", &self.time_constant), ("rate_limit", &self.rate_limit)] {
            for (i, &v) in values.iter().enumerate() {
                if !(v.is_finite() && v > 0.0) {
                    return Err(CoreError::config(
                        format!("{prefix}{key}[{i}]"),
                        format!("must be finite and > 0, got {v}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The process of one episode with physics step `dt` [s]; `None` when disabled.
    pub fn process(&self, dt: f64) -> Option<ActuatorLag<N>> {
        self.enabled.then(|| ActuatorLag {
            gain: self.time_constant.map(|t| -(-dt / t).exp_m1()),
            max_step: if self.rate_limited {
                self.rate_limit.map(|r| r * dt)
            } else {
                // The largest finite value, not infinity: JSON (a saved state) has no infinity.
                [f64::MAX; N]
            },
            output: [0.0; N],
        })
    }
}

/// One episode's actuator lag: its constants per physics step and its output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActuatorLag<const N: usize> {
    /// 1 - exp(-dt / T) per channel.
    #[serde(with = "crate::serde_array")]
    pub gain: [f64; N],
    /// The largest change per physics step (rate limit times dt; f64::MAX without one).
    #[serde(with = "crate::serde_array")]
    pub max_step: [f64; N],
    /// The output y, what the saturation and the dead zone receive.
    #[serde(with = "crate::serde_array")]
    pub output: [f64; N],
}

impl<const N: usize> ActuatorLag<N> {
    /// The fields that change as the lag runs (paths in its JSON form).
    pub const EVOLVING: &'static [&'static str] = &["output"];

    /// Advances one physics step under command `u` and returns the new output.
    #[inline]
    pub fn step(&mut self, u: &[f64; N]) -> [f64; N] {
        for (((y, &u), &gain), &max_step) in self.output.iter_mut().zip(u).zip(&self.gain).zip(&self.max_step) {
            *y = lag_step(*y, u, gain, max_step);
        }
        self.output
    }
}

/// One channel's output after a physics step under command `u`: the exact lag step
/// `y + gain (u - y)`, its change clipped to +-`max_step` (select form: no panic).
#[inline(always)]
pub fn lag_step<R: Real>(y: R, u: R, gain: R, max_step: R) -> R {
    y + ((u - y) * gain).clamp(-max_step, max_step)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lag(t: f64, rate: Option<f64>, dt: f64) -> ActuatorLag<1> {
        let cfg = ActuatorDynamicsConfig {
            enabled: true,
            time_constant: [t],
            rate_limited: rate.is_some(),
            rate_limit: [rate.unwrap_or(1.0)],
        };
        cfg.process(dt).unwrap()
    }

    #[test]
    fn the_step_response_is_the_continuous_lag_at_every_sample() {
        let (t, dt) = (0.3, 1e-3);
        let mut l = lag(t, None, dt);
        for k in 1..=3000 {
            let y = l.step(&[2.0])[0];
            let exact = 2.0 * (1.0 - (-(k as f64) * dt / t).exp());
            assert!((y - exact).abs() < 1e-12, "step {k}: {y} against {exact}");
        }
    }

    #[test]
    fn the_rate_limit_caps_the_slope_then_the_lag_takes_over() {
        let (t, dt, rate) = (0.05, 1e-3, 10.0);
        let mut l = lag(t, Some(rate), dt);
        // Far from the target the lag would move 100 / 50 per step: the limit, 10 per s, holds.
        for k in 1..=100 {
            let y = l.step(&[100.0])[0];
            assert!((y - rate * dt * k as f64).abs() < 1e-12, "step {k}: {y}");
        }
        // Near a target within reach, the lag's own step is the smaller one.
        let mut near = lag(t, Some(rate), dt);
        let y = near.step(&[0.1])[0];
        assert_eq!(y, 0.1 * -(-dt / t).exp_m1());
    }

    #[test]
    fn disabled_is_no_process_and_bad_constants_name_their_key() {
        let off = ActuatorDynamicsConfig::off([1.0; 3], [5.0; 3]);
        assert!(off.process(1e-3).is_none());
        let mut bad = off;
        bad.time_constant[2] = 0.0;
        let err = bad.validate("actuator_dynamics.").unwrap_err().to_string();
        assert!(err.contains("actuator_dynamics.time_constant[2]"), "{err}");
        let mut bad = off;
        bad.rate_limit[0] = f64::NAN;
        let err = bad.validate("actuator_dynamics.").unwrap_err().to_string();
        assert!(err.contains("actuator_dynamics.rate_limit[0]"), "{err}");
    }
}
