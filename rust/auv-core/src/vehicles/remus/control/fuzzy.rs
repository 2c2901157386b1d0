//! Fuzzy basis functions: a product grid of Gaussian sets with centre-average
//! defuzzification (Paper A's trajectory compensator, EQUATIONS.md A.5).

/// Normalized Gaussian basis on a 2-input grid: xi_l = mu_a(x1) mu_b(x2) / sum.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaussianGrid {
    pub(super) centers: [Vec<f64>; 2],
    pub(super) sigma: [f64; 2],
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
        // Memberships on the stack for grids of up to STACK sets per input (the paper's
        // has 5), on the heap beyond: this runs at every controller update.
        const STACK: usize = 16;
        let (n1, n2) = (self.centers[0].len(), self.centers[1].len());
        let (mut s1, mut s2) = ([0.0; STACK], [0.0; STACK]);
        let (mut h1, mut h2) = (Vec::new(), Vec::new());
        let m1 = membership_buffer(&mut s1, &mut h1, n1);
        let m2 = membership_buffer(&mut s2, &mut h2, n2);
        self.memberships(0, x[0], m1);
        self.memberships(1, x[1], m2);
        let total: f64 = m1.iter().sum::<f64>() * m2.iter().sum::<f64>();
        let mut l = 0;
        for a in m1.iter() {
            for b in m2.iter() {
                xi[l] = a * b / total;
                l += 1;
            }
        }
    }

    /// The Gaussian memberships of input `k` at `x` (clamped to its outer centres).
    fn memberships(&self, k: usize, x: f64, out: &mut [f64]) {
        let c = &self.centers[k];
        let lo = c.first().copied().unwrap_or(0.0);
        let hi = c.last().copied().unwrap_or(0.0);
        // f64::clamp panics unless lo <= hi, which the configuration guarantees and a
        // hand-edited restored state may break: such a grid is evaluated unclamped.
        let v = if lo <= hi { x.clamp(lo, hi) } else { x };
        for (o, ci) in out.iter_mut().zip(c) {
            *o = (-((v - ci) / self.sigma[k]).powi(2)).exp();
        }
    }
}

/// `n` values on `stack` when they fit, else in `heap` (resized).
fn membership_buffer<'a>(stack: &'a mut [f64], heap: &'a mut Vec<f64>, n: usize) -> &'a mut [f64] {
    if n <= stack.len() {
        &mut stack[..n]
    } else {
        heap.resize(n, 0.0);
        heap.as_mut_slice()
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
