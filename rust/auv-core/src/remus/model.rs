//! The REMUS vertical-plane equations of motion (EQUATIONS.md A.1 and A.3):
//! `M v' + D(v) v = tau + tau_d + c(v)`, `eta' = J(theta) v`, with
//! eta = [x, z, theta] (NED, z down, theta nose-up) and v = [u, w, q].

use nalgebra::{Matrix3, Vector3};

use super::params::RemusParams;
use crate::error::{CoreError, CoreResult};

/// Plant state [x, z, theta, u, w, q] in m, m, rad, m/s, m/s, rad/s.
pub type RemusState = [f64; 6];

/// A validated REMUS model with its mass matrix factored once.
#[derive(Debug, Clone, PartialEq)]
pub struct RemusModel {
    params: RemusParams,
    mass: Matrix3<f64>,
    mass_inv: Matrix3<f64>,
}

impl RemusModel {
    /// Builds the model, rejecting non-finite coefficients, non-positive rigid-body
    /// properties and a mass matrix that is not positive definite.
    pub fn new(params: &RemusParams, field_prefix: &str) -> CoreResult<Self> {
        for (name, value) in params.entries() {
            if !value.is_finite() {
                return Err(CoreError::config(
                    format!("{field_prefix}{name}"),
                    format!("must be finite, got {value}"),
                ));
            }
        }
        for (name, value) in [("mass", params.mass), ("iy", params.iy)] {
            if value <= 0.0 {
                return Err(CoreError::config(
                    format!("{field_prefix}{name}"),
                    format!("must be positive, got {value}"),
                ));
            }
        }
        let mass = mass_matrix(params);
        let section = field_prefix.trim_end_matches('.');
        if mass.cholesky().is_none() {
            return Err(CoreError::config(
                section,
                format!(
                    "the mass matrix M = M_RB + M_A built from mass, iy, x_udot, z_wdot, z_qdot and m_qdot \
                     is not positive definite: {:?}",
                    mass.as_slice()
                ),
            ));
        }
        let mass_inv = mass
            .try_inverse()
            .ok_or_else(|| CoreError::config(section, "the mass matrix is singular"))?;
        Ok(Self {
            params: *params,
            mass,
            mass_inv,
        })
    }

    /// The coefficients this model was built from.
    pub fn params(&self) -> &RemusParams {
        &self.params
    }

    /// M = M_RB + M_A (symmetric because Z_qdot = M_wdot).
    pub fn mass_matrix(&self) -> &Matrix3<f64> {
        &self.mass
    }

    /// M^-1, computed once at construction.
    pub fn mass_inverse(&self) -> &Matrix3<f64> {
        &self.mass_inv
    }

    /// D(v) v: quadratic drag, lift and Munk terms, as a force on the left-hand side.
    pub fn damping_force(&self, nu: &Vector3<f64>) -> Vector3<f64> {
        let p = &self.params;
        let (u, w, q) = (nu[0], nu[1], nu[2]);
        Vector3::new(
            -p.x_uu * u.abs() * u,
            -p.z_ww * w.abs() * w - p.z_qq * q.abs() * q - p.z_uw * u * w - p.z_uq * u * q,
            -p.m_ww * w.abs() * w - p.m_qq * q.abs() * q - p.m_uw * u * w - p.m_uq * u * q,
        )
    }

    /// The Coriolis terms Paper A's design model omits, as a right-hand-side force;
    /// zero when `coriolis` is off.
    pub fn coriolis_force(&self, nu: &Vector3<f64>) -> Vector3<f64> {
        let p = &self.params;
        if !p.coriolis {
            return Vector3::zeros();
        }
        let (u, w, q) = (nu[0], nu[1], nu[2]);
        Vector3::new((p.x_wq - p.mass) * w * q + p.x_qq * q * q, p.mass * u * q, 0.0)
    }

    /// Body-frame acceleration v' for the total external force `force` (tau + tau_d).
    pub fn acceleration(&self, nu: &Vector3<f64>, force: &Vector3<f64>) -> Vector3<f64> {
        self.mass_inv * (force - self.damping_force(nu) + self.coriolis_force(nu))
    }

    /// Time derivative of the full state for a force held constant over the step.
    pub fn derivative(&self, state: &RemusState, force: &Vector3<f64>) -> RemusState {
        let nu = Vector3::new(state[3], state[4], state[5]);
        let eta_dot = kinematics(state[2]) * nu;
        let nu_dot = self.acceleration(&nu, force);
        [eta_dot[0], eta_dot[1], eta_dot[2], nu_dot[0], nu_dot[1], nu_dot[2]]
    }

    /// Kinetic energy 1/2 v^T M v [J].
    pub fn kinetic_energy(&self, state: &RemusState) -> f64 {
        let nu = Vector3::new(state[3], state[4], state[5]);
        0.5 * nu.dot(&(self.mass * nu))
    }
}

/// M_RB + M_A for the vertical plane (CG = CB, so no m z_g coupling).
fn mass_matrix(p: &RemusParams) -> Matrix3<f64> {
    Matrix3::new(
        p.mass - p.x_udot,
        0.0,
        0.0,
        0.0,
        p.mass - p.z_wdot,
        -p.z_qdot,
        0.0,
        -p.z_qdot,
        p.iy - p.m_qdot,
    )
}

