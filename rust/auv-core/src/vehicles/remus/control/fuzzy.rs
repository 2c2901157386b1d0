//! Fuzzy basis functions: a product grid of Gaussian sets with centre-average
//! defuzzification (Paper A's trajectory compensator, EQUATIONS.md A.5).

/// Normalized Gaussian basis on a 2-input grid: xi_l = mu_a(x1) mu_b(x2) / sum.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaussianGrid {
    centers: [Vec<f64>; 2],
    sigma: [f64; 2],
}

impl GaussianGrid {
    /// A grid with per-input centres and widths (validated by the caller's config).
    pub fn new(centers: [Vec<f64>; 2], sigma: [f64; 2]) -> Self {
        Self { centers, sigma }
    }

    /// Number of rules (product of the set counts).
    pub fn len(&self) -> usize {
        self.centers[0].len() * self.centers[1].len()
    }

    /// Whether the grid has no rules.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes the normalized firing strengths into `xi` (length [`len`](Self::len)).
    /// Inputs are clamped to the outermost centres first, so far-away inputs fire
    /// the edge rules instead of underflowing every Gaussian to 0/0.
    pub fn basis(&self, x: [f64; 2], xi: &mut [f64]) {
        let mu = |k: usize| -> Vec<f64> {
            let c = &self.centers[k];
            let lo = c.first().copied().unwrap_or(0.0);
            let hi = c.last().copied().unwrap_or(0.0);
            let v = x[k].clamp(lo, hi);
            c.iter().map(|ci| (-((v - ci) / self.sigma[k]).powi(2)).exp()).collect()
        };
        let (m1, m2) = (mu(0), mu(1));
        let total: f64 = m1.iter().sum::<f64>() * m2.iter().sum::<f64>();
        let mut l = 0;
        for a in &m1 {
            for b in &m2 {
                xi[l] = a * b / total;
                l += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> GaussianGrid {
        let c = vec![-1.0, -0.5, 0.0, 0.5, 1.0];
        GaussianGrid::new([c.clone(), c], [0.5, 0.5])
    }

    #[test]
    fn basis_is_a_partition_of_unity_peaking_at_the_nearest_rule() {
        let g = paper();
        let mut xi = vec![0.0; g.len()];
        g.basis([0.5, -1.0], &mut xi);
        assert!((xi.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let best = xi
            .iter()
            .enumerate()
            .fold(0, |b, (i, &v)| if v > xi[b] { i } else { b });
        assert_eq!(best, 3 * 5);
    }

    #[test]
    fn far_inputs_stay_finite() {
        let g = paper();
        let mut xi = vec![0.0; g.len()];
        g.basis([1e6, -1e300], &mut xi);
        assert!(xi.iter().all(|v| v.is_finite()));
        assert!((xi.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}
