//! Sensing: what the controllers and the agents see instead of the state. Each of `N`
//! channels (a state component) is sampled at its sensor's rate and held between
//! samples, after a transport delay, with a slowly drifting bias and white noise; a
//! first-order low-pass filter, the same for every controller, then smooths it (the
//! estimate). Written once for any vehicle.
//!
//! Channel i, sampled at physics step k (every `round(sample_period_i / dt)` steps, 1 at
//! least, starting at k = 0):
//!   b_i <- b_i + bias_drift_i sqrt(P_i) n1            (a random walk, from the second
//!                                                       sample; P_i the sample period)
//!   y_i = x_i(k - d_i) + b_i + noise_std_i n2          (d_i = round(delay_i / dt) steps)
//! with n1, n2 independent standard normals, drawn in that order for each due channel
//! in channel order. Before t = 0 the state is taken to have been the initial state.
//! Every physics step the estimate follows the held y through
//!   e_i <- e_i + (1 - exp(-dt / T_i)) (y_i - e_i)      (e_i = y_i when T_i = 0)
//! and starts at the first sample. The initial bias is b_i ~ N(0, bias_std_i^2).

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};
use crate::rng::{self, Stream};
use crate::sim::restore::state_error;

/// The longest transport delay [s]: the delay line holds `delay / dt` states per episode.
pub const MAX_DELAY: f64 = 1.0;
/// The longest sample period and filter time constant [s].
pub const MAX_PERIOD: f64 = 60.0;

/// The sensors on `N` state channels (the REMUS's [x, z, theta, u, w, q], the ROV's
/// [x, y, z, psi, u, v, w, r]).
///
/// Every key is required in JSON: a configuration is always merged into its preset's
/// complete form first (serde's `default` does not take const generics).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensingConfig<const N: usize> {
    /// Controllers and agents see the estimate instead of the state. Default false:
    /// every state is measured exactly and at once, as in the papers (every `-v0` and
    /// `-v1` env). The info always reports the true state.
    pub enabled: bool,
    /// Standard deviation of each channel's white noise [its unit], >= 0.
    #[serde(with = "crate::serde_array")]
    pub noise_std: [f64; N],
    /// Standard deviation of each channel's initial bias [its unit], >= 0.
    #[serde(with = "crate::serde_array")]
    pub bias_std: [f64; N],
    /// Random-walk intensity of each bias [its unit per sqrt(s)], >= 0.
    #[serde(with = "crate::serde_array")]
    pub bias_drift: [f64; N],
    /// Transport delay of each channel [s], in [0, 1]; rounded to physics steps.
    #[serde(with = "crate::serde_array")]
    pub delay: [f64; N],
    /// Sample period of each sensor [s], in [0, 60]; rounded to physics steps (at
    /// least one: 0 samples at every physics step).
    #[serde(with = "crate::serde_array")]
    pub sample_period: [f64; N],
    /// Time constant of each channel's estimator, a first-order low-pass filter [s],
    /// in [0, 60]; 0 passes the held measurement through.
    #[serde(with = "crate::serde_array")]
    pub filter_time_constant: [f64; N],
}

