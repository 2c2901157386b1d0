//! Paper A's adaptive fuzzy dead-zone compensator (EQUATIONS.md A.4 Example 3,
//! paper Eqs. 9, 18-19): `tau_f,i = b^+_i X+(tau_c,i) + b^-_i X-(tau_c,i)` with the
//! e-modification law `b^'_i = Gamma2 [sigma_i X(tau_c,i) - kappa |E| b^_i]`.

// Channel, set and lane indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Vector3};

use crate::sim::lane_exp::LaneExp;
use crate::sim::real::{Lanes, One, Real};

crate::lane_struct! {
    /// Break-point estimates of the compensator.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct DeadZoneCompensator<T = f64> {
        pub(super) gamma: T,
        pub(super) kappa: T,
        pub(super) sigma_dz: T,
        pub(super) channelwise: bool,
        /// Per DOF, [P01, P11] of that DOF's Lyapunov solution: R_j = P01 e_j + P11 e_j'.
        pub(super) pb: [[T; 2]; 3],
        pub(super) b_plus: [T; 3],
        pub(super) b_minus: [T; 3],
    }
}

/// What the compensator reads of the tracking at one update: the designed command,
/// the per-DOF errors, the norm of all six, and J(theta) M^-1 (row-major), which maps
/// a force error into eta''.
#[derive(Debug, Clone, Copy)]
pub struct DeadZoneInputs<R> {
    /// tau_c.
    pub tau_c: [R; 3],
    /// e.
    pub e: [R; 3],
    /// e'.
    pub e_dot: [R; 3],
    /// |[e, e']|.
    pub error_norm: R,
    /// J M^-1.
    pub jm: [R; 9],
}

impl DeadZoneCompensator {
    /// A compensator with zero estimates.
    pub fn new(gamma: f64, kappa: f64, sigma_dz: f64, channelwise: bool, pb: [[f64; 2]; 3]) -> Self {
        Self {
            gamma,
            kappa,
            sigma_dz,
            channelwise,
            pb,
            b_plus: [0.0; 3],
            b_minus: [0.0; 3],
        }
    }

    /// Zeroes the estimates.
    pub fn reset(&mut self) {
        self.b_plus = [0.0; 3];
        self.b_minus = [0.0; 3];
    }

    /// The compensation for designed command `tau_c`, then one forward-Euler step
    /// of `dt` of the adaptive law on every channel not `frozen` (anti-windup).
    /// `e`, `e_dot`: per-DOF tracking errors; `error_norm`: norm of all six; `jm`:
    /// J(theta) M^-1, which maps a force error into eta''.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        tau_c: &Vector3<f64>,
        e: &Vector3<f64>,
        e_dot: &Vector3<f64>,
        error_norm: f64,
        jm: &Matrix3<f64>,
        dt: f64,
        frozen: [bool; 3],
    ) -> Vector3<f64> {
        let x = DeadZoneInputs {
            tau_c: [tau_c[0], tau_c[1], tau_c[2]],
            e: [e[0], e[1], e[2]],
            e_dot: [e_dot[0], e_dot[1], e_dot[2]],
            error_norm,
            jm: std::array::from_fn(|k| jm[(k / 3, k % 3)]),
        };
        Vector3::from(self.step(One, &x, dt, frozen, true, LaneExp::Libm))
    }

    /// Current estimates (b^-, b^+).
    pub fn estimates(&self) -> ([f64; 3], [f64; 3]) {
        (self.b_minus, self.b_plus)
    }
}

