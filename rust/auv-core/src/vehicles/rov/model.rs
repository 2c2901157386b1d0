//! The 4-DOF ROV equations of motion (EQUATIONS.md B.1): `M v' + k(v) + h(v) + d = tau`,
//! `x' = J(psi) v`, with x = [x, y, z, psi] (inertial) and v = [v_x, v_y, v_z, w_z] (body).
//! Also the inertial-frame quantities (B.1 Eq. 8) the decentralized controllers use.

// Channel, set and lane indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use super::params::RovParams;
use crate::config::{check_non_negative, check_positive};
use crate::error::CoreResult;
use crate::integrate::VectorField;
use crate::sim::real::Real;

/// Plant state [x, y, z, psi, v_x, v_y, v_z, w_z] in m, m, m, rad, m/s, m/s, m/s, rad/s.
pub type RovState = [f64; 8];

/// A validated ROV model.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RovModel {
    params: RovParams,
}

impl RovModel {
    /// Builds the model, rejecting non-positive masses, negative damping and non-finite values.
    pub fn new(params: &RovParams, field_prefix: &str) -> CoreResult<Self> {
        check_positive(&format!("{field_prefix}mass"), &params.mass)?;
        check_non_negative(&format!("{field_prefix}quadratic_damping"), &params.quadratic_damping)?;
        check_non_negative(&format!("{field_prefix}linear_damping"), &params.linear_damping)?;
        Ok(Self { params: *params })
    }

    /// The coefficients this model was built from.
    pub fn params(&self) -> &RovParams {
        &self.params
    }

    /// Time derivative of the state under the body-frame force `force` = tau - d,
    /// held constant over the step.
    pub fn derivative(&self, s: &RovState, force: &[f64; 4]) -> RovState {
        derivative(&self.coefficients(), s, force)
    }

    /// The coefficients [`derivative`] reads.
    #[inline(always)]
    pub fn coefficients(&self) -> RovCoefficients<f64> {
        RovCoefficients::of(&self.params)
    }
}

crate::lane_struct! {
    /// What the derivative reads of a model: the diagonal of M, the damping and
    /// whether the Coriolis terms are on (1.0) or off (0.0).
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub regs struct RovCoefficients<T> {
        pub mass: [T; 4],
        pub linear: [T; 4],
        pub quadratic: [T; 4],
        pub coriolis: T,
    }
}

impl RovCoefficients<f64> {
    /// The coefficients of parameters `p`.
    #[inline(always)]
    pub fn of(p: &RovParams) -> Self {
        Self {
            mass: p.mass,
            linear: p.linear_damping,
            quadratic: p.quadratic_damping,
            coriolis: if p.coriolis { 1.0 } else { 0.0 },
        }
    }
}

/// x' = J(psi) v, M v' = force - k(v) - h(v), for a body-frame force held over the step.
#[inline(always)]
pub fn derivative<R: Real>(c: &RovCoefficients<R>, s: &[R; 8], force: &[R; 4]) -> [R; 8] {
    let v = [s[4], s[5], s[6], s[7]];
    let xd = rotate_z(s[3].sin_cos(), &v);
    let (k, h) = (coriolis_of(c, &v), damping_of(c, &v));
    let mut a = [v[0]; 4];
    for i in 0..4 {
        a[i] = (force[i] - k[i] - h[i]) / c.mass[i];
    }
    [xd[0], xd[1], xd[2], xd[3], a[0], a[1], a[2], a[3]]
}

/// J(psi) a with (sin, cos) of psi: body frame to inertial (z and yaw pass through).
#[inline(always)]
pub fn rotate_z<R: Real>((s, c): (R, R), a: &[R; 4]) -> [R; 4] {
    [c * a[0] - s * a[1], s * a[0] + c * a[1], a[2], a[3]]
}

/// h(v): linear plus quadratic damping, as a left-hand-side force.
#[inline(always)]
pub fn damping_of<R: Real>(c: &RovCoefficients<R>, v: &[R; 4]) -> [R; 4] {
    let mut h = *v;
    for i in 0..4 {
        h[i] = c.linear[i] * v[i] + c.quadratic[i] * v[i] * v[i].abs();
    }
    h
}

