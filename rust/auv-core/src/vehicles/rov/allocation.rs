//! Thrust distribution tau = B T (B.1, paper Eq. 7) and its minimum-norm inverse
//! T = B^T (B B^T)^-1 tau (paper Eq. 17, with tau = J^T tau_bar done by the caller).

use nalgebra::{SMatrix, SVector};

use crate::error::{CoreError, CoreResult};

/// Number of thrusters.
pub const THRUSTERS: usize = 8;

/// Paper B's vectored 4 + 4 layout (EQUATIONS.md B.1, a [CHOICE]): rows X, Y, Z, N;
/// horizontal thrusters at (+-0.3, +-0.2) m pointed at +-45 / +-135 degrees.
pub fn default_matrix() -> [[f64; THRUSTERS]; 4] {
    let (a, l) = (std::f64::consts::FRAC_1_SQRT_2, 0.353_553_390_593_273_8);
    [
        [a, a, -a, -a, 0.0, 0.0, 0.0, 0.0],
        [-a, a, -a, a, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
        [-l, l, l, -l, 0.0, 0.0, 0.0, 0.0],
    ]
}

/// B and its pseudo-inverse, factored once.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Allocation {
    b: SMatrix<f64, 4, THRUSTERS>,
    pinv: SMatrix<f64, THRUSTERS, 4>,
}

impl Allocation {
    /// Builds the allocation from B (rows X, Y, Z, N), rejecting non-finite entries and
    /// a B without full row rank (B B^T must be well conditioned).
    pub fn new(rows: &[[f64; THRUSTERS]; 4], field: &str) -> CoreResult<Self> {
        for (i, row) in rows.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                if !v.is_finite() {
                    return Err(CoreError::config(
                        format!("{field}[{i}][{j}]"),
                        format!("must be finite, got {v}"),
                    ));
                }
            }
        }
        let b = SMatrix::<f64, 4, THRUSTERS>::from_fn(|i, j| rows[i][j]);
        let bbt = b * b.transpose();
        let eig = bbt.symmetric_eigenvalues();
        let (lo, hi) = (eig.min(), eig.max());
        if !(hi > 0.0 && lo > 1e-9 * hi) {
            return Err(CoreError::config(
                field,
                format!("B B^T must be invertible (B of full row rank 4); its eigenvalues are {lo:e} .. {hi:e}"),
            ));
        }
        let inv = bbt
            .try_inverse()
            .ok_or_else(|| CoreError::config(field, "B B^T is singular"))?;
        Ok(Self {
            b,
            pinv: b.transpose() * inv,
        })
    }

    /// Minimum-norm thrusts T = B^T (B B^T)^-1 tau for a body-frame force tau.
    pub fn thrusts(&self, tau: &[f64; 4]) -> [f64; THRUSTERS] {
        (self.pinv * SVector::<f64, 4>::from(*tau)).into()
    }

    /// Generalized body-frame force tau = B T.
    pub fn force(&self, thrust: &[f64; THRUSTERS]) -> [f64; 4] {
        (self.b * SVector::<f64, THRUSTERS>::from(*thrust)).into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_layout_has_the_documented_gram_matrix() {
        let a = Allocation::new(&default_matrix(), "thrusters.allocation").unwrap();
        let bbt = a.b * a.b.transpose();
        let expect = [2.0, 2.0, 4.0, 0.5];
        for i in 0..4 {
            for j in 0..4 {
                let e = if i == j { expect[i] } else { 0.0 };
                assert!((bbt[(i, j)] - e).abs() < 1e-12, "({i}, {j}) = {}", bbt[(i, j)]);
            }
        }
    }

    #[test]
    fn b_times_pinv_is_identity() {
        let a = Allocation::new(&default_matrix(), "").unwrap();
        let tau = [12.0, -3.0, 7.5, -1.25];
        let back = a.force(&a.thrusts(&tau));
        for i in 0..4 {
            assert!((back[i] - tau[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn rank_deficient_or_non_finite_b_is_rejected() {
        let mut b = default_matrix();
        b[3] = [0.0; THRUSTERS];
        assert!(matches!(
            Allocation::new(&b, "thrusters.allocation"),
            Err(CoreError::Config { ref field, .. }) if field == "thrusters.allocation"
        ));
        let mut b = default_matrix();
        b[1][5] = f64::INFINITY;
        assert!(matches!(
            Allocation::new(&b, "thrusters.allocation"),
            Err(CoreError::Config { ref field, .. }) if field == "thrusters.allocation[1][5]"
        ));
    }
}
