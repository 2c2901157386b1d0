//! The REMUS's sea (`sea`): waves near the surface and a current, both off by default.
//!
//! **Waves** ([`crate::processes::waves`]): the first-order heave force and pitch moment
//! of long-crested waves on a slender body, by strip theory with a uniform section.
//! The water's vertical acceleration a w^2 exp(-k d) cos(kappa x' + psi) acts on the
//! displaced plus added mass (m - Z_wdot) spread evenly over the hull length L
//! (Froude-Krylov plus diffraction, as in Morison's inertia term with C_M = 1 + C_a),
//! so, with y = kappa L / 2,
//!   Z = (m - Z_wdot) a w^2 exp(-k d) sinc(y) cos(psi),
//!   M = (m - Z_wdot) a w^2 exp(-k d) (L / 2) (sin y - y cos y) / y^2 sin(psi),
//! d the depth below the mean surface (`origin_depth` + z) [CHOICE: inertia forces
//! only; no surge force, no wave-induced damping, the hull horizontal].
//!
//! **Current** ([`crate::processes::current`]) on [x, z] (NED): it moves the water, so
//! the damping acts on the relative velocity v_r = v - v_c, v_c = J(theta)^T [V_x, V_z].
//! Its force D(v) v - D(v_r) v_r is evaluated at each physics step's start and held
//! over it, like the disturbance [CHOICE: the Coriolis and added-mass terms keep the
//! vehicle's velocity; the current's acceleration exerts no force]. Both are included
//! in the records' `disturbance`.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};
use crate::processes::current::{Current, CurrentConfig};
use crate::processes::waves::{Waves, WavesConfig};
use crate::rng::{self, Stream};
use crate::vehicles::remus::RemusModel;

/// The REMUS's sea. Default: calm water and no current.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RemusSeaConfig {
    /// The waves. Default off.
    pub waves: WavesConfig,
    /// The depth of the task's z = 0 below the mean surface [m], in [0, 1e4]. Default
    /// 5 ([CHOICE]: the depth task's references lie within a few metres of it, where
    /// waves of the default seas still act).
    pub origin_depth: f64,
    /// The hull length L over which the wave force is spread [m], in (0, 100].
    /// Default 1.6 (the REMUS 100's length).
    pub hull_length: f64,
    /// The current on [x, z] (NED). Default off; when on, x starts in [-0.3, 0.3]
    /// m/s and moves to [-0.5, 0.5] m/s, and z (an upwelling or downwelling) moves
    /// from 0 to [-0.05, 0.05] m/s, starting at 5 to 15 s over 0 to 5 s ([CHOICE]:
    /// the currents a coastal AUV meets, and the few cm/s of a front's vertical flow).
    pub current: CurrentConfig<2>,
}

impl Default for RemusSeaConfig {
    fn default() -> Self {
        Self {
            waves: WavesConfig::default(),
            origin_depth: 5.0,
            hull_length: 1.6,
            current: CurrentConfig {
                enabled: false,
                initial_range: [[-0.3, 0.3], [0.0, 0.0]],
                final_range: [[-0.5, 0.5], [-0.05, 0.05]],
                change_time_range: [5.0, 15.0],
                ramp_duration_range: [0.0, 5.0],
            },
        }
    }
}

impl RemusSeaConfig {
    /// Checks every value; the error names the key.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        self.waves.validate(&format!("{prefix}waves."))?;
        self.current.validate(&format!("{prefix}current."))?;
        if !(self.origin_depth.is_finite() && (0.0..=1e4).contains(&self.origin_depth)) {
            return Err(CoreError::config(
                format!("{prefix}origin_depth"),
                format!("must be in [0, 1e4] m, got {}", self.origin_depth),
            ));
        }
        if !(self.hull_length.is_finite() && self.hull_length > 0.0 && self.hull_length <= 100.0) {
            return Err(CoreError::config(
                format!("{prefix}hull_length"),
                format!("must be in (0, 100] m, got {}", self.hull_length),
            ));
        }
        Ok(())
    }

    /// Whether waves or a current act.
    pub fn any(&self) -> bool {
        self.waves.enabled || self.current.enabled
    }

    /// The sea of episode `seed` for the simulated `model` and physics step `dt` [s].
    pub fn process(&self, seed: u64, dt: f64, model: &RemusModel) -> RemusSea {
        let p = model.params();
        let inertia = p.mass - p.z_wdot;
        let half = 0.5 * self.hull_length;
        let waves = self.waves.process(rng::stream(seed, Stream::Waves), dt, |w, kappa, a| {
            let accel = inertia * a * w * w;
            let y = kappa * half;
            // sinc(y) and (sin y - y cos y) / y^2, by their series near 0.
            let (sinc, moment) = if y.abs() < 1e-4 {
                (1.0 - y * y / 6.0, y / 3.0)
            } else {
                (y.sin() / y, (y.sin() - y * y.cos()) / (y * y))
            };
            [accel * sinc, accel * half * moment]
        });
        RemusSea {
            origin_depth: if waves.is_some() { self.origin_depth } else { 0.0 },
            waves,
            current: self.current.process(seed, dt),
        }
    }
}

/// One episode's sea.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RemusSea {
    /// The waves, if any.
    pub waves: Option<Waves>,
    /// The current, if any.
    pub current: Option<Current<2>>,
    /// The depth of z = 0 below the mean surface [m] with waves; 0 without (so a state
    /// saved before the sea existed is a calm sea).
    pub origin_depth: f64,
}

