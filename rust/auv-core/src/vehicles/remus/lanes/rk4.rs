//! The lane RK4 step of the REMUS plant: `integrate::rk4_step` of
//! `RemusModel::derivative_with_trig` with the angle-added trig of
//! `ActuatedPlant::advance`, operation for operation, on registers of lanes.

// Lane and channel indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use pulp::Simd;

use super::super::plant::ActuatedPlant;
use crate::sim::simd::{axpy, F64x, Kernel, LaneOp, LANES, V};

/// The model coefficients of each lane's plant, and its step and divergence limit.
pub(super) struct Coefficients {
    x_uu: F64x,
    z_ww: F64x,
    z_qq: F64x,
    z_uw: F64x,
    z_uq: F64x,
    m_ww: F64x,
    m_qq: F64x,
    m_uw: F64x,
    m_uq: F64x,
    i11: F64x,
    i22: F64x,
    i23: F64x,
    i32: F64x,
    i33: F64x,
    cor_wq: F64x,
    cor_qq: F64x,
    cor_uq: F64x,
    dt: F64x,
    limit: F64x,
}

impl Coefficients {
    /// Lanes past the plants given copy a harmless plant (their results are dropped).
    pub(super) fn gather<'a>(plants: impl Iterator<Item = &'a ActuatedPlant>) -> Self {
        let mut rows = [[0.0; 19]; LANES];
        let mut n = 0;
        for (row, p) in rows.iter_mut().zip(plants) {
            let (c, k) = (p.model.params(), &p.model.fast);
            *row = [
                c.x_uu,
                c.z_ww,
                c.z_qq,
                c.z_uw,
                c.z_uq,
                c.m_ww,
                c.m_qq,
                c.m_uw,
                c.m_uq,
                k.i11,
                k.i22,
                k.i23,
                k.i32,
                k.i33,
                k.cor_wq,
                k.cor_qq,
                k.cor_uq,
                p.dt,
                p.divergence_limit,
            ];
            n += 1;
        }
        for l in n..LANES {
            rows[l] = rows[0];
        }
        let col = |j: usize| F64x::from_fn(|l| rows[l][j]);
        Self {
            x_uu: col(0),
            z_ww: col(1),
            z_qq: col(2),
            z_uw: col(3),
            z_uq: col(4),
            m_ww: col(5),
            m_qq: col(6),
            m_uw: col(7),
            m_uq: col(8),
            i11: col(9),
            i22: col(10),
            i23: col(11),
            i32: col(12),
            i33: col(13),
            cor_wq: col(14),
            cor_qq: col(15),
            cor_uq: col(16),
            dt: col(17),
            limit: col(18),
        }
    }
}

/// The RK4 step of every present plant under its force; returns which diverged (a
/// diverged plant keeps its state, as `ActuatedPlant::substep` does).
pub(super) fn advance(
    kernel: &Kernel,
    plants: &mut [Option<&mut ActuatedPlant>; LANES],
    forces: &[[f64; 3]; LANES],
    c: &Coefficients,
) -> [bool; LANES] {
    let mut x = [[0.0; LANES]; 6];
    let (mut sin0, mut cos0) = ([0.0; LANES], [1.0; LANES]);
    for (l, p) in plants.iter().enumerate() {
        if let Some(p) = p {
            for (i, xi) in x.iter_mut().enumerate() {
                xi[l] = p.state[i];
            }
            (sin0[l], cos0[l]) = p.step_trig();
        }
    }
    let x = x.map(F64x);
    let force = std::array::from_fn(|i| F64x::from_fn(|l| forces[l][i]));
    let (next, trig, bad) = kernel.run(Rk4 {
        x,
        force,
        sin0: F64x(sin0),
        cos0: F64x(cos0),
        c,
    });
    for (l, p) in plants.iter_mut().enumerate() {
        if let Some(p) = p {
            if !bad[l] {
                p.state = std::array::from_fn(|i| next[i].0[l]);
                p.pitch_trig = (trig.0 .0[l], trig.1 .0[l]);
                p.steps += 1;
            }
        }
    }
    bad
}

