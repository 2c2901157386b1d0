//! Fuzzy basis functions: a product grid of Gaussian sets with centre-average
//! defuzzification (Paper A's trajectory compensator, EQUATIONS.md A.5).

use crate::sim::lane_exp::LaneExp;
use crate::sim::real::{Lanes, One, Real};

crate::lane_struct! {
    /// Normalized Gaussian basis on a 2-input grid: xi_l = mu_a(x1) mu_b(x2) / sum.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct GaussianGrid<T = f64> {
        pub(super) centers: [Vec<T>; 2],
        pub(super) sigma: [T; 2],
    }
}

/// The most sets per input (what the configuration allows): the size of the
/// membership buffers of [`GaussianGrid::memberships`]' callers.
pub const MAX_SETS: usize = 15;

impl GaussianGrid {
    /// A grid with per-input centres and widths (validated by the caller's config).
    pub fn new(centers: [Vec<f64>; 2], sigma: [f64; 2]) -> Self {
        Self { centers, sigma }
    }

    /// Writes the normalized firing strengths into `xi` (length [`len`](Self::len)).
    /// Inputs are clamped to the outermost centres first, so far-away inputs fire
    /// the edge rules instead of underflowing every Gaussian to 0/0.
    pub fn basis(&self, x: [f64; 2], xi: &mut [f64]) {
        // Memberships on the stack for grids of up to MAX_SETS sets per input, on the
        // heap beyond (only a hand-edited state has more): this runs at every update.
        let (n1, n2) = (self.centers[0].len(), self.centers[1].len());
        let (mut s1, mut s2) = ([0.0; MAX_SETS], [0.0; MAX_SETS]);
        let (mut h1, mut h2) = (Vec::new(), Vec::new());
        let m1 = membership_buffer(&mut s1, &mut h1, n1);
        let m2 = membership_buffer(&mut s2, &mut h2, n2);
        let total =
            self.memberships(One, 0, x[0], m1, LaneExp::Libm) * self.memberships(One, 1, x[1], m2, LaneExp::Libm);
        for (l, out) in xi.iter_mut().enumerate().take(n1 * n2) {
            *out = m1[l / n2] * m2[l % n2] / total;
        }
    }
}

impl<T> GaussianGrid<T> {
    /// Number of rules (product of the set counts).
    pub fn len(&self) -> usize {
        self.centers[0].len() * self.centers[1].len()
    }

    /// Whether the grid has no rules.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The Gaussian memberships of input `k` at `x` into `out` (as long as its centres
    /// or shorter), and their sum. `x` is clamped to the outer centres when they are
    /// ordered (a hand-edited restored state may break that: then it is not clamped).
    #[inline(always)]
    pub fn memberships<L: Lanes<Store = T>>(&self, cx: L, k: usize, x: L::R, out: &mut [L::R], exp: LaneExp) -> L::R {
        let c = &self.centers[k];
        let (lo, hi) = match (c.first(), c.last()) {
            (Some(lo), Some(hi)) => (cx.load(lo), cx.load(hi)),
            _ => (cx.splat(0.0), cx.splat(0.0)),
        };
        let v = L::R::select(lo.le(hi), x.clamp(lo, hi), x);
        let sigma = cx.load(&self.sigma[k]);
        let n = c.len().min(out.len());
        for i in 0..n {
            let d = (v - cx.load(&c[i])) / sigma;
            out[i] = -(d * d);
        }
        L::R::exp_each(&mut out[..n], exp);
        // Sums start at -0.0, as `Iterator::sum` on f64 does.
        let mut sum = cx.splat(-0.0);
        for m in &out[..n] {
            sum = sum + *m;
        }
        sum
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
