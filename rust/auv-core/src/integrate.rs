//! Fixed-step explicit integration, written once for one env (`f64`) and for lanes
//! ([`Real`]).

use crate::sim::real::Real;

/// The right-hand side `x' = f(x)` of an autonomous system of `N` states.
pub trait VectorField<R, const N: usize> {
    /// f(x).
    fn derivative(&self, x: &[R; N]) -> [R; N];
    /// f at the step's start state (the same as `derivative`; a field may reuse what
    /// it knows of that state, such as carried trigonometry).
    #[inline(always)]
    fn at_start(&self, x: &[R; N]) -> [R; N] {
        self.derivative(x)
    }
}

/// One classical 4th-order Runge-Kutta step of `x' = f(x)` with step `h`.
///
/// The right-hand side is autonomous on purpose: callers hold time-varying inputs
/// (zero-order-held forces, a disturbance sample) constant over the step, which is
/// exactly how the papers integrate their plants.
#[inline(always)]
pub fn rk4<R: Real, F: VectorField<R, N>, const N: usize>(f: &F, x: &[R; N], h: R) -> [R; N] {
    let half = h * 0.5;
    let k1 = f.at_start(x);
    let k2 = f.derivative(&axpy(x, half, &k1));
    let k3 = f.derivative(&axpy(x, half, &k2));
    let k4 = f.derivative(&axpy(x, h, &k3));
    let sixth = h / 6.0;
    let mut out = *x;
    for i in 0..N {
        out[i] = x[i] + sixth * (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]);
    }
    out
}

/// [`rk4`] of a closure, for one env.
pub fn rk4_step<const N: usize>(x: &[f64; N], h: f64, f: impl Fn(&[f64; N]) -> [f64; N]) -> [f64; N] {
    struct Closure<F>(F);
    impl<F: Fn(&[f64; N]) -> [f64; N], const N: usize> VectorField<f64, N> for Closure<F> {
        #[inline(always)]
        fn derivative(&self, x: &[f64; N]) -> [f64; N] {
            (self.0)(x)
        }
    }
    rk4(&Closure(f), x, h)
}

/// `x + a * y`, element-wise.
#[inline(always)]
pub fn axpy<R: Real, const N: usize>(x: &[R; N], a: R, y: &[R; N]) -> [R; N] {
    let mut out = *x;
    for i in 0..N {
        out[i] = x[i] + a * y[i];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Global error at t = 1 of the damped oscillator x'' + 2*zeta*w*x' + w^2 x = 0.
    fn oscillator_error(h: f64) -> f64 {
        let (w, zeta) = (3.0_f64, 0.2_f64);
        let steps = (1.0 / h).round() as usize;
        let mut x = [1.0, 0.0];
        for _ in 0..steps {
            x = rk4_step(&x, h, |s| [s[1], -2.0 * zeta * w * s[1] - w * w * s[0]]);
        }
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let exact = (-zeta * w).exp() * ((wd).cos() + zeta * w / wd * (wd).sin());
        (x[0] - exact).abs()
    }

    #[test]
    fn rk4_converges_with_fourth_order() {
        let coarse = oscillator_error(0.02);
        let fine = oscillator_error(0.01);
        let order = (coarse / fine).log2();
        assert!((order - 4.0).abs() < 0.15, "observed order {order}");
    }

    #[test]
    fn rk4_is_exact_for_cubic_polynomials_in_time() {
        // x' = [1, 2t, 3t^2] in augmented autonomous form; RK4 integrates cubics exactly.
        let mut x = [0.0_f64, 0.0, 0.0];
        for _ in 0..10 {
            x = rk4_step(&x, 0.1, |s| [1.0, 2.0 * s[0], 3.0 * s[0] * s[0]]);
        }
        approx::assert_relative_eq!(x[1], 1.0, epsilon = 1e-12);
        approx::assert_relative_eq!(x[2], 1.0, epsilon = 1e-12);
    }
}