/// J(theta): body velocities [u, w, q] to inertial rates [x', z', theta'].
pub fn kinematics(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// J^-1(theta) = J(theta)^T: inertial rates to body velocities.
pub fn kinematics_inverse(theta: f64) -> Matrix3<f64> {
    kinematics(theta).transpose()
}

/// dJ/dt = q * dJ/dtheta.
pub fn kinematics_rate(theta: f64, q: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(-s, c, 0.0, -c, -s, 0.0, 0.0, 0.0, 0.0) * q
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::rk4_step;
    use approx::assert_relative_eq;

    fn nominal() -> RemusModel {
        RemusModel::new(&RemusParams::default(), "plant.").unwrap()
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite_and_matches_paper() {
        let m = nominal();
        let mm = m.mass_matrix();
        assert_relative_eq!(*mm, mm.transpose());
        let eig = mm.symmetric_eigenvalues();
        assert!(eig.iter().all(|&l| l > 0.0), "eigenvalues {eig:?}");
        // EQUATIONS.md A.1: diag(31.41, 65.98, 8.38) with 1.93 off-diagonal.
        assert_relative_eq!(mm[(0, 0)], 31.41, epsilon = 1e-9);
        assert_relative_eq!(mm[(1, 1)], 65.98, epsilon = 1e-9);
        assert_relative_eq!(mm[(2, 2)], 8.38, epsilon = 1e-9);
        assert_relative_eq!(mm[(1, 2)], 1.93, epsilon = 1e-9);
        assert_relative_eq!(mm * m.mass_inverse(), Matrix3::identity(), epsilon = 1e-12);
    }

    #[test]
    fn invalid_mass_properties_are_rejected_with_field_names() {
        let p = RemusParams {
            mass: -1.0,
            ..RemusParams::default()
        };
        let err = RemusModel::new(&p, "plant.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "plant.mass"));
        let p = RemusParams {
            z_qdot: -200.0,
            ..RemusParams::default()
        };
        assert!(
            RemusModel::new(&p, "plant.").is_err(),
            "huge coupling makes M indefinite"
        );
        let p = RemusParams {
            m_uw: f64::NAN,
            ..RemusParams::default()
        };
        let err = RemusModel::new(&p, "plant.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "plant.m_uw"));
    }

    #[test]
    fn damping_matches_the_matrix_form_of_equations_md() {
        let m = nominal();
        let (u, w, q): (f64, f64, f64) = (1.7, -0.3, 0.2);
        let d = Matrix3::new(
            1.62 * u.abs(),
            0.0,
            0.0,
            0.0,
            131.0 * w.abs() + 28.6 * u,
            0.632 * q.abs() + 5.22 * u,
            0.0,
            -3.18 * w.abs() - 24.0 * u,
            188.0 * q.abs() + 2.0 * u,
        );
        let nu = Vector3::new(u, w, q);
        assert_relative_eq!(m.damping_force(&nu), d * nu, epsilon = 1e-12);
    }

    #[test]
    fn kinematics_is_a_rotation_and_its_rate_is_the_derivative() {
        let theta = 0.37;
        let j = kinematics(theta);
        assert_relative_eq!(j * kinematics_inverse(theta), Matrix3::identity(), epsilon = 1e-14);
        assert_relative_eq!(j.determinant(), 1.0, epsilon = 1e-14);
        // Level flight at u sinks nothing; pitched nose-up at u it climbs (z decreases).
        let rates = j * Vector3::new(2.0, 0.0, 0.0);
        assert_relative_eq!(rates[1], -2.0 * theta.sin(), epsilon = 1e-14);
        let (q, h) = (0.8, 1e-6);
        let fd = (kinematics(theta + q * h) - kinematics(theta - q * h)) / (2.0 * h);
        assert_relative_eq!(kinematics_rate(theta, q), fd, epsilon = 1e-8);
    }

    #[test]
    fn kinetic_energy_decays_without_input_when_lift_terms_are_off() {
        // Pure quadratic drag dissipates; the lift/Munk terms may feed energy and are zeroed.
        let p = RemusParams {
            z_uw: 0.0,
            z_uq: 0.0,
            m_uw: 0.0,
            m_uq: 0.0,
            z_qq: 0.0,
            m_ww: 0.0,
            coriolis: false,
            ..RemusParams::default()
        };
        let m = RemusModel::new(&p, "").unwrap();
        let mut s = [0.0, 0.0, 0.0, 2.0, 0.5, 0.3];
        let mut energy = m.kinetic_energy(&s);
        for _ in 0..5000 {
            s = rk4_step(&s, 1e-3, |x| m.derivative(x, &Vector3::zeros()));
            let e = m.kinetic_energy(&s);
            assert!(e <= energy, "energy rose from {energy} to {e}");
            energy = e;
        }
        assert!(energy < 0.5 * m.kinetic_energy(&[0.0, 0.0, 0.0, 2.0, 0.5, 0.3]));
    }

    #[test]
    fn vehicle_at_rest_without_force_stays_at_rest() {
        let m = nominal();
        let s = [1.0, 5.0, 0.1, 0.0, 0.0, 0.0];
        let d = m.derivative(&s, &Vector3::zeros());
        assert_eq!(d, [0.0; 6]);
    }
}