/// `integrate::rk4_step` of `RemusModel::derivative_with_trig` with the angle-added
/// trig of `ActuatedPlant::advance`, lane by lane; also the next step's trig and the
/// divergence test.
struct Rk4<'a> {
    x: [F64x; 6],
    force: [F64x; 3],
    sin0: F64x,
    cos0: F64x,
    c: &'a Coefficients,
}

impl LaneOp for Rk4<'_> {
    type Output = ([F64x; 6], (F64x, F64x), [bool; LANES]);

    #[inline(always)]
    fn run<S: Simd>(self, simd: S) -> Self::Output {
        let Rk4 {
            x,
            force,
            sin0,
            cos0,
            c,
        } = self;
        let (next, trig) = rk4_lanes(simd, &x, &force, sin0, cos0, c);
        (next, trig, diverged(&next, c))
    }
}

/// The RK4 step of all lanes, register by register.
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
        let k = Coeffs {
            x_uu: V::load(simd, &c.x_uu, chunk),
            z_ww: V::load(simd, &c.z_ww, chunk),
            z_qq: V::load(simd, &c.z_qq, chunk),
            z_uw: V::load(simd, &c.z_uw, chunk),
            z_uq: V::load(simd, &c.z_uq, chunk),
            m_ww: V::load(simd, &c.m_ww, chunk),
            m_qq: V::load(simd, &c.m_qq, chunk),
            m_uw: V::load(simd, &c.m_uw, chunk),
            m_uq: V::load(simd, &c.m_uq, chunk),
            i11: V::load(simd, &c.i11, chunk),
            i22: V::load(simd, &c.i22, chunk),
            i23: V::load(simd, &c.i23, chunk),
            i32: V::load(simd, &c.i32, chunk),
            i33: V::load(simd, &c.i33, chunk),
            cor_wq: V::load(simd, &c.cor_wq, chunk),
            cor_qq: V::load(simd, &c.cor_qq, chunk),
            cor_uq: V::load(simd, &c.cor_uq, chunk),
        };
        let xs = [
            V::load(simd, &x[0], chunk),
            V::load(simd, &x[1], chunk),
            V::load(simd, &x[2], chunk),
            V::load(simd, &x[3], chunk),
            V::load(simd, &x[4], chunk),
            V::load(simd, &x[5], chunk),
        ];
        let f = [
            V::load(simd, &force[0], chunk),
            V::load(simd, &force[1], chunk),
            V::load(simd, &force[2], chunk),
        ];
        let (n, (s1, c1)) = rk4(
            &k,
            &xs,
            &f,
            V::load(simd, &sin0, chunk),
            V::load(simd, &cos0, chunk),
            V::load(simd, &c.dt, chunk),
        );
        for (i, v) in n.into_iter().enumerate() {
            v.store(&mut next[i], chunk);
        }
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

/// One register of [`Coefficients`].
struct Coeffs<S: Simd> {
    x_uu: V<S>,
    z_ww: V<S>,
    z_qq: V<S>,
    z_uw: V<S>,
    z_uq: V<S>,
    m_ww: V<S>,
    m_qq: V<S>,
    m_uw: V<S>,
    m_uq: V<S>,
    i11: V<S>,
    i22: V<S>,
    i23: V<S>,
    i32: V<S>,
    i33: V<S>,
    cor_wq: V<S>,
    cor_qq: V<S>,
    cor_uq: V<S>,
}

