//! Depth references z_d(t) with analytic first and second derivatives, so
//! controllers never differentiate numerically.

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};
use crate::rng::{self, Stream};

/// Shape of the depth reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceProfile {
    /// z_d = depth.
    Constant,
    /// Piecewise-constant targets, a new one every `step_interval`, each reached
    /// by a quintic rest-to-rest blend lasting `blend_time`.
    Steps,
    /// z_d = depth + amplitude * sin(2 pi t / period).
    Sine,
}

/// Depth reference parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceConfig {
    /// Profile shape.
    pub profile: ReferenceProfile,
    /// Base depth [m] (NED, positive down). Paper A: z_d = 0.
    pub depth: f64,
    /// `steps`: targets are depth + U(-step_range, step_range) [m], >= 0; the first segment sits at `depth`.
    pub step_range: f64,
    /// `steps`: time between target changes [s], > 0.
    pub step_interval: f64,
    /// `steps`: duration of each quintic blend [s], in (0, step_interval].
    pub blend_time: f64,
    /// `sine`: amplitude [m], >= 0.
    pub amplitude: f64,
    /// `sine`: period [s], > 0.
    pub period: f64,
    /// Desired surge speed u_d [m/s]; the along-track reference is x_d = u_d t (A.4).
    pub surge_speed: f64,
    /// `steps`: explicit targets [m] for segments 0, 1, ... (the last one holds); when
    /// empty they are drawn (segment 0 at `depth`). Benchmark cases use this.
    pub targets: Vec<f64>,
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        Self {
            profile: ReferenceProfile::Steps,
            depth: 0.0,
            step_range: 2.0,
            step_interval: 5.0,
            blend_time: 2.0,
            amplitude: 1.0,
            period: 10.0,
            surge_speed: 2.0,
            targets: Vec::new(),
        }
    }
}