impl RemusSea {
    /// The fields that change during an episode (paths in its JSON form).
    pub const EVOLVING: &'static [&'static str] = &["waves/components/#/carrier", "waves/samples"];

    /// Whether waves or a current act.
    pub fn any(&self) -> bool {
        self.waves.is_some() || self.current.is_some()
    }

    /// The force [X, Z, M] the sea exerts over physics step `step` on a vehicle at
    /// `state` [x, z, theta, u, w, q] with (sin, cos) of its pitch `trig`, under the
    /// simulated `model`; advances the waves.
    #[inline]
    pub fn force(&mut self, step: u64, state: &[f64; 6], (s, c): (f64, f64), model: &RemusModel) -> [f64; 3] {
        let mut f = [0.0; 3];
        if let Some(waves) = self.waves.as_mut() {
            let [z, m] = waves.sample(self.origin_depth + state[1]);
            f[1] += z;
            f[2] += m;
        }
        if let Some(current) = &self.current {
            let [vx, vz] = current.velocity(step);
            let nu = Vector3::new(state[3], state[4], state[5]);
            let relative = Vector3::new(nu[0] - (c * vx - s * vz), nu[1] - (s * vx + c * vz), nu[2]);
            let d = model.damping_force(&nu) - model.damping_force(&relative);
            for i in 0..3 {
                f[i] += d[i];
            }
        }
        f
    }

    /// The invariants of a restored sea (`field` is its path, `steps` the plant's):
    /// the waves sampled once per physics step, their carriers agreeing with the time.
    pub fn check_restored(&self, field: &str, steps: u64) -> CoreResult<()> {
        if let Some(waves) = &self.waves {
            if waves.samples != steps {
                return Err(crate::sim::restore::state_error(
                    format!("{field}.waves.samples"),
                    format!("is {}, but the plant has taken {steps} physics steps", waves.samples),
                ));
            }
            waves.check_restored(&format!("{field}.waves"))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::processes::waves::GRAVITY;
    use crate::vehicles::remus::RemusParams;

    fn model() -> RemusModel {
        RemusModel::new(&RemusParams::default(), "plant.").unwrap()
    }

    #[test]
    fn a_current_is_the_damping_of_the_relative_velocity() {
        let cfg = RemusSeaConfig {
            current: CurrentConfig {
                enabled: true,
                ..RemusSeaConfig::default().current
            },
            ..RemusSeaConfig::default()
        };
        let m = model();
        let mut sea = cfg.process(4, 0.001, &m);
        let current = sea.current.unwrap();
        let theta: f64 = 0.2;
        let state = [0.0, 1.0, theta, 2.0, 0.1, 0.05];
        let f = sea.force(0, &state, theta.sin_cos(), &m);
        // The water's velocity in the body frame, from the NED one by the inverse rotation.
        let [vx, vz] = current.velocity(0);
        let (s, c) = theta.sin_cos();
        let (uc, wc) = (c * vx - s * vz, s * vx + c * vz);
        // Rotating back gives the NED velocity.
        assert!((c * uc + s * wc - vx).abs() < 1e-15 && (-s * uc + c * wc - vz).abs() < 1e-15);
        let lhs = |u: f64, w: f64, q: f64| m.damping_force(&Vector3::new(u, w, q));
        let expected = lhs(2.0, 0.1, 0.05) - lhs(2.0 - uc, 0.1 - wc, 0.05);
        for i in 0..3 {
            assert!((f[i] - expected[i]).abs() < 1e-12, "{i}: {} vs {}", f[i], expected[i]);
        }
        // Moving with the water, the vehicle feels nothing but its own drag.
        let drifting = [0.0, 1.0, theta, uc, wc, 0.0];
        let f = sea.force(0, &drifting, theta.sin_cos(), &m);
        let own = lhs(uc, wc, 0.0);
        assert!(f.iter().zip(own.iter()).all(|(a, b)| (a - b).abs() < 1e-12), "{f:?}");
    }

    #[test]
    fn long_waves_heave_the_hull_without_pitching_it() {
        let cfg = RemusSeaConfig::default();
        let m = model();
        let waves = WavesConfig {
            enabled: true,
            ..cfg.waves
        };
        let sea = RemusSeaConfig { waves, ..cfg }.process(1, 0.001, &m);
        let w = sea.waves.unwrap();
        let inertia = m.params().mass - m.params().z_wdot;
        let mut long = 0;
        for c in &w.components {
            let full = inertia * c.amplitude * c.frequency * c.frequency;
            assert!(c.gains[0].abs() <= full);
            // Waves over ten hull lengths long: sinc ~ 1 and a small moment.
            let wavelength = std::f64::consts::TAU * GRAVITY / (c.frequency * c.frequency);
            if wavelength > 10.0 * cfg.hull_length {
                long += 1;
                assert!(c.gains[0] > 0.95 * full, "{c:?}");
                assert!(c.gains[1].abs() < 0.1 * full * cfg.hull_length, "{c:?}");
            }
        }
        assert!(long > 10);
        // Beam seas (kappa = 0) pitch it not at all.
        let beam = WavesConfig {
            direction_range: [std::f64::consts::FRAC_PI_2; 2],
            ..waves
        };
        let sea = RemusSeaConfig { waves: beam, ..cfg }.process(1, 0.001, &m);
        assert!(sea.waves.unwrap().components.iter().all(|c| c.gains[1].abs() < 1e-12));
    }

    #[test]
    fn bad_values_name_their_key() {
        let bad = RemusSeaConfig {
            hull_length: 0.0,
            ..RemusSeaConfig::default()
        };
        assert!(bad
            .validate("sea.")
            .unwrap_err()
            .to_string()
            .contains("sea.hull_length"));
        let bad = RemusSeaConfig {
            origin_depth: -1.0,
            ..RemusSeaConfig::default()
        };
        assert!(bad
            .validate("sea.")
            .unwrap_err()
            .to_string()
            .contains("sea.origin_depth"));
    }
}
