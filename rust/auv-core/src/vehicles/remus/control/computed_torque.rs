//! Computed-torque law of Paper A (EQUATIONS.md A.4, paper Eqs. 4-7):
//! `tau = M^ J^-1(eta) [eta_r'' + kv (eta_r' - eta') + kp (eta_r - eta) - J' v] + D^(v) v`.

use nalgebra::Vector3;

use crate::vehicles::remus::{kinematics, kinematics_inverse, kinematics_rate, RemusModel, RemusState};

/// A reference in eta-space with its first two derivatives.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EtaReference {
    /// [x_r, z_r, theta_r].
    pub eta: Vector3<f64>,
    /// Its time derivative.
    pub eta_dot: Vector3<f64>,
    /// Its second time derivative.
    pub eta_ddot: Vector3<f64>,
}

/// Position and velocity errors e = eta_r - eta and e' = eta_r' - eta', per DOF.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrackingError {
    /// e.
    pub e: Vector3<f64>,
    /// e'.
    pub e_dot: Vector3<f64>,
}

impl TrackingError {
    /// The errors of `state` relative to `r`.
    pub fn of(state: &RemusState, r: &EtaReference) -> Self {
        let eta = Vector3::new(state[0], state[1], state[2]);
        let nu = Vector3::new(state[3], state[4], state[5]);
        let eta_dot = kinematics(state[2]) * nu;
        Self {
            e: r.eta - eta,
            e_dot: r.eta_dot - eta_dot,
        }
    }

    /// Euclidean norm of the six stacked errors.
    pub fn norm(&self) -> f64 {
        (self.e.norm_squared() + self.e_dot.norm_squared()).sqrt()
    }
}

/// The computed-torque command for `state` tracking `r` with the nominal `model`
/// and per-DOF gains `kp`, `kv`.
pub fn computed_torque(
    model: &RemusModel,
    kp: &Vector3<f64>,
    kv: &Vector3<f64>,
    state: &RemusState,
    r: &EtaReference,
) -> Vector3<f64> {
    let nu = Vector3::new(state[3], state[4], state[5]);
    let err = TrackingError::of(state, r);
    let accel =
        r.eta_ddot + kv.component_mul(&err.e_dot) + kp.component_mul(&err.e) - kinematics_rate(state[2], state[5]) * nu;
    model.mass_matrix() * (kinematics_inverse(state[2]) * accel) + model.damping_force(&nu)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::rk4_step;
    use crate::vehicles::remus::RemusParams;

    #[test]
    fn on_the_nominal_plant_the_error_obeys_the_designed_dynamics() {
        // Plant = controller model, no dead zone, no disturbance: e'' + kv e' + kp e = 0 exactly
        // in continuous time, so z(t) follows the closed-form critically-damped-ish response.
        let p = RemusParams {
            coriolis: false,
            ..RemusParams::default()
        };
        let model = RemusModel::new(&p, "").unwrap();
        let (kp, kv) = (Vector3::repeat(10.0), Vector3::repeat(10.0));
        let mut s: RemusState = [0.0, 2.0, 0.0, 2.0, 0.0, 0.0];
        let dt = 1e-4;
        for k in 0..20_000 {
            let t = k as f64 * dt;
            let r = EtaReference {
                eta: Vector3::new(2.0 * t, 0.0, 0.0),
                eta_dot: Vector3::new(2.0, 0.0, 0.0),
                eta_ddot: Vector3::zeros(),
            };
            let tau = computed_torque(&model, &kp, &kv, &s, &r);
            s = rk4_step(&s, dt, |x| model.derivative(x, &tau));
        }
        // e(t) = e0 * (r2 e^{r1 t} - r1 e^{r2 t}) / (r2 - r1) with roots of s^2 + 10 s + 10.
        let (r1, r2) = (-5.0 + 15f64.sqrt(), -5.0 - 15f64.sqrt());
        let t = 2.0;
        let e = 2.0 * (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r2 - r1);
        assert!((s[1] - e).abs() < 1e-3, "z = {}, expected {}", s[1], e);
        // The zero-order hold over dt leaves an O(dt) heave-to-pitch coupling (about 1e-5 rad here).
        assert!(s[2].abs() < 1e-4, "theta = {}", s[2]);
    }
}
