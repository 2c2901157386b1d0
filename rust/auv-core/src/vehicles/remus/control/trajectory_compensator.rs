//! Paper A's adaptive fuzzy trajectory feed-forward compensator (EQUATIONS.md
//! A.4 Example 2, paper Eqs. 10-17): a second-order low-pass filter
//! `y_f'' + kv y_f' + kp y_f = theta^T xi(E1)` whose output shifts the depth
//! reference to `z_r = z_d - y_f`, with `theta' = -Gamma1 (E1^T P b) xi(E1)`.
//!
//! Design property (not a bug): because the filter equals the CT error dynamics,
//! the actual error obeys `e1'' + kv e1' + kp e1 = rho + u_f`, and the gradient law
//! is an integral action on `s = E1^T P b = p12 e1 + p22 e1'`. With Gamma1 = 20 its
//! loop gain (about Gamma1 |xi|^2 p22 = 90 s^-2) exceeds kp, so `s = 0` becomes an
//! attracting surface and e1 decays at `lambda = p12/p22 = kv q1 / (q1 + kp q2)`
//! instead of at the CT poles. With the fixed Q = diag(500, 500) this is
//! `kv / (1 + kp)`: 0.91 s^-1 at the paper's kp = kv = 10 (close to the CT slow pole
//! 1.13 s^-1), but 0.38 s^-1 at kp = 25, kv = 10 (CT: 5 s^-1), so raising kp slows
//! the compensated loop (depth-test-v1 IAE 2.99 against 1.49). Choosing q2 with the
//! gains, q2 = q1 (kv / lambda - 1) / kp with lambda near the CT slow pole, removes
//! the slowdown (IAE 0.48 at kp = 25); the tuner searches q2 for this reason.

// Channel, set and lane indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use super::fuzzy::{GaussianGrid, MAX_SETS};
use crate::sim::lane_exp::LaneExp;
use crate::sim::real::{Lanes, One, Real};

crate::lane_struct! {
    /// Filter and adaptive-parameter state of the compensator.
    #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
    pub struct TrajectoryCompensator<T = f64> {
        pub(super) grid: GaussianGrid<T>,
        pub(super) gamma: T,
        pub(super) kp: T,
        pub(super) kv: T,
        /// Row b^T P of the Lyapunov solution: E1^T P b = pb[0] e1 + pb[1] e1'.
        pub(super) pb: [T; 2],
        pub(super) theta: Vec<T>,
        pub(super) xi: Vec<T>,
        pub(super) y: T,
        pub(super) y_dot: T,
    }
}

/// The compensator's outputs at one instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FilterOutput<R = f64> {
    /// y_f [m].
    pub y: R,
    /// y_f' [m/s].
    pub y_dot: R,
    /// y_f'' [m/s^2].
    pub y_ddot: R,
}

impl TrajectoryCompensator {
    /// A compensator at rest (theta = 0, y_f = 0); `pb` = [P01, P11] of the depth loop's
    /// Lyapunov solution.
    pub fn new(grid: GaussianGrid, gamma: f64, kp: f64, kv: f64, pb: [f64; 2]) -> Self {
        let n = grid.len();
        Self {
            grid,
            gamma,
            kp,
            kv,
            pb,
            theta: vec![0.0; n],
            xi: vec![0.0; n],
            y: 0.0,
            y_dot: 0.0,
        }
    }

    /// Resets the filter and the adaptive parameters.
    pub fn reset(&mut self) {
        self.theta.iter_mut().for_each(|t| *t = 0.0);
        self.y = 0.0;
        self.y_dot = 0.0;
    }

    /// The filter output for the actual depth error E1 = [e1, e1'] (e1 = z_d - z),
    /// then one forward-Euler step of `dt` of the filter and, unless `frozen`
    /// (anti-windup), of the adaptive law.
    pub fn update(&mut self, e1: f64, e1_dot: f64, dt: f64, frozen: bool) -> FilterOutput {
        let n = self.grid.centers[0].len().max(self.grid.centers[1].len());
        if n <= MAX_SETS {
            let mut m = [[0.0; MAX_SETS]; 2];
            let [m1, m2] = &mut m;
            self.step(One, [e1, e1_dot], dt, frozen, true, [m1, m2], LaneExp::Libm)
        } else {
            // Only a hand-edited state has more sets than the configuration allows.
            let (mut m1, mut m2) = (vec![0.0; n], vec![0.0; n]);
            self.step(One, [e1, e1_dot], dt, frozen, true, [&mut m1, &mut m2], LaneExp::Libm)
        }
    }

    /// The adaptive parameters theta^ (one per rule).
    pub fn parameters(&self) -> &[f64] {
        &self.theta
    }
}

impl<T> TrajectoryCompensator<T> {
    /// [`TrajectoryCompensator::update`] for one env or a lane group: the state
    /// advances only in the lanes of `due`; `memberships` holds each input's sets.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn step<L: Lanes<Store = T>>(
        &mut self,
        cx: L,
        e: [L::R; 2],
        dt: L::R,
        frozen: <L::R as Real>::Mask,
        due: <L::R as Real>::Mask,
        memberships: [&mut [L::R]; 2],
        exp: LaneExp,
    ) -> FilterOutput<L::R> {
        let [m1, m2] = memberships;
        let total = self.grid.memberships(cx, 0, e[0], m1, exp) * self.grid.memberships(cx, 1, e[1], m2, exp);
        let (n1, n2) = (self.grid.centers[0].len().min(m1.len()), self.grid.centers[1].len());
        let (y, y_dot) = (cx.load(&self.y), cx.load(&self.y_dot));
        let s = cx.load(&self.pb[0]) * e[0] + cx.load(&self.pb[1]) * e[1];
        let step = dt * cx.load(&self.gamma) * s;
        // Sums start at -0.0, as `Iterator::sum` on f64 does.
        let mut u_f = cx.splat(-0.0);
        // Rule l = a n2 + b fires m1[a] m2[b] / total (rules beyond theta or xi: none).
        let rules = self.theta.len().min(self.xi.len()).min(n1 * n2);
        let mut l = 0;
        for a in m1.iter().take(n1) {
            for b in m2.iter().take(n2) {
                if l >= rules {
                    break;
                }
                let x_l = *a * *b / total;
                let th = cx.load(&self.theta[l]);
                u_f = u_f + th * x_l;
                let adapted = L::R::select(frozen, th, th - step * x_l);
                cx.store(&mut self.theta[l], L::R::select(due, adapted, th));
                let xi = cx.load(&self.xi[l]);
                cx.store(&mut self.xi[l], L::R::select(due, x_l, xi));
                l += 1;
            }
        }
        let y_ddot = u_f - cx.load(&self.kv) * y_dot - cx.load(&self.kp) * y;
        cx.store(&mut self.y, L::R::select(due, y + dt * y_dot, y));
        cx.store(&mut self.y_dot, L::R::select(due, y_dot + dt * y_ddot, y_dot));
        FilterOutput { y, y_dot, y_ddot }
    }
}