impl<const N: usize> SensingConfig<N> {
    /// Rejects values out of their documented ranges (whether or not enabled, so a
    /// config is valid or not whatever its switch).
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        let fields: [(&str, &[f64; N], f64); 6] = [
            ("noise_std", &self.noise_std, f64::MAX),
            ("bias_std", &self.bias_std, f64::MAX),
            ("bias_drift", &self.bias_drift, f64::MAX),
            ("delay", &self.delay, MAX_DELAY),
            ("sample_period", &self.sample_period, MAX_PERIOD),
            ("filter_time_constant", &self.filter_time_constant, MAX_PERIOD),
        ];
        for (key, values, max) in fields {
            for (i, &v) in values.iter().enumerate() {
                if !(v.is_finite() && (0.0..=max).contains(&v)) {
                    let range = if max == f64::MAX {
                        "finite and >= 0".to_string()
                    } else {
                        format!("in [0, {max}]")
                    };
                    return Err(CoreError::config(
                        format!("{prefix}{key}[{i}]"),
                        format!("must be {range}, got {v}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The sensors of episode `seed` (its own stream) with physics step `dt` [s],
    /// having sampled `initial` (the state at t = 0); `None` when disabled.
    pub fn process(&self, seed: u64, dt: f64, initial: &[f64; N]) -> Option<Sensors<N>> {
        if !self.enabled {
            return None;
        }
        let steps = |s: f64| (s / dt).round();
        let delay_steps = self.delay.map(|d| steps(d) as u64);
        let period_steps = self.sample_period.map(|p| steps(p).max(1.0) as u64);
        let slots = delay_steps.iter().max().map_or(1, |&d| d as usize + 1);
        let mut rng = rng::stream(seed, Stream::Sensing);
        let bias = self.bias_std.map(|s| s * normal(&mut rng));
        let mut sensors = Sensors {
            noise_std: self.noise_std,
            drift_step: std::array::from_fn(|i| self.bias_drift[i] * (period_steps[i] as f64 * dt).sqrt()),
            delay_steps,
            period_steps,
            filter_gain: self
                .filter_time_constant
                .map(|t| if t > 0.0 { -(-dt / t).exp_m1() } else { 1.0 }),
            bias,
            history: initial.repeat(slots),
            samples: 0,
            held: [0.0; N],
            estimate: [0.0; N],
            rng,
        };
        sensors.sample(initial);
        sensors.estimate = sensors.held;
        Some(sensors)
    }
}

/// One episode's sensors: their constants per physics step and their state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sensors<const N: usize> {
    #[serde(with = "crate::serde_array")]
    noise_std: [f64; N],
    /// bias_drift sqrt(sample period): the bias's standard step per sample.
    #[serde(with = "crate::serde_array")]
    drift_step: [f64; N],
    #[serde(with = "crate::serde_array")]
    delay_steps: [u64; N],
    #[serde(with = "crate::serde_array")]
    period_steps: [u64; N],
    /// 1 - exp(-dt / T) per channel (1 without a filter).
    #[serde(with = "crate::serde_array")]
    filter_gain: [f64; N],
    #[serde(with = "crate::serde_array")]
    bias: [f64; N],
    /// The delay line: the last `slots` states, N values each, state k at slot k % slots.
    history: Vec<f64>,
    /// States sampled so far (the physics step of the next sample).
    samples: u64,
    /// The latest measurement of each channel.
    #[serde(with = "crate::serde_array")]
    held: [f64; N],
    /// The filtered measurement: what controllers and agents see.
    #[serde(with = "crate::serde_array")]
    estimate: [f64; N],
    rng: ChaCha8Rng,
}

impl<const N: usize> Sensors<N> {
    /// These sensors as a causal planner models them: the same delay line, rates,
    /// filters and bias (what they deliver next is mostly known now), but no noise and no
    /// bias drift to come, the expectation of draws it cannot foresee.
    pub fn without_future_noise(&self) -> Self {
        Self {
            noise_std: [0.0; N],
            drift_step: [0.0; N],
            ..self.clone()
        }
    }

    /// The fields that change as the sensors run (paths in their JSON form).
    pub const EVOLVING: &'static [&'static str] = &["bias", "history", "samples", "held", "estimate", "rng/word_pos"];

    /// Takes in the state `x` of the next physics step (the one after the last sampled)
    /// and updates the estimate: once per physics step, in order.
    #[inline]
    pub fn sample(&mut self, x: &[f64; N]) {
        let k = self.samples;
        let slots = (self.history.len() / N.max(1)).max(1) as u64;
        let at = |j: u64| (j % slots) as usize * N;
        let newest = at(k);
        self.history[newest..newest + N].copy_from_slice(x);
        for i in 0..N {
            if k.is_multiple_of(self.period_steps[i].max(1)) {
                if k > 0 {
                    self.bias[i] += self.drift_step[i] * normal(&mut self.rng);
                }
                let noise = self.noise_std[i] * normal(&mut self.rng);
                // Before t = 0 the delay line holds the initial state (slot 0 until overwritten).
                let delayed = self.history[at(k.saturating_sub(self.delay_steps[i])) + i];
                self.held[i] = delayed + self.bias[i] + noise;
            }
            // Without a filter the estimate is the measurement exactly (e + (y - e) may round).
            let g = self.filter_gain[i];
            self.estimate[i] = if g == 1.0 {
                self.held[i]
            } else {
                self.estimate[i] + g * (self.held[i] - self.estimate[i])
            };
        }
        self.samples = k + 1;
    }

    /// What controllers and agents see.
    #[inline]
    pub fn estimate(&self) -> &[f64; N] {
        &self.estimate
    }

    /// The invariants of restored sensors (`field` is their path): one sample per
    /// physics step and the one at t = 0 (`physics_steps + 1` in all).
    pub fn check_restored(&self, physics_steps: u64, field: &str) -> CoreResult<()> {
        if self.samples != physics_steps.saturating_add(1) {
            return Err(state_error(
                format!("{field}.samples"),
                format!(
                    "is {}, but the plant took {physics_steps} physics steps (so {} samples)",
                    self.samples,
                    physics_steps.saturating_add(1)
                ),
            ));
        }
        Ok(())
    }
}

/// What a controller or an agent sees of `state`: the estimate of `sensors`, or the
/// state itself without sensors.
#[inline]
pub fn seen<'a, const N: usize>(sensors: Option<&'a Sensors<N>>, state: &'a [f64; N]) -> &'a [f64; N] {
    sensors.map_or(state, Sensors::estimate)
}

/// [`Sensors::check_restored`] of a loop's sensors, if it has any.
pub fn check_restored<const N: usize>(sensors: Option<&Sensors<N>>, physics_steps: u64, field: &str) -> CoreResult<()> {
    sensors.map_or(Ok(()), |s| s.check_restored(physics_steps, field))
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(noise: f64, bias: f64, drift: f64, delay: f64, period: f64, filter: f64) -> SensingConfig<1> {
        SensingConfig {
            enabled: true,
            noise_std: [noise],
            bias_std: [bias],
            bias_drift: [drift],
            delay: [delay],
            sample_period: [period],
            filter_time_constant: [filter],
        }
    }

    fn run(cfg: &SensingConfig<1>, seed: u64, signal: impl Fn(u64) -> f64, steps: u64, dt: f64) -> Vec<f64> {
        let mut s = cfg.process(seed, dt, &[signal(0)]).unwrap();
        let mut out = vec![s.estimate()[0]];
        for k in 1..steps {
            s.sample(&[signal(k)]);
            out.push(s.estimate()[0]);
        }
        out
    }

    #[test]
    fn the_delay_shifts_the_signal_by_exactly_its_steps() {
        let dt = 0.01;
        let ramp = |k: u64| (k as f64 * 0.37).sin() + k as f64;
        let y = run(&config(0.0, 0.0, 0.0, 0.25, 0.0, 0.0), 1, ramp, 200, dt);
        for (k, &v) in y.iter().enumerate() {
            let expected = ramp((k as u64).saturating_sub(25));
            assert_eq!(v, expected, "step {k}");
        }
    }

    #[test]
    fn sample_and_hold_updates_at_the_sensor_rate_only() {
        let dt = 0.001;
        let y = run(&config(0.0, 0.0, 0.0, 0.0, 0.1, 0.0), 1, |k| k as f64, 1000, dt);
        for (k, &v) in y.iter().enumerate() {
            assert_eq!(v, (k - k % 100) as f64, "step {k}");
        }
    }

    #[test]
    fn the_noise_has_its_mean_and_variance_over_a_long_run() {
        let (n, std) = (200_000, 0.3);
        let y = run(&config(std, 0.0, 0.0, 0.0, 0.0, 0.0), 7, |_| 2.0, n, 0.01);
        let mean = y.iter().sum::<f64>() / n as f64;
        let var = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // Standard errors: std / sqrt(n) = 6.7e-4 on the mean, var sqrt(2 / n) = 2.8e-4 on the variance.
        assert!((mean - 2.0).abs() < 4.0 * std / (n as f64).sqrt(), "mean {mean}");
        assert!(
            (var - std * std).abs() < 4.0 * std * std * (2.0 / n as f64).sqrt(),
            "variance {var}"
        );
    }

    #[test]
    fn the_bias_is_a_random_walk_of_the_configured_intensity() {
        // Over many episodes, the bias after time t has variance bias_std^2 + drift^2 t.
        let (dt, period, drift, bias_std) = (0.01, 0.1, 0.05, 0.2);
        let steps = 1001; // 10 s: samples at 0, 0.1, ..., 10 s, the bias stepping at 100 of them
        let finals: Vec<f64> = (0..4000)
            .map(|seed| {
                *run(
                    &config(0.0, bias_std, drift, 0.0, period, 0.0),
                    seed,
                    |_| 0.0,
                    steps,
                    dt,
                )
                .last()
                .unwrap()
            })
            .collect();
        let n = finals.len() as f64;
        let var = finals.iter().map(|v| v * v).sum::<f64>() / n;
        let expected = bias_std * bias_std + drift * drift * 10.0;
        assert!(
            (var - expected).abs() < 4.0 * expected * (2.0 / n).sqrt(),
            "{var} against {expected}"
        );
    }

    #[test]
    fn the_filter_is_the_continuous_low_pass_at_every_sample() {
        let (dt, t) = (0.001, 0.2);
        let y = run(
            &config(0.0, 0.0, 0.0, 0.0, 0.0, t),
            1,
            |k| if k == 0 { 0.0 } else { 1.0 },
            2000,
            dt,
        );
        for (k, &v) in y.iter().enumerate() {
            let exact = 1.0 - (-(k as f64) * dt / t).exp();
            assert!((v - exact).abs() < 1e-12, "step {k}: {v} against {exact}");
        }
    }

    #[test]
    fn same_seed_same_measurements_and_another_seed_others() {
        let cfg = config(0.1, 0.1, 0.1, 0.05, 0.02, 0.1);
        let a = run(&cfg, 3, |k| k as f64 * 0.01, 500, 0.01);
        assert_eq!(a, run(&cfg, 3, |k| k as f64 * 0.01, 500, 0.01));
        assert_ne!(a, run(&cfg, 4, |k| k as f64 * 0.01, 500, 0.01));
    }

    #[test]
    fn disabled_is_no_process_and_bad_values_name_their_key() {
        let mut off = config(0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        off.enabled = false;
        assert!(off.process(0, 0.01, &[0.0]).is_none());
        for (key, mutate) in [
            (
                "noise_std[0]",
                (|c: &mut SensingConfig<1>| c.noise_std[0] = -1.0) as fn(&mut SensingConfig<1>),
            ),
            ("delay[0]", |c| c.delay[0] = 1.5),
            ("sample_period[0]", |c| c.sample_period[0] = f64::NAN),
            ("filter_time_constant[0]", |c| c.filter_time_constant[0] = f64::INFINITY),
        ] {
            let mut bad = off;
            mutate(&mut bad);
            let err = bad.validate("sensing.").unwrap_err().to_string();
            assert!(err.contains(&format!("sensing.{key}")), "{err}");
        }
    }

    #[test]
    fn a_restored_sample_count_must_match_the_plant() {
        let s = config(0.1, 0.0, 0.0, 0.0, 0.0, 0.0).process(0, 0.01, &[0.0]).unwrap();
        assert!(s.check_restored(0, "x").is_ok());
        let err = s.check_restored(5, "x").unwrap_err().to_string();
        assert!(err.contains("x.samples"), "{err}");
    }
}
