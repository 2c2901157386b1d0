//! The lane RK4 step of the REMUS plant: the generic [`rk4`] of [`RemusField`]
//! (the scalar plant's own code) on registers of lanes, with the plants'
//! coefficients gathered once per agent step.

// Lane and channel indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use pulp::Simd;

use super::super::model::{rotate_trig, RemusCoefficients, RemusField};
use super::super::plant::ActuatedPlant;
use crate::integrate::rk4;
use crate::sim::real::{gather, LaneStore, RegStore};
use crate::sim::simd::{F64x, LANES, V};

/// The model coefficients of each lane's plant, and its step and divergence limit.
pub(super) struct Coefficients {
    model: RemusCoefficients<F64x>,
    dt: F64x,
    limit: F64x,
}

impl Coefficients {
    /// Lanes past the plants given copy the first plant (their results are dropped).
    pub(super) fn gather<'a>(plants: impl Iterator<Item = &'a ActuatedPlant>) -> Self {
        let mut rows = [(0.0, 0.0); LANES];
        let mut models = [RemusCoefficients::default(); LANES];
        let mut n = 0;
        for ((row, m), p) in rows.iter_mut().zip(models.iter_mut()).zip(plants) {
            (*row, *m) = ((p.dt, p.divergence_limit), p.model.coefficients());
            n += 1;
        }
        for l in n.max(1)..LANES {
            rows[l] = rows[0];
        }
        let model = match gather(&models[..n]) {
            Some((m, _)) => m,
            None => LaneStore::splat_lane(&RemusCoefficients::default()),
        };
        Self {
            model,
            dt: F64x::from_fn(|l| rows[l].0),
            limit: F64x::from_fn(|l| rows[l].1),
        }
    }
}

/// The RK4 step of all lanes, register by register, and the next step's trig (as
/// `ActuatedPlant::advance`).
#[inline(always)]
pub(super) fn rk4_lanes<S: Simd>(
    simd: S,
    x: &[F64x; 6],
    force: &[F64x; 3],
    sin0: F64x,
    cos0: F64x,
    c: &Coefficients,
) -> ([F64x; 6], (F64x, F64x)) {
    let mut next = [F64x::splat(0.0); 6];
    let (mut sin, mut cos) = (F64x::splat(0.0), F64x::splat(0.0));
    for chunk in 0..V::<S>::CHUNKS {
        let k = c.model.load(simd, chunk);
        let xs = x.load(simd, chunk);
        let (s0, c0) = (sin0.load(simd, chunk), cos0.load(simd, chunk));
        let field = RemusField {
            k: &k,
            force: force.load(simd, chunk),
            trig0: (s0, c0),
            theta0: xs[2],
        };
        let n = rk4(&field, &xs, c.dt.load(simd, chunk));
        let (s1, c1) = rotate_trig(s0, c0, xs[2], n[2]);
        next.store(n, chunk);
        s1.store(&mut sin, chunk);
        c1.store(&mut cos, chunk);
    }
    (next, (sin, cos))
}

/// `sim::plant::diverged` of each lane of `next`.
#[inline(always)]
pub(super) fn diverged(next: &[F64x; 6], c: &Coefficients) -> [bool; LANES] {
    let mut bad = [false; LANES];
    for v in next {
        for l in 0..LANES {
            bad[l] |= v.0[l].is_nan() | (v.0[l].abs() > c.limit.0[l]);
        }
    }
    bad
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::simd::{Kernel, LaneOp};
    use crate::vehicles::remus::model::rotate_trig as scalar_rotate;

    #[test]
    fn lane_trig_matches_the_scalar_branches_bit_for_bit() {
        let theta0 = F64x::from_fn(|l| 0.3 * l as f64 - 1.0);
        let (s0, c0) = (
            F64x::from_fn(|l| theta0.0[l].sin()),
            F64x::from_fn(|l| theta0.0[l].cos()),
        );
        // d = 0, tiny, series range, the libm range, NaN.
        let d = [0.0, 1e-9, -3e-6, 2e-5, 9e-4, -2e-3, 0.5, f64::NAN];
        let theta = F64x::from_fn(|l| theta0.0[l] + d[l % d.len()] * (1 + l / d.len()) as f64);
        struct Op([F64x; 4]);
        impl LaneOp for Op {
            type Output = (F64x, F64x);
            #[inline(always)]
            fn run<S: Simd>(self, simd: S) -> (F64x, F64x) {
                let mut out = (F64x::splat(0.0), F64x::splat(0.0));
                for k in 0..V::<S>::CHUNKS {
                    let [s0, c0, t0, t] = self.0.map(|v| V::load(simd, &v, k));
                    let (s, c) = rotate_trig(s0, c0, t0, t);
                    s.store(&mut out.0, k);
                    c.store(&mut out.1, k);
                }
                out
            }
        }
        let (s, c) = Kernel::detect().run(Op([s0, c0, theta0, theta]));
        for l in 0..LANES {
            let (se, ce) = scalar_rotate(s0.0[l], c0.0[l], theta0.0[l], theta.0[l]);
            assert_eq!(
                (s.0[l].to_bits(), c.0[l].to_bits()),
                (se.to_bits(), ce.to_bits()),
                "lane {l}"
            );
        }
    }
}
