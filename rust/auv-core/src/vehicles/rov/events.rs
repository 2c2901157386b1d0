//! The ROV's unannounced events (`events`): a payload picked up at a random time (mass
//! and weight), and a thruster fault (a loss of effectiveness or a stuck thruster). The
//! controllers keep their nominal model and allocation, as a deployed vehicle would
//! until the change is diagnosed.
//!
//! A payload of mass dm [kg] adds dm to the diagonal of M in surge, sway and heave
//! (the yaw inertia is left alone [CHOICE]: a compact payload at the centre) and its
//! wet weight dW = `wet_weight_fraction` g dm [N] along +z (NED: down [CHOICE], the
//! papers do not fix the sign of z), entering as d_z = -dW (the records' `disturbance`
//! includes it). A fault acts on the thrust after the limit and the dead zone (see
//! [`crate::processes::events::ChannelFault`]); `thrust_applied` is what the faulty
//! thruster produces.

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};
use crate::processes::events::{draw_step, validate_range, validate_time_range, ChannelFault, FaultConfig};
use crate::rng::{self, Stream};
use crate::vehicles::rov::model::RovCoefficients;
use crate::vehicles::rov::THRUSTERS;

/// Standard gravity [m/s^2].
pub const G: f64 = 9.81;
/// The largest payload mass change a config may ask for [kg], either sign.
pub const MAX_MASS_CHANGE: f64 = 1e3;

/// The ROV's events. Default: none.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RovEventsConfig {
    /// A payload picked up (or dropped).
    pub payload: RovPayloadConfig,
    /// A thruster fault. Default when enabled: any thruster, at a time in [10, 25] s,
    /// losing effectiveness (to [0, 0.5]) or stuck at a thrust in [-15, 15] N (half the
    /// command limit's thrust either way [CHOICE]: a thruster stuck near its hover
    /// output would be no different from a lost one), with probability 1/2 each.
    pub thruster_fault: FaultConfig<THRUSTERS>,
}

impl Default for RovEventsConfig {
    fn default() -> Self {
        Self {
            payload: RovPayloadConfig::default(),
            thruster_fault: FaultConfig::off([10.0, 25.0], [0.0, 0.5], Some([-15.0, 15.0])),
        }
    }
}

impl RovEventsConfig {
    /// Checks every value; the error names the key.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        self.payload.validate(&format!("{prefix}payload."))?;
        self.thruster_fault.validate(&format!("{prefix}thruster_fault."))
    }

    /// The events of episode `seed` with physics step `dt` [s]; the payload's mass
    /// change is bounded below so the vehicle keeps at least half of `mass` (its
    /// drawn diagonal of M) on each axis.
    pub fn process(&self, seed: u64, dt: f64, mass: &[f64; 4]) -> RovEvents {
        RovEvents {
            payload: self.payload.process(seed, dt, mass),
            fault: self.thruster_fault.process(seed, dt),
        }
    }

    /// Whether any event is on.
    pub fn any(&self) -> bool {
        self.payload.enabled || self.thruster_fault.enabled
    }
}

/// A payload picked up (dm > 0) or dropped (dm < 0) at a random time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RovPayloadConfig {
    /// Whether it happens in each episode. Default false.
    pub enabled: bool,
    /// When [s], uniform in this range. Default [10, 25] (within the `benchmark`
    /// scenario's 30 s, and so within the default 60 s).
    pub time_range: [f64; 2],
    /// dm [kg], uniform in this range within +-1e3. Default [0, 20] ([CHOICE]: up to a
    /// quarter of the vehicle's 80 kg, a sample basket or a tool).
    pub mass_range: [f64; 2],
    /// The share of the payload's weight its buoyancy leaves, in [-1, 1] (wet over dry
    /// weight). Default 0.3 ([CHOICE]: a payload three tenths denser than it is buoyant).
    pub wet_weight_fraction: f64,
}

impl Default for RovPayloadConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            time_range: [10.0, 25.0],
            mass_range: [0.0, 20.0],
            wet_weight_fraction: 0.3,
        }
    }
}

