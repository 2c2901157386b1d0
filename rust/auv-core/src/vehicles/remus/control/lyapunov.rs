//! The continuous Lyapunov equation A^T P + P A = -Q for the 2x2 error dynamics
//! of a PD-type loop, solved in Kronecker form.

use nalgebra::{Matrix2, Matrix4, Vector4};

use crate::error::{CoreError, CoreResult};

/// A = [0 1; -kp -kv]: the closed-loop error dynamics e'' + kv e' + kp e = 0.
pub fn error_dynamics(kp: f64, kv: f64) -> Matrix2<f64> {
    Matrix2::new(0.0, 1.0, -kp, -kv)
}

/// Solves A^T P + P A = -Q; P is symmetric positive definite when A is Hurwitz.
pub fn solve(a: &Matrix2<f64>, q: &Matrix2<f64>) -> CoreResult<Matrix2<f64>> {
    let at = a.transpose();
    // vec(A^T P + P A) = (I (x) A^T + A^T (x) I) vec(P) for column-major vec.
    let mut k = Matrix4::zeros();
    for i in 0..2 {
        for j in 0..2 {
            for r in 0..2 {
                for c in 0..2 {
                    let ident = |x: usize, y: usize| if x == y { 1.0 } else { 0.0 };
                    k[(2 * i + r, 2 * j + c)] += ident(i, j) * at[(r, c)] + at[(i, j)] * ident(r, c);
                }
            }
        }
    }
    let rhs = -Vector4::new(q[(0, 0)], q[(1, 0)], q[(0, 1)], q[(1, 1)]);
    let p = k.lu().solve(&rhs).ok_or_else(|| {
        CoreError::config(
            "controller.q",
            "the Lyapunov equation has no unique solution for these gains",
        )
    })?;
    let p = Matrix2::new(p[0], p[2], p[1], p[3]);
    Ok((p + p.transpose()) * 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn paper_a_gains_give_the_documented_p() {
        let a = error_dynamics(10.0, 10.0);
        let q = Matrix2::new(500.0, 0.0, 0.0, 500.0);
        let p = solve(&a, &q).unwrap();
        assert_relative_eq!(p, Matrix2::new(525.0, 25.0, 25.0, 27.5), epsilon = 1e-9);
        assert_relative_eq!(a.transpose() * p + p * a, -q, epsilon = 1e-9);
    }

    #[test]
    fn solution_satisfies_the_equation_for_other_gains() {
        let a = error_dynamics(3.0, 7.5);
        let q = Matrix2::new(2.0, 0.0, 0.0, 9.0);
        let p = solve(&a, &q).unwrap();
        assert_relative_eq!(a.transpose() * p + p * a, -q, epsilon = 1e-9);
        assert!(p.symmetric_eigenvalues().iter().all(|&l| l > 0.0));
    }
}
