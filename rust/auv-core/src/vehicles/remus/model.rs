//! The REMUS vertical-plane equations of motion (EQUATIONS.md A.1 and A.3):
//! `M v' + D(v) v = tau + tau_d + c(v)`, `eta' = J(theta) v`, with
//! eta = [x, z, theta] (NED, z down, theta nose-up) and v = [u, w, q].

use nalgebra::{Matrix3, Vector3};

use super::params::RemusParams;
use crate::error::{CoreError, CoreResult};
use crate::integrate::VectorField;
use crate::sim::real::Real;

/// Plant state [x, z, theta, u, w, q] in m, m, rad, m/s, m/s, rad/s.
pub type RemusState = [f64; 6];

/// A validated REMUS model with its mass matrix factored once.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RemusModel {
    params: RemusParams,
    mass: Matrix3<f64>,
    mass_inv: Matrix3<f64>,
    pub(super) fast: FastCoefficients,
}

/// The model flattened for the physics hot path: M^-1 keeps M's block structure
/// (surge decoupled), and the Coriolis terms are zero coefficients when switched off.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct FastCoefficients {
    pub(super) i11: f64,
    pub(super) i22: f64,
    pub(super) i23: f64,
    pub(super) i32: f64,
    pub(super) i33: f64,
    /// X_wq - m, or 0 without Coriolis.
    pub(super) cor_wq: f64,
    /// X_qq, or 0 without Coriolis.
    pub(super) cor_qq: f64,
    /// m, or 0 without Coriolis.
    pub(super) cor_uq: f64,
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
        let on = if params.coriolis { 1.0 } else { 0.0 };
        let fast = FastCoefficients {
            i11: mass_inv[(0, 0)],
            i22: mass_inv[(1, 1)],
            i23: mass_inv[(1, 2)],
            i32: mass_inv[(2, 1)],
            i33: mass_inv[(2, 2)],
            cor_wq: on * (params.x_wq - params.mass),
            cor_qq: on * params.x_qq,
            cor_uq: on * params.mass,
        };
        Ok(Self {
            params: *params,
            mass,
            mass_inv,
            fast,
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
        let (sin, cos) = state[2].sin_cos();
        self.derivative_with_trig(state, force, sin, cos)
    }

    /// [`derivative`](Self::derivative) with sin(theta) and cos(theta) supplied by the
    /// caller (the generic [`derivative`] of this model).
    pub fn derivative_with_trig(&self, state: &RemusState, force: &Vector3<f64>, sin: f64, cos: f64) -> RemusState {
        derivative(&self.coefficients(), state, &[force[0], force[1], force[2]], sin, cos)
    }

    /// The coefficients [`derivative`] reads.
    #[inline(always)]
    pub fn coefficients(&self) -> RemusCoefficients<f64> {
        let (p, k) = (&self.params, &self.fast);
        RemusCoefficients {
            x_uu: p.x_uu,
            z_ww: p.z_ww,
            z_qq: p.z_qq,
            z_uw: p.z_uw,
            z_uq: p.z_uq,
            m_ww: p.m_ww,
            m_qq: p.m_qq,
            m_uw: p.m_uw,
            m_uq: p.m_uq,
            i11: k.i11,
            i22: k.i22,
            i23: k.i23,
            i32: k.i32,
            i33: k.i33,
            cor_wq: k.cor_wq,
            cor_qq: k.cor_qq,
            cor_uq: k.cor_uq,
        }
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

crate::lane_struct! {
    /// What the hot-path derivative reads of a model: the damping coefficients, M^-1
    /// (which keeps M's block structure: surge decoupled) and the Coriolis terms (zero
    /// coefficients when switched off).
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub regs struct RemusCoefficients<T> {
        pub x_uu: T,
        pub z_ww: T,
        pub z_qq: T,
        pub z_uw: T,
        pub z_uq: T,
        pub m_ww: T,
        pub m_qq: T,
        pub m_uw: T,
        pub m_uq: T,
        pub i11: T,
        pub i22: T,
        pub i23: T,
        pub i32: T,
        pub i33: T,
        /// X_wq - m, or 0 without Coriolis.
        pub cor_wq: T,
        /// X_qq, or 0 without Coriolis.
        pub cor_qq: T,
        /// m, or 0 without Coriolis.
        pub cor_uq: T,
    }
}

/// Time derivative of the state [x, z, theta, u, w, q] under `force` (tau + tau_d,
/// held over the step) with sin(theta) and cos(theta) supplied by the caller; written
/// out in scalars because it is the innermost loop of every step.
#[inline(always)]
pub fn derivative<R: Real>(k: &RemusCoefficients<R>, state: &[R; 6], force: &[R; 3], sin: R, cos: R) -> [R; 6] {
    let (u, w, q) = (state[3], state[4], state[5]);
    let (uu, ww, qq) = (u.abs() * u, w.abs() * w, q.abs() * q);
    // Right-hand side: force - D(v) v + c(v).
    let f1 = force[0] + k.x_uu * uu + k.cor_wq * w * q + k.cor_qq * q * q;
    let f2 = force[1] + k.z_ww * ww + k.z_qq * qq + k.z_uw * u * w + k.z_uq * u * q + k.cor_uq * u * q;
    let f3 = force[2] + k.m_ww * ww + k.m_qq * qq + k.m_uw * u * w + k.m_uq * u * q;
    [
        cos * u + sin * w,
        -sin * u + cos * w,
        q,
        k.i11 * f1,
        k.i22 * f2 + k.i23 * f3,
        k.i32 * f2 + k.i33 * f3,
    ]
}

/// sin and cos of `theta0 + delta` from those of `theta0`. An RK4 stage moves theta
/// by q h / 2 (about 1e-5 rad at 1 ms), where the angle-addition formula with short
/// Taylor series is exact to rounding and about 10x cheaper than libm's sin and cos;
/// the exact pair where the step is zero, libm where it is large (|d| > 1e-3, rare).
#[inline(always)]
pub fn rotate_trig<R: Real>(sin0: R, cos0: R, theta0: R, theta: R) -> (R, R) {
    let d = theta - theta0;
    // Truncation errors below d^7 / 5040 < 2e-25.
    let (one, d2) = (d.splat(1.0), d * d);
    let sd = d * (one - d2 / 6.0 * (one - d2 / 20.0));
    let cd = one - d2 / 2.0 * (one - d2 / 12.0 * (one - d2 / 30.0));
    let zero = d.is_zero();
    let s = R::select(zero, sin0, sin0 * cd + cos0 * sd);
    let c = R::select(zero, cos0, cos0 * cd - sin0 * sd);
    if d.any_abs_above(1e-3) {
        let large = d.abs().gt(d.splat(1e-3));
        let (ls, lc) = theta.sin_cos();
        return (R::select(large, ls, s), R::select(large, lc, c));
    }
    (s, c)
}

/// The REMUS equations at one RK4 step: the force held over it and the trig of the
/// step's start pitch, from which every stage's trig follows by [`rotate_trig`].
pub struct RemusField<'a, R> {
    /// The model.
    pub k: &'a RemusCoefficients<R>,
    /// The force held over the step.
    pub force: [R; 3],
    /// sin and cos of `theta0`.
    pub trig0: (R, R),
    /// The pitch at the step's start.
    pub theta0: R,
}

impl<R: Real> VectorField<R, 6> for RemusField<'_, R> {
    #[inline(always)]
    fn derivative(&self, x: &[R; 6]) -> [R; 6] {
        let (sin, cos) = rotate_trig(self.trig0.0, self.trig0.1, self.theta0, x[2]);
        derivative(self.k, x, &self.force, sin, cos)
    }
    /// At the start the pitch is `theta0`, where [`rotate_trig`] returns the carried
    /// pair (d = 0) for every finite pitch; a non-finite one diverges either way.
    #[inline(always)]
    fn at_start(&self, x: &[R; 6]) -> [R; 6] {
        derivative(self.k, x, &self.force, self.trig0.0, self.trig0.1)
    }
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
    fn scalar_hot_path_matches_the_matrix_form() {
        for coriolis in [false, true] {
            let m = RemusModel::new(
                &RemusParams {
                    coriolis,
                    ..RemusParams::default()
                },
                "",
            )
            .unwrap();
            let s = [1.0, 2.0, 0.3, 1.7, -0.4, 0.25];
            let f = Vector3::new(3.0, -20.0, 4.0);
            let nu = Vector3::new(s[3], s[4], s[5]);
            let acc = m.mass_inverse() * (f - m.damping_force(&nu) + m.coriolis_force(&nu));
            let eta = kinematics(s[2]) * nu;
            let d = m.derivative(&s, &f);
            for i in 0..3 {
                assert_relative_eq!(d[i], eta[i], epsilon = 1e-14);
                assert_relative_eq!(d[3 + i], acc[i], epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn rotated_trig_matches_libm_to_rounding() {
        for &theta0 in &[0.0, 0.3, -1.1, 3.0] {
            let (s0, c0) = f64::sin_cos(theta0);
            for &d in &[1e-9, -3e-6, 2e-5, 9e-4, -9.9e-4, 0.5] {
                let (s, c) = rotate_trig(s0, c0, theta0, theta0 + d);
                let (se, ce) = (theta0 + d).sin_cos();
                assert!(
                    (s - se).abs() < 4e-16 && (c - ce).abs() < 4e-16,
                    "theta0 {theta0} d {d}"
                );
            }
        }
    }

    #[test]
    fn vehicle_at_rest_without_force_stays_at_rest() {
        let m = nominal();
        let s = [1.0, 5.0, 0.1, 0.0, 0.0, 0.0];
        let d = m.derivative(&s, &Vector3::zeros());
        assert_eq!(d, [0.0; 6]);
    }
}
