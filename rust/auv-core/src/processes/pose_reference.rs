//! Pose references x_d(t) = [x, y, z, psi] with analytic first and second derivatives
//! (B.7): Case 1 regulation to a pose, Case 2 waypoints reached at t_k = k T by
//! quintic rest-to-rest blends (or steps, B-4), and their randomized versions.

use serde::{Deserialize, Serialize};

use crate::config::check_non_negative;
use crate::error::{CoreError, CoreResult};
use crate::rng::{self, Stream};

/// Most waypoints a path may hold.
pub const MAX_WAYPOINTS: usize = 1000;

/// What the reference does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RovReferenceKind {
    /// x_d = target for all t (Case 1).
    Regulation,
    /// Waypoint k reached at t = k segment_time, the last one held (Case 2).
    Waypoints,
}

/// How a waypoint segment is traversed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Blend {
    /// x_{k-1} + (x_k - x_{k-1})(10 tau^3 - 15 tau^4 + 6 tau^5), tau = (t - t_{k-1}) / T.
    Quintic,
    /// x_d = x_k from the start of segment k ([CHOICE] reading of B-4).
    Steps,
}

/// Reference parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RovReferenceConfig {
    /// Regulation or waypoints. Default regulation.
    pub kind: RovReferenceKind,
    /// Start of the path x_0 and centre of random targets [m, m, m, rad]. Default 0.
    pub origin: [f64; 4],
    /// Regulation target [m, m, m, rad]. Default Case 1: (2.5, 2, 0, pi/2).
    pub target: [f64; 4],
    /// Waypoints x_1..x_n [m, m, m, rad] (1 to 1000). Default Case 2's five.
    pub waypoints: Vec<[f64; 4]>,
    /// Segment duration T [s], > 0. Default 30.
    pub segment_time: f64,
    /// Segment shape. Default quintic.
    pub blend: Blend,
    /// Draw the target or the waypoints per episode (stream Reference). Default false.
    pub randomize: bool,
    /// Randomized regulation: target = origin + U(-r, r) per axis [m, m, m, rad], >= 0. Default (3, 3, 2, pi).
    pub target_range: [f64; 4],
    /// Randomized waypoints: how many (1 to 1000). Default 3.
    pub waypoint_count: usize,
    /// Randomized waypoints: x_k = x_{k-1} + U(-r, r) per axis [m, m, m, rad], >= 0. Default (2, 2, 1, pi/2).
    pub waypoint_step_range: [f64; 4],
}

impl Default for RovReferenceConfig {
    fn default() -> Self {
        Self {
            kind: RovReferenceKind::Regulation,
            origin: [0.0; 4],
            target: [2.5, 2.0, 0.0, std::f64::consts::FRAC_PI_2],
            waypoints: case2_waypoints(),
            segment_time: 30.0,
            blend: Blend::Quintic,
            randomize: false,
            target_range: [3.0, 3.0, 2.0, std::f64::consts::PI],
            waypoint_count: 3,
            waypoint_step_range: [2.0, 2.0, 1.0, std::f64::consts::FRAC_PI_2],
        }
    }
}

/// Case 2's waypoints x_1..x_5 (B.7).
pub fn case2_waypoints() -> Vec<[f64; 4]> {
    vec![
        [0.0, 3.0, 3.0, 0.0],
        [3.0, 3.0, 3.0, 0.0],
        [3.0, 3.0, 0.0, 0.0],
        [1.0, 3.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0],
    ]
}

