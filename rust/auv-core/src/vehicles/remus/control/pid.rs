//! The REMUS's PID baseline (`base_controller = "pid"`): the controller most vehicles
//! fly. The law is `control::pid` per DOF of eta = [x, z, theta] on e = eta_r - eta;
//! its correction a is mapped to body forces by `tau = M^ J^-1(theta) a` (the nominal
//! inertia and the kinematics), so the gains have computed torque's units (1/s^2, 1/s^3,
//! 1/s). Nothing else of the model: no damping, no reference acceleration, no
//! dead-zone compensation. It reads only the (measured) pose, never the velocities.

use serde::{Deserialize, Serialize};

use super::computed_torque::kinematics_of;
use super::gain::Gain;
use crate::config::check_non_negative;
use crate::control::pid::PidLaw;
use crate::error::CoreResult;

/// The PID's own parameters; `controller.kp` and `controller.kv` are its P and D gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PidConfig {
    /// Integral gain ki [1/s^3], one number or [surge, heave, pitch], >= 0. Default 2 [CHOICE].
    pub ki: Gain,
    /// Time constant of the derivative's filter [s], >= 0 (0: the raw difference). Default 0.1 [CHOICE].
    pub derivative_filter: f64,
}

impl Default for PidConfig {
    fn default() -> Self {
        Self {
            ki: Gain::Same(2.0),
            derivative_filter: 0.1,
        }
    }
}

impl PidConfig {
    /// Rejects negative or non-finite values.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        check_non_negative(&format!("{prefix}ki"), &self.ki.values())?;
        check_non_negative(&format!("{prefix}derivative_filter"), &[self.derivative_filter])
    }

    /// The law at rest.
    pub fn law(&self) -> PidLaw<3> {
        PidLaw::new(self.ki.values(), self.derivative_filter)
    }
}

/// The body-frame command [X, Z, M] of `pid` for `state` ([x, z, theta, ...]) tracking
/// `eta_r`, with the nominal mass matrix `mass` (row-major), gains `kp`, `kv`, period
/// `dt`, and the integral frozen on `frozen` channels.
pub fn command(
    pid: &mut PidLaw<3>,
    state: &[f64; 6],
    eta_r: [f64; 3],
    mass: &[f64; 9],
    gains: ([f64; 3], [f64; 3]),
    dt: f64,
    frozen: [bool; 3],
) -> [f64; 3] {
    let a = pid.correction(std::array::from_fn(|i| eta_r[i] - state[i]), gains, dt, frozen);
    // J^-1 = J^T (a rotation in the x-z plane; theta_dot = q).
    let j = kinematics_of(state[2].sin_cos());
    let body: [f64; 3] = std::array::from_fn(|i| (0..3).map(|k| j[3 * k + i] * a[k]).sum());
    std::array::from_fn(|i| (0..3).map(|k| mass[3 * i + k] * body[k]).sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_correction_is_rotated_into_the_body_and_scaled_by_the_inertia() {
        let mut pid = PidConfig {
            ki: Gain::Same(0.0),
            derivative_filter: 0.0,
        }
        .law();
        let mass = [2.0, 0.0, 0.0, 0.0, 3.0, 0.5, 0.0, 0.5, 4.0];
        let theta: f64 = 0.3;
        let state = [0.0, 0.0, theta, 0.0, 0.0, 0.0];
        let tau = command(
            &mut pid,
            &state,
            [1.0, 2.0, theta + 0.1],
            &mass,
            ([1.0; 3], [0.0; 3]),
            0.05,
            [false; 3],
        );
        // a = e = [1, 2, 0.1]; body = J^T a.
        let (s, c) = theta.sin_cos();
        let body = [c * 1.0 - s * 2.0, s * 1.0 + c * 2.0, 0.1];
        let expected = [
            2.0 * body[0],
            3.0 * body[1] + 0.5 * body[2],
            0.5 * body[1] + 4.0 * body[2],
        ];
        for i in 0..3 {
            assert!((tau[i] - expected[i]).abs() < 1e-12, "{tau:?} vs {expected:?}");
        }
    }

    #[test]
    fn bad_values_name_their_key() {
        let cfg = PidConfig {
            ki: Gain::PerDof([1.0, -1.0, 1.0]),
            ..PidConfig::default()
        };
        let err = cfg.validate("controller.pid.").unwrap_err().to_string();
        assert!(err.contains("controller.pid.ki[1]"), "{err}");
    }
}
