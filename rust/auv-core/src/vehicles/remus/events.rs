//! The REMUS's unannounced events (`events`): a change of net buoyancy at a random
//! time, such as a payload picked up or a drop weight released. The controllers keep
//! their nominal model.
//!
//! A net weight change dW [N] (weight minus buoyancy; > 0: heavier) acts straight down
//! (NED: +z is down) at a point `arm` [m] ahead of the origin on the body x axis, so in
//! the body frame it adds [X, Z, M] = dW [-sin(theta), cos(theta), -arm cos(theta)].
//! It is held over each physics step at the step's starting pitch, like the
//! disturbance, and the records' `disturbance` includes it [CHOICE: buoyancy only; the
//! payload's mass and added mass are left out].

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};
use crate::processes::events::{draw_step, validate_range, validate_time_range};
use crate::rng::{self, Stream};

/// The largest net weight change a config may ask for [N] (about 30 times the REMUS's weight).
pub const MAX_WEIGHT_CHANGE: f64 = 1e4;

/// The REMUS's events. Default: none.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RemusEventsConfig {
    /// A change of net buoyancy.
    pub payload: PayloadConfig,
}

impl RemusEventsConfig {
    /// Checks every value; the error names the key.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        self.payload.validate(&format!("{prefix}payload."))
    }

    /// The events of episode `seed` with physics step `dt` [s].
    pub fn process(&self, seed: u64, dt: f64) -> RemusEvents {
        RemusEvents {
            payload: self.payload.process(seed, dt),
        }
    }

    /// Whether any event is on.
    pub fn any(&self) -> bool {
        self.payload.enabled
    }
}

/// A change of net buoyancy at a random time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PayloadConfig {
    /// Whether it happens in each episode. Default false.
    pub enabled: bool,
    /// When [s], uniform in this range. Default [5, 15] (within `AUVDepth`'s 20 s).
    pub time_range: [f64; 2],
    /// The net weight change dW [N], uniform in this range within +-1e4. Default
    /// [-20, 20] ([CHOICE]: about 7 % of the REMUS 100's 300 N weight, a trim change
    /// of the size a payload swap or a released drop weight makes).
    pub weight_range: [f64; 2],
    /// Where dW acts, ahead of the origin [m], within +-10. Default 0.1 ([CHOICE]).
    pub arm: f64,
}

impl Default for PayloadConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            time_range: [5.0, 15.0],
            weight_range: [-20.0, 20.0],
            arm: 0.1,
        }
    }
}

impl PayloadConfig {
    /// Checks every value (whether or not enabled); the error names the key.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        validate_time_range(&format!("{prefix}time_range"), self.time_range)?;
        validate_range(
            &format!("{prefix}weight_range"),
            self.weight_range,
            -MAX_WEIGHT_CHANGE,
            MAX_WEIGHT_CHANGE,
        )?;
        if !(self.arm.is_finite() && self.arm.abs() <= 10.0) {
            return Err(CoreError::config(
                format!("{prefix}arm"),
                format!("must be finite and within +-10 m, got {}", self.arm),
            ));
        }
        Ok(())
    }

    /// The change of episode `seed` (its own stream: the time, then dW); `None` when disabled.
    pub fn process(&self, seed: u64, dt: f64) -> Option<Payload> {
        self.enabled.then(|| {
            let mut r = rng::stream(seed, Stream::Payload);
            let at_step = draw_step(&mut r, self.time_range, dt);
            Payload {
                at_step,
                weight: rng::uniform(&mut r, self.weight_range[0], self.weight_range[1]),
                arm: self.arm,
            }
        })
    }
}

/// One episode's events.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RemusEvents {
    /// The buoyancy change, if any.
    pub payload: Option<Payload>,
}

impl RemusEvents {
    /// The force [X, Z, M] the events add over physics step `step`, with `trig()` the
    /// sin and cos of the pitch at its start (asked only while an event acts); `None`
    /// while none acts.
    #[inline]
    pub fn force(&self, step: u64, trig: impl FnOnce() -> (f64, f64)) -> Option<[f64; 3]> {
        self.payload.filter(|p| step >= p.at_step).map(|p| p.force(trig()))
    }
}

/// One episode's buoyancy change.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Payload {
    /// The first physics step it acts over.
    pub at_step: u64,
    /// dW [N].
    pub weight: f64,
    /// Where it acts, ahead of the origin [m].
    pub arm: f64,
}

impl Payload {
    /// [X, Z, M] in the body frame at pitch (sin, cos).
    #[inline]
    pub fn force(&self, (sin, cos): (f64, f64)) -> [f64; 3] {
        let w = self.weight;
        [-w * sin, w * cos, -self.arm * w * cos]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_force_is_the_weight_change_rotated_into_the_body_frame() {
        let p = Payload {
            at_step: 10,
            weight: 20.0,
            arm: 0.5,
        };
        let theta: f64 = 0.3;
        let [x, z, m] = p.force(theta.sin_cos());
        // An inertial force [0, 0, dW] seen in a body frame pitched by theta (NED).
        let (s, c) = theta.sin_cos();
        assert!((x - (-20.0 * s)).abs() < 1e-12 && (z - 20.0 * c).abs() < 1e-12);
        // The moment of that force at (arm, 0, 0): r x F, its y component -arm F_z.
        assert!((m - (-0.5 * z)).abs() < 1e-12);
        // Its inertial direction is straight down, whatever the pitch: R(theta) f.
        let (fx_n, fz_n) = (c * x + s * z, -s * x + c * z);
        assert!(fx_n.abs() < 1e-12 && (fz_n - 20.0).abs() < 1e-12);
        let events = RemusEvents { payload: Some(p) };
        assert_eq!(events.force(9, || theta.sin_cos()), None);
        assert_eq!(events.force(10, || theta.sin_cos()), Some([x, z, m]));
    }

    #[test]
    fn draws_are_seeded_and_within_their_ranges() {
        let cfg = PayloadConfig {
            enabled: true,
            ..PayloadConfig::default()
        };
        let draws: Vec<Payload> = (0..200).map(|s| cfg.process(s, 0.001).unwrap()).collect();
        assert_eq!(draws[3], cfg.process(3, 0.001).unwrap());
        assert!(draws
            .iter()
            .all(|p| (5000..=15000).contains(&p.at_step) && p.weight.abs() <= 20.0));
        assert!(draws.iter().any(|p| p.weight > 10.0) && draws.iter().any(|p| p.weight < -10.0));
        assert!(PayloadConfig::default().process(0, 0.001).is_none());
    }

    #[test]
    fn bad_values_name_their_key() {
        let bad = PayloadConfig {
            weight_range: [5.0, -5.0],
            ..PayloadConfig::default()
        };
        assert!(bad
            .validate("events.payload.")
            .unwrap_err()
            .to_string()
            .contains("events.payload.weight_range"));
        let bad = PayloadConfig {
            arm: f64::NAN,
            ..PayloadConfig::default()
        };
        assert!(bad
            .validate("events.payload.")
            .unwrap_err()
            .to_string()
            .contains("events.payload.arm"));
    }
}