impl ReferenceConfig {
    /// Rejects non-finite and out-of-range values.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        let finite = [("depth", self.depth), ("surge_speed", self.surge_speed)];
        for (name, v) in finite {
            if !v.is_finite() {
                return Err(CoreError::config(
                    format!("{prefix}{name}"),
                    format!("must be finite, got {v}"),
                ));
            }
        }
        for (name, v) in [("step_range", self.step_range), ("amplitude", self.amplitude)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(CoreError::config(
                    format!("{prefix}{name}"),
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        for (name, v) in [
            ("step_interval", self.step_interval),
            ("period", self.period),
            ("blend_time", self.blend_time),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(CoreError::config(
                    format!("{prefix}{name}"),
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        if self.targets.len() > 10_000 {
            return Err(CoreError::config(format!("{prefix}targets"), "at most 10000 targets"));
        }
        if let Some(i) = self.targets.iter().position(|t| !t.is_finite()) {
            return Err(CoreError::config(format!("{prefix}targets[{i}]"), "must be finite"));
        }
        if self.blend_time > self.step_interval {
            return Err(CoreError::config(
                format!("{prefix}blend_time"),
                format!(
                    "must not exceed step_interval ({}), got {}",
                    self.step_interval, self.blend_time
                ),
            ));
        }
        Ok(())
    }
}

/// Reference value and derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RefPoint {
    /// z_d [m].
    pub z: f64,
    /// dz_d/dt [m/s].
    pub z_dot: f64,
    /// d2z_d/dt2 [m/s^2].
    pub z_ddot: f64,
}

/// One episode's reference, with its step targets drawn at construction.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct DepthReference {
    cfg: ReferenceConfig,
    targets: Vec<f64>,
}

impl DepthReference {
    /// The reference of the episode with seed `seed`, covering `horizon` seconds
    /// (later times hold the last target).
    pub fn new(cfg: &ReferenceConfig, seed: u64, horizon: f64) -> Self {
        let mut targets = vec![cfg.depth];
        if cfg.profile == ReferenceProfile::Steps && !cfg.targets.is_empty() {
            targets = cfg.targets.clone();
        } else if cfg.profile == ReferenceProfile::Steps {
            let mut r = rng::stream(seed, Stream::Reference);
            let segments = (horizon / cfg.step_interval).ceil().clamp(0.0, 1e5) as usize + 1;
            targets.extend((0..segments).map(|_| cfg.depth + rng::symmetric(&mut r, cfg.step_range)));
        }
        Self {
            cfg: cfg.clone(),
            targets,
        }
    }

    /// z_d and its derivatives at time `t` [s].
    pub fn at(&self, t: f64) -> RefPoint {
        let c = &self.cfg;
        match c.profile {
            ReferenceProfile::Constant => RefPoint {
                z: c.depth,
                z_dot: 0.0,
                z_ddot: 0.0,
            },
            ReferenceProfile::Sine => {
                let w = std::f64::consts::TAU / c.period;
                let (s, co) = (w * t).sin_cos();
                RefPoint {
                    z: c.depth + c.amplitude * s,
                    z_dot: c.amplitude * w * co,
                    z_ddot: -c.amplitude * w * w * s,
                }
            }
            ReferenceProfile::Steps => {
                let last = self.targets.len() - 1;
                let k = ((t.max(0.0) / c.step_interval).floor() as usize).min(last);
                if k == 0 {
                    return RefPoint {
                        z: self.targets[0],
                        z_dot: 0.0,
                        z_ddot: 0.0,
                    };
                }
                let (from, to) = (self.targets[k - 1], self.targets[k]);
                let tau = ((t - k as f64 * c.step_interval) / c.blend_time).clamp(0.0, 1.0);
                let (s, ds, dds) = quintic(tau);
                let bt = c.blend_time;
                RefPoint {
                    z: from + (to - from) * s,
                    z_dot: (to - from) * ds / bt,
                    z_ddot: (to - from) * dds / (bt * bt),
                }
            }
        }
    }

    /// Along-track reference x_d(t) = u_d t and its rate.
    pub fn along_track(&self, t: f64) -> (f64, f64) {
        (self.cfg.surge_speed * t, self.cfg.surge_speed)
    }
}

/// The rest-to-rest quintic 10 s^3 - 15 s^4 + 6 s^5 and its first two derivatives.
pub fn quintic(s: f64) -> (f64, f64, f64) {
    let (s2, s3) = (s * s, s * s * s);
    (
        10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2,
        30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2,
        60.0 * s - 180.0 * s2 + 120.0 * s3,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_blend_smoothly_between_targets() {
        let cfg = ReferenceConfig::default();
        let r = DepthReference::new(&cfg, 9, 20.0);
        assert_eq!(r.at(4.9).z, cfg.depth);
        let end = r.at(5.0 + cfg.blend_time);
        assert_eq!(end.z, r.targets[1]);
        assert!(end.z_dot.abs() < 1e-12 && end.z_ddot.abs() < 1e-9);
        // Derivatives agree with finite differences mid-blend.
        let (t, h) = (5.7, 1e-6);
        let fd = (r.at(t + h).z - r.at(t - h).z) / (2.0 * h);
        assert!((fd - r.at(t).z_dot).abs() < 1e-6);
        let fdd = (r.at(t + h).z_dot - r.at(t - h).z_dot) / (2.0 * h);
        assert!((fdd - r.at(t).z_ddot).abs() < 1e-5);
        // Continuous at segment boundaries.
        assert!((r.at(10.0 - 1e-9).z - r.at(10.0).z).abs() < 1e-6);
        assert!(r.at(1e6).z.is_finite());
    }

    #[test]
    fn explicit_targets_replace_the_draws_and_the_last_one_holds() {
        let cfg = ReferenceConfig {
            targets: vec![1.0, 3.0],
            ..ReferenceConfig::default()
        };
        let r = DepthReference::new(&cfg, 9, 20.0);
        assert_eq!(r.at(1.0).z, 1.0);
        assert_eq!(r.at(8.0).z, 3.0);
        assert_eq!(r.at(19.0).z, 3.0);
    }

    #[test]
    fn sine_derivatives_are_analytic() {
        let cfg = ReferenceConfig {
            profile: ReferenceProfile::Sine,
            ..ReferenceConfig::default()
        };
        let r = DepthReference::new(&cfg, 0, 20.0);
        let (t, h) = (3.1, 1e-6);
        let fd = (r.at(t + h).z - r.at(t - h).z) / (2.0 * h);
        assert!((fd - r.at(t).z_dot).abs() < 1e-7);
    }

    #[test]
    fn blend_longer_than_interval_is_rejected() {
        let cfg = ReferenceConfig {
            blend_time: 6.0,
            ..ReferenceConfig::default()
        };
        assert!(cfg.validate("reference.").is_err());
    }
}
