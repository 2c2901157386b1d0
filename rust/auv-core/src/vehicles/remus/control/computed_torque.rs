//! Computed-torque law of Paper A (EQUATIONS.md A.4, paper Eqs. 4-7):
//! `tau = M^ J^-1(eta) [eta_r'' + kv (eta_r' - eta') + kp (eta_r - eta) - J' v] + D^(v) v`.

// Channel, set and lane indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use nalgebra::Vector3;

use crate::sim::real::Real;
use crate::vehicles::remus::{RemusModel, RemusState};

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
        let (sin, cos) = state[2].sin_cos();
        let (e, e_dot) = tracking(state, (sin, cos), &Reference::of(r));
        Self {
            e: Vector3::from(e),
            e_dot: Vector3::from(e_dot),
        }
    }

    /// Euclidean norm of the six stacked errors.
    pub fn norm(&self) -> f64 {
        error_norm(&self.e.into(), &self.e_dot.into())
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
    let trig = state[2].sin_cos();
    let r = Reference::of(r);
    let (e, e_dot) = tracking(state, trig, &r);
    let gains = (&(*kp).into(), &(*kv).into());
    Vector3::from(law(&CtModel::of(model), gains, state, trig, &r, (&e, &e_dot)))
}

crate::lane_struct! {
    /// What the law reads of the controller's model: M and M^-1 (row-major) and the
    /// damping coefficients x_uu, z_ww, z_qq, z_uw, z_uq, m_ww, m_qq, m_uw, m_uq.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub regs struct CtModel<T> {
        pub mass: [T; 9],
        pub mass_inv: [T; 9],
        pub damping: [T; 9],
    }
}

impl CtModel<f64> {
    /// The terms of `model`.
    pub fn of(model: &RemusModel) -> Self {
        // Row-major from nalgebra's column-major arrays (constant indices: no checks).
        let (m, mi, p) = (
            &model.mass_matrix().data.0,
            &model.mass_inverse().data.0,
            model.params(),
        );
        let rows = |c: &[[f64; 3]; 3]| {
            [
                c[0][0], c[1][0], c[2][0], c[0][1], c[1][1], c[2][1], c[0][2], c[1][2], c[2][2],
            ]
        };
        Self {
            mass: rows(m),
            mass_inv: rows(mi),
            damping: [p.x_uu, p.z_ww, p.z_qq, p.z_uw, p.z_uq, p.m_ww, p.m_qq, p.m_uw, p.m_uq],
        }
    }
}

/// eta_r, eta_r' and eta_r'' per DOF.
#[derive(Debug, Clone, Copy)]
pub struct Reference<R> {
    /// eta_r.
    pub eta: [R; 3],
    /// eta_r'.
    pub eta_dot: [R; 3],
    /// eta_r''.
    pub eta_ddot: [R; 3],
}

impl Reference<f64> {
    fn of(r: &EtaReference) -> Self {
        Self {
            eta: r.eta.into(),
            eta_dot: r.eta_dot.into(),
            eta_ddot: r.eta_ddot.into(),
        }
    }
}

/// J(theta) row-major from (sin, cos) of the pitch: [c, s, 0; -s, c, 0; 0, 0, 1].
#[inline(always)]
pub fn kinematics_of<R: Real>((s, c): (R, R)) -> [R; 9] {
    let (zero, one) = (s.splat(0.0), s.splat(1.0));
    [c, s, zero, -s, c, zero, zero, zero, one]
}

/// (e, e') of `state` relative to `r`, with `trig` = (sin, cos) of the pitch. Products
/// are nalgebra's, in its order: `(A x)_i = (A_i0 x_0 + A_i1 x_1) + A_i2 x_2`.
#[inline(always)]
pub fn tracking<R: Real>(state: &[R; 6], trig: (R, R), r: &Reference<R>) -> ([R; 3], [R; 3]) {
    let j = kinematics_of(trig);
    let nu = [state[3], state[4], state[5]];
    let (mut e, mut e_dot) = ([state[0]; 3], [state[0]; 3]);
    for i in 0..3 {
        let eta_dot = j[3 * i] * nu[0] + j[3 * i + 1] * nu[1] + j[3 * i + 2] * nu[2];
        e[i] = r.eta[i] - state[i];
        e_dot[i] = r.eta_dot[i] - eta_dot;
    }
    (e, e_dot)
}

/// |[e, e']| as nalgebra's `(e.norm_squared() + e_dot.norm_squared()).sqrt()`.
#[inline(always)]
pub fn error_norm<R: Real>(e: &[R; 3], e_dot: &[R; 3]) -> R {
    let zero = e[0].splat(0.0);
    let norm_e = zero + (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    let norm_e_dot = zero + (e_dot[0] * e_dot[0] + e_dot[1] * e_dot[1] + e_dot[2] * e_dot[2]);
    (norm_e + norm_e_dot).sqrt()
}

/// Paper A's law `M J^-1 (eta_r'' + kv e' + kp e - J' v) + D(v) v` for the errors
/// `(e, e')` of `tracking` (no Coriolis term: Paper A's design model has none).
#[inline(always)]
pub fn law<R: Real>(
    m: &CtModel<R>,
    (kp, kv): (&[R; 3], &[R; 3]),
    state: &[R; 6],
    trig: (R, R),
    r: &Reference<R>,
    (e, e_dot): (&[R; 3], &[R; 3]),
) -> [R; 3] {
    let (s, c) = trig;
    let (u, w, q) = (state[3], state[4], state[5]);
    let zero = s.splat(0.0);
    let j = kinematics_of(trig);
    // dJ/dt = q dJ/dtheta, element by element as nalgebra's `matrix * q`.
    let jr = [
        -s * q,
        c * q,
        zero * q,
        -c * q,
        -s * q,
        zero * q,
        zero * q,
        zero * q,
        zero * q,
    ];
    let mut accel = [zero; 3];
    for i in 0..3 {
        let jr_nu = jr[3 * i] * u + jr[3 * i + 1] * w + jr[3 * i + 2] * q;
        accel[i] = r.eta_ddot[i] + kv[i] * e_dot[i] + kp[i] * e[i] - jr_nu;
    }
    // J^-1 = J^T: column i of J.
    let mut body = [zero; 3];
    for i in 0..3 {
        body[i] = j[i] * accel[0] + j[3 + i] * accel[1] + j[6 + i] * accel[2];
    }
    let d = &m.damping;
    let (au, aw, aq) = (u.abs(), w.abs(), q.abs());
    let damping = [
        -d[0] * au * u,
        -d[1] * aw * w - d[2] * aq * q - d[3] * u * w - d[4] * u * q,
        -d[5] * aw * w - d[6] * aq * q - d[7] * u * w - d[8] * u * q,
    ];
    let mut tau = [zero; 3];
    for i in 0..3 {
        tau[i] = m.mass[3 * i] * body[0] + m.mass[3 * i + 1] * body[1] + m.mass[3 * i + 2] * body[2] + damping[i];
    }
    tau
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
