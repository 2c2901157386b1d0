//! Paper A's adaptive fuzzy dead-zone compensator (EQUATIONS.md A.4 Example 3,
//! paper Eqs. 9, 18-19): `tau_f,i = b^+_i X+(tau_c,i) + b^-_i X-(tau_c,i)` with the
//! e-modification law `b^'_i = Gamma2 [sigma_i X(tau_c,i) - kappa |E| b^_i]`.

use nalgebra::{Matrix3, Vector3};

/// Break-point estimates of the compensator.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DeadZoneCompensator {
    pub(super) gamma: f64,
    pub(super) kappa: f64,
    pub(super) sigma_dz: f64,
    pub(super) channelwise: bool,
    /// Per DOF, [P01, P11] of that DOF's Lyapunov solution: R_j = P01 e_j + P11 e_j'.
    pub(super) pb: [[f64; 2]; 3],
    pub(super) b_plus: [f64; 3],
    pub(super) b_minus: [f64; 3],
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
        let r = Vector3::from_fn(|j, _| self.pb[j][0] * e[j] + self.pb[j][1] * e_dot[j]);
        let sigma = if self.channelwise { r } else { jm.transpose() * r };
        let mut tau_f = Vector3::zeros();
        for i in 0..3 {
            let (xp, xm) = memberships(tau_c[i], self.sigma_dz);
            tau_f[i] = self.b_plus[i] * xp + self.b_minus[i] * xm;
            if frozen[i] {
                continue;
            }
            let leak = self.kappa * error_norm;
            self.b_plus[i] += dt * self.gamma * (sigma[i] * xp - leak * self.b_plus[i]);
            self.b_minus[i] += dt * self.gamma * (sigma[i] * xm - leak * self.b_minus[i]);
        }
        tau_f
    }

    /// Current estimates (b^-, b^+).
    pub fn estimates(&self) -> ([f64; 3], [f64; 3]) {
        (self.b_minus, self.b_plus)
    }
}

/// X+(tau) = 1 - exp(-tau/sigma) for tau > 0 and X-(tau) = 1 - exp(tau/sigma) for tau < 0.
pub fn memberships(tau: f64, sigma: f64) -> (f64, f64) {
    if tau > 0.0 {
        (1.0 - (-tau / sigma).exp(), 0.0)
    } else if tau < 0.0 {
        (0.0, 1.0 - (tau / sigma).exp())
    } else {
        (0.0, 0.0)
    }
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
