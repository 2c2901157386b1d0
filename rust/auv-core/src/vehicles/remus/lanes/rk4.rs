//! The lane RK4 step of the REMUS plant: the generic [`rk4`] of [`RemusField`]
//! (the scalar plant's own code) on registers of lanes, with the plants'
//! coefficients gathered once per agent step.

// Lane and channel indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use pulp::Simd;

use super::super::model::{rotate_trig, RemusCoefficients, RemusField};
use crate::integrate::rk4;
use crate::sim::agent_lanes::PlantCoefficients;
use crate::sim::real::RegStore;
use crate::sim::simd::{F64x, V};

/// The model coefficients of each lane's plant, and its step and divergence limit.
pub(super) type Coefficients = PlantCoefficients<RemusCoefficients<F64x>>;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::simd::{Kernel, LaneOp, LANES};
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