/// k(v) = C(v) v for a diagonal M (B.1), as a left-hand-side force; zero when off.
#[inline(always)]
pub fn coriolis_of<R: Real>(c: &RovCoefficients<R>, v: &[R; 4]) -> [R; 4] {
    let zero = v[0].splat(0.0);
    let [m1, m2, _, _] = c.mass;
    let on = c.coriolis.gt(zero);
    [
        R::select(on, -m2 * v[1] * v[3], zero),
        R::select(on, m1 * v[0] * v[3], zero),
        zero,
        R::select(on, (m2 - m1) * v[0] * v[1], zero),
    ]
}

/// The ROV equations under a force held over one step.
pub struct RovField<'a, R> {
    /// The model.
    pub c: &'a RovCoefficients<R>,
    /// tau - d.
    pub force: [R; 4],
}

impl<R: Real> VectorField<R, 8> for RovField<'_, R> {
    #[inline(always)]
    fn derivative(&self, x: &[R; 8]) -> [R; 8] {
        derivative(self.c, x, &self.force)
    }
}

/// [v_x, v_y, v_z, w_z] of a state.
pub fn body_velocity(s: &RovState) -> [f64; 4] {
    [s[4], s[5], s[6], s[7]]
}

/// [x, y, z, psi] of a state.
pub fn pose(s: &RovState) -> [f64; 4] {
    [s[0], s[1], s[2], s[3]]
}

/// J(psi) a: body-frame vector to inertial frame (rotation about z; z and yaw pass through).
pub fn body_to_inertial(psi: f64, a: &[f64; 4]) -> [f64; 4] {
    rotate_z(psi.sin_cos(), a)
}

/// J(psi)^T a = J^-1 a: inertial-frame vector to body frame.
pub fn inertial_to_body(psi: f64, a: &[f64; 4]) -> [f64; 4] {
    let (s, c) = psi.sin_cos();
    [c * a[0] + s * a[1], -s * a[0] + c * a[1], a[2], a[3]]
}

/// h(v): linear plus quadratic damping, as a left-hand-side force.
pub fn damping(p: &RovParams, v: &[f64; 4]) -> [f64; 4] {
    damping_of(&RovCoefficients::of(p), v)
}

/// k(v) = C(v) v for a diagonal M (B.1), as a left-hand-side force; zero when off.
pub fn coriolis(p: &RovParams, v: &[f64; 4]) -> [f64; 4] {
    coriolis_of(&RovCoefficients::of(p), v)
}

/// The decentralized inertial-frame model of B.1 Eq. 8-9 at one instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InertialForm {
    /// Diagonal of M_bar = J^-T M J^-1 (off-diagonal terms go to the disturbance).
    pub mass: [f64; 4],
    /// k_bar = J^-T k + J^-T M (d/dt J^-1) x'.
    pub coriolis: [f64; 4],
    /// h_bar = J^-T h.
    pub damping: [f64; 4],
}

impl InertialForm {
    /// The inertial-frame terms of model `p` at heading `psi`, body velocity `v`.
    pub fn of(p: &RovParams, psi: f64, v: &[f64; 4]) -> Self {
        let (mass, coriolis, damping) = inertial_form(&RovCoefficients::of(p), psi.sin_cos(), v);
        Self {
            mass,
            coriolis,
            damping,
        }
    }
}

/// [`InertialForm`] (M_bar, k_bar, h_bar) of design model `c` at the heading whose
/// (sin, cos) is `trig`, body velocity `v`.
#[inline(always)]
#[allow(clippy::type_complexity)]
pub fn inertial_form<R: Real>(c: &RovCoefficients<R>, trig: (R, R), v: &[R; 4]) -> ([R; 4], [R; 4], [R; 4]) {
    let (s, co) = trig;
    let zero = s.splat(0.0);
    let [m1, m2, m3, m4] = c.mass;
    // J^-T = J. d/dt J^-1 = (dJ/dt)^T with dJ/dt = w_z dJ/dpsi.
    let xd = rotate_z(trig, v);
    let r = v[3];
    let jdot_t_xd = [r * (-s * xd[0] + co * xd[1]), r * (-co * xd[0] - s * xd[1]), zero, zero];
    let k = coriolis_of(c, v);
    let mut inner = [zero; 4];
    for i in 0..4 {
        inner[i] = k[i] + c.mass[i] * jdot_t_xd[i];
    }
    let mass = [m1 * co * co + m2 * s * s, m1 * s * s + m2 * co * co, m3, m4];
    (mass, rotate_z(trig, &inner), rotate_z(trig, &damping_of(c, v)))
}