impl RovReferenceConfig {
    /// Rejects non-finite values, bad ranges and empty or oversized paths.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        for (name, a) in [("origin", &self.origin), ("target", &self.target)] {
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return Err(CoreError::config(format!("{prefix}{name}[{i}]"), "must be finite"));
            }
        }
        if self.waypoints.is_empty() || self.waypoints.len() > MAX_WAYPOINTS {
            return Err(CoreError::config(
                format!("{prefix}waypoints"),
                format!("needs 1 to {MAX_WAYPOINTS} waypoints, got {}", self.waypoints.len()),
            ));
        }
        for (k, w) in self.waypoints.iter().enumerate() {
            if let Some(i) = w.iter().position(|v| !v.is_finite()) {
                return Err(CoreError::config(
                    format!("{prefix}waypoints[{k}][{i}]"),
                    "must be finite",
                ));
            }
        }
        if !(self.segment_time.is_finite() && self.segment_time > 0.0 && self.segment_time < 1e9) {
            return Err(CoreError::config(
                format!("{prefix}segment_time"),
                format!("must be finite and in (0, 1e9), got {}", self.segment_time),
            ));
        }
        check_non_negative(&format!("{prefix}target_range"), &self.target_range)?;
        check_non_negative(&format!("{prefix}waypoint_step_range"), &self.waypoint_step_range)?;
        if self.waypoint_count == 0 || self.waypoint_count > MAX_WAYPOINTS {
            return Err(CoreError::config(
                format!("{prefix}waypoint_count"),
                format!("must be 1 to {MAX_WAYPOINTS}, got {}", self.waypoint_count),
            ));
        }
        Ok(())
    }
}

/// Reference pose and derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RovRefPoint {
    /// x_d [m, m, m, rad].
    pub pose: [f64; 4],
    /// x_d' [m/s, m/s, m/s, rad/s].
    pub velocity: [f64; 4],
    /// x_d'' [m/s^2, m/s^2, m/s^2, rad/s^2].
    pub acceleration: [f64; 4],
}

/// One episode's reference, with its random draws made at construction.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RovReference {
    /// Path points x_0 (origin), x_1, ...; a regulation holds only points[1].
    points: Vec<[f64; 4]>,
    kind: RovReferenceKind,
    blend: Blend,
    segment_time: f64,
}

impl RovReference {
    /// The reference of the episode with seed `seed` (a validated config).
    pub fn new(cfg: &RovReferenceConfig, seed: u64) -> Self {
        let mut r = rng::stream(seed, Stream::Reference);
        let o = cfg.origin;
        let points = match (cfg.kind, cfg.randomize) {
            (RovReferenceKind::Regulation, false) => vec![o, cfg.target],
            (RovReferenceKind::Regulation, true) => {
                vec![
                    o,
                    std::array::from_fn(|i| o[i] + rng::symmetric(&mut r, cfg.target_range[i])),
                ]
            }
            (RovReferenceKind::Waypoints, false) => std::iter::once(o).chain(cfg.waypoints.iter().copied()).collect(),
            (RovReferenceKind::Waypoints, true) => {
                let mut pts = vec![o];
                let mut last = o;
                for _ in 0..cfg.waypoint_count {
                    last = std::array::from_fn(|i| last[i] + rng::symmetric(&mut r, cfg.waypoint_step_range[i]));
                    pts.push(last);
                }
                pts
            }
        };
        Self {
            points,
            kind: cfg.kind,
            blend: cfg.blend,
            segment_time: cfg.segment_time,
        }
    }

    /// x_d and its derivatives at time `t` [s].
    pub fn at(&self, t: f64) -> RovRefPoint {
        let hold = |pose: [f64; 4]| RovRefPoint {
            pose,
            velocity: [0.0; 4],
            acceleration: [0.0; 4],
        };
        let last = self.points.last().copied().unwrap_or([0.0; 4]);
        if self.kind == RovReferenceKind::Regulation {
            return hold(last);
        }
        let segments = self.points.len().saturating_sub(1);
        let pos = t.max(0.0) / self.segment_time;
        // Beyond the path: hold the last point (a NaN t reads as 0 through max).
        if pos.is_nan() || pos >= segments as f64 {
            return hold(last);
        }
        let k = pos.floor() as usize;
        let (Some(&from), Some(&to)) = (self.points.get(k), self.points.get(k + 1)) else {
            return hold(last);
        };
        match self.blend {
            Blend::Steps => hold(to),
            Blend::Quintic => {
                let (s, ds, dds) = quintic(pos - k as f64);
                let bt = self.segment_time;
                RovRefPoint {
                    pose: std::array::from_fn(|i| from[i] + (to[i] - from[i]) * s),
                    velocity: std::array::from_fn(|i| (to[i] - from[i]) * ds / bt),
                    acceleration: std::array::from_fn(|i| (to[i] - from[i]) * dds / (bt * bt)),
                }
            }
        }
    }