impl<T> DeadZoneCompensator<T> {
    /// [`DeadZoneCompensator::update`] for one env or a lane group: the estimates
    /// advance only in the lanes of `due`. Returns tau_f.
    #[inline(always)]
    pub(crate) fn step<L: Lanes<Store = T>>(
        &mut self,
        cx: L,
        x: &DeadZoneInputs<L::R>,
        dt: L::R,
        frozen: [<L::R as Real>::Mask; 3],
        due: <L::R as Real>::Mask,
        exp: LaneExp,
    ) -> [L::R; 3] {
        let zero = cx.splat(0.0);
        let (e, e_dot, jm) = (&x.e, &x.e_dot, &x.jm);
        let mut r = [zero; 3];
        for j in 0..3 {
            r[j] = cx.load(&self.pb[j][0]) * e[j] + cx.load(&self.pb[j][1]) * e_dot[j];
        }
        // sigma = (J M^-1)^T R, or R channelwise.
        let mut sigma = r;
        if !self.channelwise {
            for i in 0..3 {
                sigma[i] = jm[i] * r[0] + jm[3 + i] * r[1] + jm[6 + i] * r[2];
            }
        }
        let width = cx.load(&self.sigma_dz);
        let mut decay = [zero; 3];
        for i in 0..3 {
            // (-tau) / width is -(tau / width) exactly: one division serves both sides.
            decay[i] = exponent(x.tau_c[i], width);
        }
        L::R::exp_each(&mut decay, exp);
        let (gamma, leak) = (cx.load(&self.gamma), cx.load(&self.kappa) * x.error_norm);
        let mut tau_f = [zero; 3];
        for i in 0..3 {
            let tau = x.tau_c[i];
            let (xp, xm) = one_sided(tau, decay[i]);
            let (bp, bm) = (cx.load(&self.b_plus[i]), cx.load(&self.b_minus[i]));
            tau_f[i] = bp * xp + bm * xm;
            let bp_new = L::R::select(frozen[i], bp, bp + dt * gamma * (sigma[i] * xp - leak * bp));
            let bm_new = L::R::select(frozen[i], bm, bm + dt * gamma * (sigma[i] * xm - leak * bm));
            cx.store(&mut self.b_plus[i], L::R::select(due, bp_new, bp));
            cx.store(&mut self.b_minus[i], L::R::select(due, bm_new, bm));
        }
        tau_f
    }
}

/// X+(tau) = 1 - exp(-tau/sigma) for tau > 0 and X-(tau) = 1 - exp(tau/sigma) for tau < 0.
pub fn memberships(tau: f64, sigma: f64) -> (f64, f64) {
    one_sided(tau, exponent(tau, sigma).exp())
}

/// -|tau| / sigma, the exponent of both memberships ((-tau) / sigma is -(tau / sigma)
/// exactly: one division serves both sides).
#[inline(always)]
fn exponent<R: Real>(tau: R, sigma: R) -> R {
    let ratio = tau / sigma;
    R::select(tau.gt(tau.splat(0.0)), -ratio, ratio)
}

/// (X+, X-) from `decay` = exp of [`exponent`]: one-sided, zero at 0 and for NaN.
#[inline(always)]
fn one_sided<R: Real>(tau: R, decay: R) -> (R, R) {
    let (zero, one) = (tau.splat(0.0), tau.splat(1.0));
    (
        R::select(tau.gt(zero), one - decay, zero),
        R::select(tau.lt(zero), one - decay, zero),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memberships_are_one_sided_and_saturate() {
        assert_eq!(memberships(0.0, 0.1), (0.0, 0.0));
        let (p, m) = memberships(5.0, 0.1);
        assert!(m == 0.0 && (p - 1.0).abs() < 1e-12);
        let (p, m) = memberships(-0.1, 0.1);
        assert!(p == 0.0 && (m - (1.0 - (-1.0f64).exp())).abs() < 1e-12);
    }

    #[test]
    fn estimates_leak_to_zero_without_error_signal() {
        let mut c = DeadZoneCompensator::new(250.0, 0.2, 0.1, false, [[25.0, 27.5]; 3]);
        c.b_plus = [1.0; 3];
        for _ in 0..1000 {
            // Errors whose R vanishes (e' = -25/27.5 e) but whose norm drives the leak.
            let e = Vector3::new(1.0, 1.0, 1.0);
            let ed = -e * (25.0 / 27.5);
            c.update(
                &Vector3::new(1.0, 1.0, 1.0),
                &e,
                &ed,
                2.0,
                &Matrix3::identity(),
                1e-3,
                [false; 3],
            );
        }
        assert!(c.b_plus.iter().all(|b| b.abs() < 1e-3));
    }
}
