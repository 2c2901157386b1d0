//! The ROV's PID baseline (`base_controller = "pid"`): `control::pid` per inertial DOF
//! (x, y, z, psi) on e = x_d - x (the yaw error wrapped as the sliding-mode
//! controllers wrap it), its correction a scaled by the design model's inertia,
//! tau_bar_i = m_hat_i a_i, then the same body rotation and allocation as every base.
//! Nothing else of the model and no velocities: it reads only the (measured) pose.

use serde::{Deserialize, Serialize};

use super::model::wrap_angle;
use crate::config::check_non_negative;
use crate::control::pid::PidLaw;
use crate::error::CoreResult;

/// The PID's gains per DOF (x, y, z, psi).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RovPidConfig {
    /// Proportional gain kp [1/s^2], >= 0. Default 1 [CHOICE: about 1 rad/s of bandwidth].
    pub kp: [f64; 4],
    /// Integral gain ki [1/s^3], >= 0. Default 0.2 [CHOICE].
    pub ki: [f64; 4],
    /// Derivative gain kv [1/s], >= 0. Default 2 [CHOICE: critical damping with kp = 1].
    pub kv: [f64; 4],
    /// Time constant of the derivative's filter [s], >= 0 (0: the raw difference). Default 0.1 [CHOICE].
    pub derivative_filter: f64,
}

impl Default for RovPidConfig {
    fn default() -> Self {
        Self {
            kp: [1.0; 4],
            ki: [0.2; 4],
            kv: [2.0; 4],
            derivative_filter: 0.1,
        }
    }
}

impl RovPidConfig {
    /// Rejects negative or non-finite values.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        check_non_negative(&format!("{prefix}kp"), &self.kp)?;
        check_non_negative(&format!("{prefix}ki"), &self.ki)?;
        check_non_negative(&format!("{prefix}kv"), &self.kv)?;
        check_non_negative(&format!("{prefix}derivative_filter"), &[self.derivative_filter])
    }

    /// The law at rest.
    pub fn law(&self) -> PidLaw<4> {
        PidLaw::new(self.ki, self.derivative_filter)
    }
}

/// tau_bar [N, N, N, N m] (inertial frame) of `pid` for the pose `pose` tracking `target`,
/// with inertia `mass`, period `dt`, the integral frozen on `frozen` DOFs.
pub fn command(
    pid: &mut PidLaw<4>,
    cfg: &RovPidConfig,
    (pose, target): (&[f64; 4], &[f64; 4]),
    (mass, wrap_yaw): (&[f64; 4], bool),
    dt: f64,
    frozen: [bool; 4],
) -> [f64; 4] {
    let mut e: [f64; 4] = std::array::from_fn(|i| target[i] - pose[i]);
    if wrap_yaw {
        e[3] = wrap_angle(e[3]);
    }
    let a = pid.correction(e, (cfg.kp, cfg.kv), dt, frozen);
    std::array::from_fn(|i| mass[i] * a[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_yaw_error_is_wrapped_and_each_dof_scaled_by_its_inertia() {
        let cfg = RovPidConfig {
            ki: [0.0; 4],
            ..RovPidConfig::default()
        };
        let mut pid = cfg.law();
        let pose = [0.0, 1.0, 0.0, 3.0];
        let target = [1.0, 0.0, 0.5, -3.0];
        let tau = command(
            &mut pid,
            &cfg,
            (&pose, &target),
            (&[80.0, 80.0, 100.0, 8.0], true),
            0.05,
            [false; 4],
        );
        let yaw = -6.0 + 2.0 * std::f64::consts::PI;
        let expected = [80.0, -80.0, 50.0, 8.0 * yaw];
        for i in 0..4 {
            assert!((tau[i] - expected[i]).abs() < 1e-12, "{tau:?} vs {expected:?}");
        }
    }

    #[test]
    fn bad_values_name_their_key() {
        let cfg = RovPidConfig {
            kv: [1.0, 1.0, f64::NAN, 1.0],
            ..RovPidConfig::default()
        };
        let err = cfg.validate("controller.pid.").unwrap_err().to_string();
        assert!(err.contains("controller.pid.kv[2]"), "{err}");
    }
}