    /// The path points x_0, x_1, ... (x_0 is the origin).
    pub fn points(&self) -> &[[f64; 4]] {
        &self.points
    }
}

use crate::processes::depth_reference::quintic;

#[cfg(test)]
mod tests {
    use super::*;

    fn case2() -> RovReference {
        let cfg = RovReferenceConfig {
            kind: RovReferenceKind::Waypoints,
            ..RovReferenceConfig::default()
        };
        RovReference::new(&cfg, 0)
    }

    #[test]
    fn case2_passes_every_waypoint_at_its_time_at_rest() {
        let r = case2();
        for (k, w) in case2_waypoints().iter().enumerate() {
            let p = r.at(30.0 * (k + 1) as f64);
            assert_eq!(p.pose, *w, "waypoint {}", k + 1);
            assert!(p.velocity.iter().all(|v| v.abs() < 1e-12));
        }
        assert_eq!(r.at(0.0).pose, [0.0; 4]);
        assert_eq!(r.at(1e9).pose, [1.0, 1.0, 0.0, 0.0]);
        assert!(r.at(f64::NAN).pose.iter().all(|v| v.is_finite()));
        // Mid-segment the blend is half way.
        assert!((r.at(45.0).pose[0] - 1.5).abs() < 1e-12);
    }

    #[test]
    fn derivatives_are_analytic() {
        let r = case2();
        let (t, h) = (47.3, 1e-5);
        for i in 0..4 {
            let fd = (r.at(t + h).pose[i] - r.at(t - h).pose[i]) / (2.0 * h);
            assert!((fd - r.at(t).velocity[i]).abs() < 1e-8);
            let fdd = (r.at(t + h).velocity[i] - r.at(t - h).velocity[i]) / (2.0 * h);
            assert!((fdd - r.at(t).acceleration[i]).abs() < 1e-8);
        }
    }

    #[test]
    fn steps_jump_to_the_segment_target() {
        let cfg = RovReferenceConfig {
            kind: RovReferenceKind::Waypoints,
            blend: Blend::Steps,
            ..RovReferenceConfig::default()
        };
        let r = RovReference::new(&cfg, 0);
        assert_eq!(r.at(0.0).pose, [0.0, 3.0, 3.0, 0.0]);
        assert_eq!(r.at(59.9).pose, [3.0, 3.0, 3.0, 0.0]);
        assert_eq!(r.at(60.0).pose, [3.0, 3.0, 0.0, 0.0]);
    }

    #[test]
    fn randomized_targets_are_seeded_and_in_range() {
        let cfg = RovReferenceConfig {
            randomize: true,
            ..RovReferenceConfig::default()
        };
        let a = RovReference::new(&cfg, 3);
        assert_eq!(a.points(), RovReference::new(&cfg, 3).points());
        assert_ne!(a.points(), RovReference::new(&cfg, 4).points());
        let p = a.at(10.0).pose;
        assert!((0..4).all(|i| p[i].abs() <= cfg.target_range[i]));
        let cfg = RovReferenceConfig {
            kind: RovReferenceKind::Waypoints,
            randomize: true,
            waypoint_count: 4,
            ..RovReferenceConfig::default()
        };
        assert_eq!(RovReference::new(&cfg, 3).points().len(), 5);
    }

    #[test]
    fn validation_names_fields() {
        let cfg = RovReferenceConfig {
            waypoints: vec![],
            ..RovReferenceConfig::default()
        };
        assert!(
            matches!(cfg.validate("reference.").unwrap_err(), CoreError::Config { ref field, .. } if field == "reference.waypoints")
        );
        let mut cfg = RovReferenceConfig::default();
        cfg.waypoints[2][1] = f64::NAN;
        assert!(
            matches!(cfg.validate("reference.").unwrap_err(), CoreError::Config { ref field, .. } if field == "reference.waypoints[2][1]")
        );
    }
}
