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

use super::fuzzy::GaussianGrid;

/// Filter and adaptive-parameter state of the compensator.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrajectoryCompensator {
    pub(super) grid: GaussianGrid,
    pub(super) gamma: f64,
    pub(super) kp: f64,
    pub(super) kv: f64,
    /// Row b^T P of the Lyapunov solution: E1^T P b = pb[0] e1 + pb[1] e1'.
    pub(super) pb: [f64; 2],
    pub(super) theta: Vec<f64>,
    pub(super) xi: Vec<f64>,
    pub(super) y: f64,
    pub(super) y_dot: f64,
}

/// The compensator's outputs at one instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FilterOutput {
    /// y_f [m].
    pub y: f64,
    /// y_f' [m/s].
    pub y_dot: f64,
    /// y_f'' [m/s^2].
    pub y_ddot: f64,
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
        self.grid.basis([e1, e1_dot], &mut self.xi);
        let u_f: f64 = self.theta.iter().zip(&self.xi).map(|(t, x)| t * x).sum();
        let out = FilterOutput {
            y: self.y,
            y_dot: self.y_dot,
            y_ddot: u_f - self.kv * self.y_dot - self.kp * self.y,
        };
        if !frozen {
            let s = self.pb[0] * e1 + self.pb[1] * e1_dot;
            for (t, x) in self.theta.iter_mut().zip(&self.xi) {
                *t -= dt * self.gamma * s * x;
            }
        }
        self.y += dt * out.y_dot;
        self.y_dot += dt * out.y_ddot;
        out
    }

    /// The adaptive parameters theta^ (one per rule).
    pub fn parameters(&self) -> &[f64] {
        &self.theta
    }
}