/// `angle` wrapped to [-pi, pi).
pub fn wrap_angle(angle: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    (angle + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::CoreError;
    use crate::integrate::rk4_step;

    fn model() -> RovModel {
        RovModel::new(&RovParams::default(), "plant.").unwrap()
    }

    #[test]
    fn invalid_parameters_are_rejected_by_key_path() {
        let mut p = RovParams::default();
        p.mass[3] = 0.0;
        let err = RovModel::new(&p, "plant.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "plant.mass[3]"));
        let mut p = RovParams::default();
        p.quadratic_damping[1] = f64::NAN;
        let err = RovModel::new(&p, "plant.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "plant.quadratic_damping[1]"));
    }

    #[test]
    fn kinematics_round_trip_and_coriolis_does_no_work() {
        let a = [0.3, -1.2, 0.5, 0.2];
        let b = inertial_to_body(0.7, &body_to_inertial(0.7, &a));
        for i in 0..4 {
            assert!((a[i] - b[i]).abs() < 1e-15);
        }
        let p = RovParams {
            mass: [80.0, 95.0, 100.0, 8.0],
            ..RovParams::default()
        };
        let v = [0.4, -0.3, 0.1, 0.25];
        let k = coriolis(&p, &v);
        let power: f64 = (0..4).map(|i| k[i] * v[i]).sum();
        assert!(power.abs() < 1e-12);
    }

    #[test]
    fn free_motion_conserves_energy_without_damping() {
        // With h = 0 and a skew-symmetric C, kinetic energy is constant.
        let p = RovParams {
            mass: [80.0, 120.0, 100.0, 8.0],
            quadratic_damping: [0.0; 4],
            ..RovParams::default()
        };
        let m = RovModel::new(&p, "").unwrap();
        let energy = |s: &RovState| (0..4).map(|i| 0.5 * p.mass[i] * s[4 + i] * s[4 + i]).sum::<f64>();
        let mut s = [0.0, 0.0, 0.0, 0.3, 0.5, -0.2, 0.1, 0.4];
        let e0 = energy(&s);
        for _ in 0..5000 {
            s = rk4_step(&s, 1e-3, |x| m.derivative(x, &[0.0; 4]));
        }
        assert!((energy(&s) - e0).abs() < 1e-9 * e0, "{} vs {e0}", energy(&s));
    }

    #[test]
    fn inertial_form_matches_the_body_frame_dynamics() {
        // M_bar x'' + k_bar + h_bar = J tau must hold exactly when m11 = m22.
        let m = model();
        let s = [1.0, 2.0, 0.5, 0.9, 0.4, -0.3, 0.2, 0.35];
        let tau = [12.0, -7.0, 3.0, 1.5];
        let ds = m.derivative(&s, &tau);
        let v = body_velocity(&s);
        // x'' = J v' + J' v, with J' v = w_z [-(s vx + c vy), c vx - s vy].
        let (sn, cs) = s[3].sin_cos();
        let vdot = [ds[4], ds[5], ds[6], ds[7]];
        let jv = body_to_inertial(s[3], &vdot);
        let xdd = [
            jv[0] + v[3] * (-sn * v[0] - cs * v[1]),
            jv[1] + v[3] * (cs * v[0] - sn * v[1]),
            jv[2],
            jv[3],
        ];
        let f = InertialForm::of(m.params(), s[3], &v);
        let tau_bar = body_to_inertial(s[3], &tau);
        for i in 0..4 {
            let lhs = f.mass[i] * xdd[i] + f.coriolis[i] + f.damping[i];
            assert!((lhs - tau_bar[i]).abs() < 1e-12, "dof {i}: {lhs} vs {}", tau_bar[i]);
        }
    }

    #[test]
    fn wrap_angle_maps_into_half_open_range() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) + std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_angle(-7.0) - (-7.0 + std::f64::consts::TAU)).abs() < 1e-12);
    }
}