#[inline(always)]
#[allow(clippy::type_complexity)]
fn rk4<S: Simd>(
    c: &Coeffs<S>,
    x: &[V<S>; 6],
    force: &[V<S>; 3],
    sin0: V<S>,
    cos0: V<S>,
    h: V<S>,
) -> ([V<S>; 6], (V<S>, V<S>)) {
    let theta0 = x[2];
    // The first stage is at theta0 itself, where the scalar rotate_trig returns the
    // carried pair (d = 0) for every finite pitch; a non-finite pitch diverges either way.
    let k1 = derivative(c, x, force, sin0, cos0);
    let k2 = stage(c, &axpy(x, 0.5 * h, &k1), force, sin0, cos0, theta0);
    let k3 = stage(c, &axpy(x, 0.5 * h, &k2), force, sin0, cos0, theta0);
    let k4 = stage(c, &axpy(x, h, &k3), force, sin0, cos0, theta0);
    let mut next = *x;
    for i in 0..6 {
        next[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    (next, rotate_trig(sin0, cos0, theta0, next[2]))
}

/// One RK4 stage: the derivative at `s` with its trig from the step's start.
#[inline(always)]
fn stage<S: Simd>(c: &Coeffs<S>, s: &[V<S>; 6], force: &[V<S>; 3], sin0: V<S>, cos0: V<S>, theta0: V<S>) -> [V<S>; 6] {
    let (sin, cos) = rotate_trig(sin0, cos0, theta0, s[2]);
    derivative(c, s, force, sin, cos)
}

/// `RemusModel::derivative_with_trig`, lane by lane.
#[inline(always)]
fn derivative<S: Simd>(c: &Coeffs<S>, s: &[V<S>; 6], force: &[V<S>; 3], sin: V<S>, cos: V<S>) -> [V<S>; 6] {
    let (u, w, q) = (s[3], s[4], s[5]);
    let (uu, ww, qq) = (u.abs() * u, w.abs() * w, q.abs() * q);
    let f1 = force[0] + c.x_uu * uu + c.cor_wq * w * q + c.cor_qq * q * q;
    let f2 = force[1] + c.z_ww * ww + c.z_qq * qq + c.z_uw * u * w + c.z_uq * u * q + c.cor_uq * u * q;
    let f3 = force[2] + c.m_ww * ww + c.m_qq * qq + c.m_uw * u * w + c.m_uq * u * q;
    [
        cos * u + sin * w,
        -sin * u + cos * w,
        q,
        c.i11 * f1,
        c.i22 * f2 + c.i23 * f3,
        c.i32 * f2 + c.i33 * f3,
    ]
}

/// `model::rotate_trig`, lane by lane: the series everywhere, then the exact pair
/// where the step is zero and libm where it is large (rare: |q| h / 2 > 1e-3).
#[inline(always)]
fn rotate_trig<S: Simd>(sin0: V<S>, cos0: V<S>, theta0: V<S>, theta: V<S>) -> (V<S>, V<S>) {
    let d = theta - theta0;
    let d2 = d * d;
    let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0));
    let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0));
    let s = d.select_zero(sin0, sin0 * cd + cos0 * sd);
    let c = d.select_zero(cos0, cos0 * cd - sin0 * sd);
    if d.any_abs_above(1e-3) {
        return libm_where_large(d, theta, s, c);
    }
    (s, c)
}

/// The lanes of `(s, c)` where |d| > 1e-3 replaced by libm's sin and cos of `theta`.
#[inline(never)]
fn libm_where_large<S: Simd>(d: V<S>, theta: V<S>, s: V<S>, c: V<S>) -> (V<S>, V<S>) {
    let simd = d.0;
    let (mut dl, mut tl, mut sl, mut cl) = (F64x::splat(0.0), F64x::splat(0.0), F64x::splat(0.0), F64x::splat(0.0));
    for (v, out) in [(d, &mut dl), (theta, &mut tl), (s, &mut sl), (c, &mut cl)] {
        v.store(out, 0);
    }
    for l in 0..V::<S>::WIDTH {
        if dl.0[l].abs() > 1e-3 {
            (sl.0[l], cl.0[l]) = tl.0[l].sin_cos();
        }
    }
    (V::load(simd, &sl, 0), V::load(simd, &cl, 0))
}

#[cfg(test)]
mod tests {
    use super::*;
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
