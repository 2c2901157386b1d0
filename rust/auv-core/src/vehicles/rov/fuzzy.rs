//! Paper B's adaptive zero-order TSK compensator (B.4 Eqs. 14-16, B.5): triangular
//! sets with shoulder trapezoids at both ends, forming a partition of unity on s.

// Channel, set and lane indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use crate::error::{CoreError, CoreResult};
use crate::sim::real::{Lanes, One, Real};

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
    memberships_in(One, centers, s, psi);
}

/// [`memberships`] for one env or a lane group (`centers` ascending, as the
/// configuration checks): s at or below the first centre fires the first set, at or
/// above the last the last one, between them the window [c_k, c_k+1) holding s splits
/// 1 between its two sets; NaN fires none.
#[inline(always)]
pub fn memberships_in<L: Lanes>(cx: L, centers: &[L::Store], s: L::R, psi: &mut [L::R]) {
    let (zero, one, inf) = (cx.splat(0.0), cx.splat(1.0), cx.splat(f64::INFINITY));
    let n = centers.len().min(psi.len());
    if n == 0 {
        return;
    }
    let (first, last) = (cx.load(&centers[0]), cx.load(&centers[n - 1]));
    let not_nan = L::R::select(s.lt(inf), one, L::R::select(s.gt(-inf), one, zero));
    let below = L::R::select(s.gt(first), zero, not_nan);
    let above = L::R::select(s.lt(last), zero, not_nan);
    // The window: the last k with c_k <= s, and its ends.
    let second = cx.load(&centers[1.min(n - 1)]);
    let (mut window, mut a, mut b) = (zero, first, second);
    for k in 1..n.saturating_sub(1) {
        let (ck, next) = (cx.load(&centers[k]), cx.load(&centers[k + 1]));
        let inside = s.lt(ck);
        window = L::R::select(inside, window, cx.splat(k as f64));
        a = L::R::select(inside, a, ck);
        b = L::R::select(inside, b, next);
    }
    let left = (b - s) / (b - a);
    let interior = L::R::select(s.gt(first), L::R::select(s.lt(last), one, zero), zero);
    for j in 0..n {
        let at = window - cx.splat(j as f64);
        let after = window - cx.splat(j as f64 - 1.0);
        let split = L::R::select(at.is_zero(), left, L::R::select(after.is_zero(), one - left, zero));
        // One set: below and above are the same shoulder.
        let edge = match (j == 0, j + 1 == n) {
            (true, true) => L::R::select(below.gt(zero), below, above),
            (true, false) => below,
            (false, true) => above,
            (false, false) => zero,
        };
        psi[j] = L::R::select(interior.is_zero(), edge, split);
    }
}

crate::lane_struct! {
    /// One DOF's adaptive TSK system: d_hat(s) = D_hat^T Psi(s), D_hat' = -gamma s Psi(s).
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct AdaptiveTsk<T = f64> {
        pub(super) centers: Vec<T>,
        pub(super) gamma: T,
        pub(super) d_hat: Vec<T>,
        pub(super) psi: Vec<T>,
    }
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
        let n = self.centers.len();
        if n <= MAX_SETS {
            self.step_in(One, s, dt, frozen, true, &mut [0.0; MAX_SETS])
        } else {
            // Only a hand-edited state has more sets than the configuration allows.
            self.step_in(One, s, dt, frozen, true, &mut vec![0.0; n])
        }
    }

    /// The rule outputs D_hat.
    pub fn rule_outputs(&self) -> &[f64] {
        &self.d_hat
    }
}

impl<T> AdaptiveTsk<T> {
    /// [`AdaptiveTsk::step`] for one env or a lane group: the parameters and memberships
    /// advance only in the lanes of `due`; `psi` holds the memberships.
    #[inline(always)]
    pub(crate) fn step_in<L: Lanes<Store = T>>(
        &mut self,
        cx: L,
        s: L::R,
        dt: L::R,
        frozen: <L::R as Real>::Mask,
        due: <L::R as Real>::Mask,
        psi: &mut [L::R],
    ) -> L::R {
        let n = self
            .centers
            .len()
            .min(self.d_hat.len())
            .min(self.psi.len())
            .min(psi.len());
        memberships_in(cx, &self.centers[..n], s, &mut psi[..n]);
        // Sums start at -0.0, as `Iterator::sum` on f64 does.
        let mut out = cx.splat(-0.0);
        for j in 0..n {
            out = out + cx.load(&self.d_hat[j]) * psi[j];
        }
        // Adapt where s is finite and the channel is not frozen (1.0).
        let (zero, one, inf) = (cx.splat(0.0), cx.splat(1.0), cx.splat(f64::INFINITY));
        let finite = L::R::select(s.lt(inf), L::R::select(s.gt(-inf), one, zero), zero);
        let adapt = L::R::select(frozen, zero, finite);
        let gamma = cx.load(&self.gamma);
        for j in 0..n {
            let d = cx.load(&self.d_hat[j]);
            let adapted = L::R::select(adapt.is_zero(), d, d - gamma * s * psi[j] * dt);
            cx.store(&mut self.d_hat[j], L::R::select(due, adapted, d));
            let p = cx.load(&self.psi[j]);
            cx.store(&mut self.psi[j], L::R::select(due, psi[j], p));
        }
        out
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