impl RovPayloadConfig {
    /// Checks every value (whether or not enabled); the error names the key.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        validate_time_range(&format!("{prefix}time_range"), self.time_range)?;
        validate_range(
            &format!("{prefix}mass_range"),
            self.mass_range,
            -MAX_MASS_CHANGE,
            MAX_MASS_CHANGE,
        )?;
        let f = self.wet_weight_fraction;
        if !(f.is_finite() && (-1.0..=1.0).contains(&f)) {
            return Err(CoreError::config(
                format!("{prefix}wet_weight_fraction"),
                format!("must be in [-1, 1], got {f}"),
            ));
        }
        Ok(())
    }

    /// The payload of episode `seed` (its own stream: the time, then dm); `None` when
    /// disabled. dm is raised to -mass_i / 2 where it would take more.
    pub fn process(&self, seed: u64, dt: f64, mass: &[f64; 4]) -> Option<RovPayload> {
        self.enabled.then(|| {
            let mut r = rng::stream(seed, Stream::Payload);
            let at_step = draw_step(&mut r, self.time_range, dt);
            let floor = -0.5 * mass[..3].iter().fold(f64::INFINITY, |a, &m| a.min(m));
            let dm = rng::uniform(&mut r, self.mass_range[0], self.mass_range[1]).max(floor);
            RovPayload {
                at_step,
                mass: dm,
                weight: self.wet_weight_fraction * G * dm,
            }
        })
    }
}

/// One episode's payload change.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RovPayload {
    /// The first physics step it acts over.
    pub at_step: u64,
    /// dm [kg].
    pub mass: f64,
    /// dW [N] along +z.
    pub weight: f64,
}

/// One episode's events.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RovEvents {
    /// The payload change, if any.
    pub payload: Option<RovPayload>,
    /// The thruster fault, if any.
    pub fault: Option<ChannelFault<THRUSTERS>>,
}

impl RovEvents {
    /// The fields that change as the episode runs (paths in its JSON form).
    pub fn evolving() -> Vec<String> {
        crate::sim::restore::under("fault", ChannelFault::<THRUSTERS>::EVOLVING)
    }

    /// The thrust of physics step `step` as the (possibly faulty) thrusters produce it.
    #[inline]
    pub fn thrust(&mut self, step: u64, thrust: &mut [f64; THRUSTERS]) {
        if let Some(f) = self.fault.as_mut() {
            f.apply(step, thrust);
        }
    }

    /// The model's coefficients over physics step `step`: with the payload's mass once it acts.
    #[inline]
    pub fn add_mass(&self, step: u64, c: &mut RovCoefficients<f64>) {
        if let Some(p) = self.payload.filter(|p| step >= p.at_step) {
            for m in &mut c.mass[..3] {
                *m += p.mass;
            }
        }
    }

    /// The disturbance d over physics step `step`: with the payload's weight once it acts.
    #[inline]
    pub fn add_weight(&self, step: u64, disturbance: &mut [f64; 4]) {
        if let Some(p) = self.payload.filter(|p| step >= p.at_step) {
            disturbance[2] -= p.weight;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_payload_adds_its_mass_and_weight_from_its_step_on() {
        let cfg = RovPayloadConfig {
            enabled: true,
            time_range: [1.0, 1.0],
            mass_range: [10.0, 10.0],
            wet_weight_fraction: 0.5,
        };
        let events = RovEvents {
            payload: cfg.process(0, 0.01, &[80.0, 80.0, 100.0, 8.0]),
            fault: None,
        };
        let base = RovCoefficients {
            mass: [80.0, 80.0, 100.0, 8.0],
            ..RovCoefficients::default()
        };
        for (step, loaded) in [(99, false), (100, true), (500, true)] {
            let (mut c, mut d) = (base, [1.0; 4]);
            events.add_mass(step, &mut c);
            events.add_weight(step, &mut d);
            if loaded {
                assert_eq!(c.mass, [90.0, 90.0, 110.0, 8.0]);
                assert_eq!(d, [1.0, 1.0, 1.0 - 0.5 * G * 10.0, 1.0]);
            } else {
                assert_eq!((c, d), (base, [1.0; 4]));
            }
        }
    }

    #[test]
    fn a_dropped_payload_leaves_at_least_half_the_mass() {
        let cfg = RovPayloadConfig {
            enabled: true,
            mass_range: [-500.0, -500.0],
            ..RovPayloadConfig::default()
        };
        let p = cfg.process(0, 0.001, &[80.0, 60.0, 100.0, 8.0]).unwrap();
        assert_eq!(p.mass, -30.0);
    }

    #[test]
    fn bad_values_name_their_key() {
        let mut cfg = RovEventsConfig::default();
        cfg.payload.wet_weight_fraction = 2.0;
        let err = cfg.validate("events.").unwrap_err().to_string();
        assert!(err.contains("events.payload.wet_weight_fraction"), "{err}");
        let mut cfg = RovEventsConfig::default();
        cfg.thruster_fault.effectiveness_range = [-0.1, 0.5];
        let err = cfg.validate("events.").unwrap_err().to_string();
        assert!(err.contains("events.thruster_fault.effectiveness_range"), "{err}");
    }
}
