//! Paper B's adaptive zero-order TSK compensator (B.4 Eqs. 14-16, B.5): triangular
//! sets with shoulder trapezoids at both ends, forming a partition of unity on s.

use crate::error::{CoreError, CoreResult};

/// Most fuzzy sets accepted on one input.
pub const MAX_SETS: usize = 15;

/// Validates a centre list: 2 to [`MAX_SETS`] finite, strictly ascending values.
pub fn check_centers(field: &str, centers: &[f64]) -> CoreResult<()> {
    if centers.len() < 2 || centers.len() > MAX_SETS {
        return Err(CoreError::config(
            field,
            format!("needs 2 to {MAX_SETS} centres, got {}", centers.len()),
        ));
    }
    if centers.iter().any(|c| !c.is_finite()) || centers.windows(2).any(|w| !matches!(w, [a, b] if a < b)) {
        return Err(CoreError::config(
            field,
            "centres must be finite and strictly ascending",
        ));
    }
    Ok(())
}

/// Writes the membership of `s` in each set into `psi` (same length as `centers`).
/// Inner sets are triangles peaking at their centre and reaching 0 at the neighbours;
/// the outer ones are shoulders, so the weights always sum to 1 and Psi_r = mu_r.
/// A NaN input gives all zeros.
pub fn memberships(centers: &[f64], s: f64, psi: &mut [f64]) {
    psi.iter_mut().for_each(|p| *p = 0.0);
    let n = centers.len().min(psi.len());
    let (Some(&first), Some(&last)) = (centers.first(), centers.get(n.wrapping_sub(1))) else {
        return;
    };
    if s <= first {
        if let Some(p) = psi.first_mut() {
            *p = 1.0;
        }
        return;
    }
    if s >= last {
        if let Some(p) = psi.get_mut(n - 1) {
            *p = 1.0;
        }
        return;
    }
    for (k, w) in centers[..n].windows(2).enumerate() {
        if let [a, b] = *w {
            if s < b {
                let left = (b - s) / (b - a);
                if let [pa, pb, ..] = &mut psi[k..] {
                    *pa = left;
                    *pb = 1.0 - left;
                }
                return;
            }
        }
    }
}

/// One DOF's adaptive TSK system: d_hat(s) = D_hat^T Psi(s), D_hat' = -gamma s Psi(s).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AdaptiveTsk {
    pub(super) centers: Vec<f64>,
    pub(super) gamma: f64,
    pub(super) d_hat: Vec<f64>,
    pub(super) psi: Vec<f64>,
}

impl AdaptiveTsk {
    /// A system on validated `centers` with adaptation gain `gamma`, D_hat(0) = 0.
    pub fn new(centers: &[f64], gamma: f64) -> Self {
        Self {
            centers: centers.to_vec(),
            gamma,
            d_hat: vec![0.0; centers.len()],
            psi: vec![0.0; centers.len()],
        }
    }

    /// D_hat = 0.
    pub fn reset(&mut self) {
        self.d_hat.iter_mut().for_each(|d| *d = 0.0);
    }

    /// d_hat(s) with the current rule outputs, then one forward-Euler step of the
    /// adaptive law over `dt` (skipped for a non-finite s, or while `frozen`: anti-windup).
    pub fn step(&mut self, s: f64, dt: f64, frozen: bool) -> f64 {
        memberships(&self.centers, s, &mut self.psi);
        let out = self.d_hat.iter().zip(&self.psi).map(|(d, p)| d * p).sum();
        if s.is_finite() && !frozen {
            for (d, p) in self.d_hat.iter_mut().zip(&self.psi) {
                *d -= self.gamma * s * p * dt;
            }
        }
        out
    }

    /// The rule outputs D_hat.
    pub fn rule_outputs(&self) -> &[f64] {
        &self.d_hat
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER: [f64; 7] = [-3.0, -1.0, -0.5, 0.0, 0.5, 1.0, 3.0];

    #[test]
    fn memberships_are_a_partition_of_unity_with_the_b5_shapes() {
        let mut psi = [0.0; 7];
        let mut s = -5.0;
        while s <= 5.0 {
            memberships(&PAPER, s, &mut psi);
            assert!((psi.iter().sum::<f64>() - 1.0).abs() < 1e-12, "s = {s}");
            assert!(psi.iter().all(|&p| (0.0..=1.0).contains(&p)));
            s += 0.01;
        }
        memberships(&PAPER, 0.25, &mut psi);
        assert_eq!(psi, [0.0, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0]);
        memberships(&PAPER, -2.0, &mut psi);
        assert_eq!(psi, [0.5, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
        memberships(&PAPER, 1e9, &mut psi);
        assert_eq!(psi[6], 1.0);
        memberships(&PAPER, -4.0, &mut psi);
        assert_eq!(psi[0], 1.0);
        for (k, &c) in PAPER.iter().enumerate() {
            memberships(&PAPER, c, &mut psi);
            assert_eq!(psi[k], 1.0, "set {k} peaks at its centre");
        }
        memberships(&PAPER, f64::NAN, &mut psi);
        assert!(psi.iter().all(|&p| p == 0.0));
    }

    #[test]
    fn adaptation_integrates_minus_gamma_s_psi() {
        let mut f = AdaptiveTsk::new(&PAPER, 1000.0);
        assert_eq!(f.step(0.25, 0.002, false), 0.0);
        // D_hat_3 = D_hat_4 = -1000 * 0.25 * 0.5 * 0.002.
        assert!((f.rule_outputs()[3] + 0.25).abs() < 1e-12);
        assert!((f.step(0.25, 0.002, false) + 0.25).abs() < 1e-12);
        f.step(f64::NAN, 0.002, false);
        assert!(f.rule_outputs().iter().all(|d| d.is_finite()));
        f.reset();
        assert!(f.rule_outputs().iter().all(|&d| d == 0.0));
    }

    #[test]
    fn bad_centres_are_rejected() {
        assert!(check_centers("c", &PAPER).is_ok());
        assert!(check_centers("c", &[0.0]).is_err());
        assert!(check_centers("c", &[0.0, 0.0]).is_err());
        assert!(check_centers("c", &[0.0, f64::NAN]).is_err());
        assert!(check_centers("c", &[0.0; 16]).is_err());
    }
}
