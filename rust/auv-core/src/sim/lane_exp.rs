//! `exp` for lane kernels, bit for bit the platform's `f64::exp`.
//!
//! Calling libm once per lane costs a call and a spill of every live register per
//! lane. glibc's `exp` (since 2.28: ARM optimized-routines' algorithm, a 128-entry
//! table and a degree-5 polynomial) is a fixed sequence of IEEE operations, so a
//! lane port of it gives the same bits, provided the fused multiply-adds are the
//! ones glibc's build uses (its FMA variant on CPUs with FMA, contracted as in
//! `exp_scalar`, else plain products and sums). [`LaneExp::detect`] checks the
//! port against `f64::exp` once per process on a fixed set of inputs, and lane code
//! falls back to libm per lane when neither variant matches (another libm).

use std::sync::OnceLock;

use super::exp_table::EXP_TABLE;
use super::simd::{F64x, V};

const INV_LN2_N: f64 = f64::from_bits(0x4067_1547_652b_82fe);
const NEG_LN2_HI_N: f64 = f64::from_bits(0xbf76_2e42_fefa_0000);
const NEG_LN2_LO_N: f64 = f64::from_bits(0xbd0c_f79a_bc9e_3b3a);
const C2: f64 = f64::from_bits(0x3fdf_ffff_ffff_fdbd);
const C3: f64 = f64::from_bits(0x3fc5_5555_5555_543c);
const C4: f64 = f64::from_bits(0x3fa5_5555_cf17_2b91);
const C5: f64 = f64::from_bits(0x3f81_1111_67a4_d017);
const SHIFT: f64 = f64::from_bits(0x4338_0000_0000_0000);
/// 2^-54: below it glibc returns 1 + x.
const TINY: f64 = f64::from_bits(0x3c90_0000_0000_0000);

/// How lane kernels evaluate `exp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LaneExp {
    /// libm, one lane at a time.
    Libm,
    /// The lane port of glibc's algorithm, with (`fused`) or without FMA.
    Glibc {
        /// Whether glibc's build fuses multiply-adds.
        fused: bool,
    },
}

impl LaneExp {
    /// The variant that reproduces this process's `f64::exp` on every test input
    /// (checked once per process), else [`LaneExp::Libm`].
    pub fn detect() -> Self {
        static DETECTED: OnceLock<LaneExp> = OnceLock::new();
        *DETECTED.get_or_init(|| {
            for fused in [true, false] {
                if self_test_inputs().all(|x| exp_scalar(x, fused).to_bits() == x.exp().to_bits()) {
                    return LaneExp::Glibc { fused };
                }
            }
            LaneExp::Libm
        })
    }
}

/// Every binade of the argument range, a dense sweep of the controllers' arguments
/// (memberships exp(-d^2), d up to a few; dead-zone ratios down to -1e4), and the
/// special values.
fn self_test_inputs() -> impl Iterator<Item = f64> {
    let specials = [
        0.0,
        -0.0,
        1e-300,
        -1e-300,
        f64::MIN_POSITIVE,
        5e-324,
        1e-17,
        -1e-17,
        512.0,
        -512.0,
        709.78,
        710.0,
        -745.2,
        -746.0,
        1024.0,
        -1024.0,
        1e300,
        -1e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    let sweep = (0..20_000).map(|i| -40.0 + 45.0 * (i as f64 * 0.618_033_988_749_895).fract());
    let wide = (0..4_000).map(|i| -2000.0 + 2800.0 * (i as f64 * 0.414_213_562_373_095).fract());
    let binades = (-60..11).flat_map(|e| {
        let m = 2f64.powi(e);
        [m, -m, 1.37 * m, -1.37 * m]
    });
    specials.into_iter().chain(sweep).chain(wide).chain(binades)
}

#[inline(always)]
fn mul_add(a: f64, b: f64, c: f64, fused: bool) -> f64 {
    if fused {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// The port, one value at a time (the reference of the lane version, and what
/// [`LaneExp::detect`] compares with libm).
pub fn exp_scalar(x: f64, fused: bool) -> f64 {
    if let Some(y) = off_fast_path(x) {
        return y;
    }
    let kd_shifted = mul_add(x, INV_LN2_N, SHIFT, fused);
    let kd = kd_shifted - SHIFT;
    let r = mul_add(kd, NEG_LN2_LO_N, mul_add(kd, NEG_LN2_HI_N, x, fused), fused);
    let (tail, scale) = table(kd_shifted);
    let r2 = r * r;
    let tmp = mul_add(mul_add(r, C3, C2, fused), r2, r + tail, fused);
    let tmp = mul_add(r2 * r2, mul_add(r, C5, C4, fused), tmp, fused);
    mul_add(scale, tmp, scale, fused)
}

/// 2^(k/128) = scale (1 + tail) for the k that `kd_shifted` holds in its low bits.
#[inline(always)]
fn table(kd_shifted: f64) -> (f64, f64) {
    let ki = kd_shifted.to_bits();
    let idx = 2 * (ki % 128) as usize;
    let tail = EXP_TABLE.get(idx).copied().unwrap_or(0);
    let top = EXP_TABLE.get(idx + 1).copied().unwrap_or(0);
    (f64::from_bits(tail), f64::from_bits(top.wrapping_add(ki << 45)))
}

/// [`table`] of the first `width` lanes of `k`. Deliberately a call compiled
/// without the kernel's instruction set: inlined, the vectorizer turns the eight
/// loads into a gather, which was the hottest instruction of the lane controller's
/// profile on the project's machine (gathers are slow under the gather-data-sampling
/// mitigation); the call measured no slower in total.
#[inline(never)]
fn lookup(k: &F64x, width: usize, tail: &mut F64x, scale: &mut F64x) {
    for l in 0..width.min(k.0.len()) {
        (tail.0[l], scale.0[l]) = table(k.0[l]);
    }
}

/// glibc's result outside 2^-54 <= |x| < 512, where the polynomial is not used
/// as is; `None` on that fast path.
#[inline(always)]
fn off_fast_path(x: f64) -> Option<f64> {
    let abstop = ((x.to_bits() >> 52) & 0x7ff) as u32;
    if abstop.wrapping_sub(0x3c9) < 0x3f {
        return None;
    }
    Some(if abstop < 0x3c9 {
        1.0 + x
    } else if abstop >= 0x409 {
        if x == f64::NEG_INFINITY {
            0.0
        } else if abstop == 0x7ff {
            1.0 + x
        } else if x < 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    } else {
        // 512 <= |x| < 1024: glibc's subnormal-safe special case; rare, so libm's.
        x.exp()
    })
}

impl<S: pulp::Simd> V<S> {
    /// `a * b + c`, fused or not.
    #[inline(always)]
    fn mul_add_as(self, b: Self, c: Self, fused: bool) -> Self {
        if fused {
            let (s, mut out) = (self.0, self.1);
            for (r, o) in out.iter_mut().enumerate() {
                *o = s.mul_add_f64s(self.1[r], b.1[r], c.1[r]);
            }
            V(s, out)
        } else {
            self * b + c
        }
    }

    /// `f64::exp` of every lane, by `how`.
    #[inline(always)]
    pub fn exp(self, how: LaneExp) -> Self {
        let mut one = [self];
        Self::exp_each(&mut one, how);
        one[0]
    }

    /// `f64::exp` of every lane of every value of `xs`, in place, by `how`. Computing
    /// several at once lets the table lookups of one value start after the stores of
    /// its table indices have completed: read back right away, lane by lane, the upper
    /// lanes of a wide store wait for it to complete (failed store forwarding), which
    /// was a third of the lookups' time in the lane controller's profile.
    #[inline(always)]
    pub fn exp_each(xs: &mut [Self], how: LaneExp) {
        match how {
            LaneExp::Libm => {
                for x in xs.iter_mut() {
                    *x = x.map_lanes(f64::exp);
                }
            }
            LaneExp::Glibc { fused } => {
                for group in xs.chunks_mut(EXP_BATCH) {
                    Self::exp_glibc(group, fused);
                }
            }
        }
    }

    /// [`exp_scalar`] in lanes for up to [`EXP_BATCH`] values: the polynomial in
    /// registers, the table lookup and the rare special cases lane by lane.
    #[inline(always)]
    fn exp_glibc(xs: &mut [Self], fused: bool) {
        let n = xs.len().min(EXP_BATCH);
        let Some(first) = xs.first() else {
            return;
        };
        let s = first.0;
        let zero = V::splat(s, 0.0);
        let mut reduced = [zero; EXP_BATCH];
        let mut k = [F64x::splat(0.0); EXP_BATCH];
        for j in 0..n {
            let x = xs[j];
            let kd_shifted = x.mul_add_as(V::splat(s, INV_LN2_N), V::splat(s, SHIFT), fused);
            let kd = kd_shifted - V::splat(s, SHIFT);
            let r = kd.mul_add_as(V::splat(s, NEG_LN2_HI_N), x, fused);
            reduced[j] = kd.mul_add_as(V::splat(s, NEG_LN2_LO_N), r, fused);
            kd_shifted.store(&mut k[j], 0);
        }
        let (mut tails, mut scales) = ([F64x::splat(0.0); EXP_BATCH], [F64x::splat(0.0); EXP_BATCH]);
        for j in 0..n {
            lookup(&k[j], Self::WIDTH, &mut tails[j], &mut scales[j]);
        }
        for j in 0..n {
            let (x, r) = (xs[j], reduced[j]);
            let (tail, scale) = (V::load(s, &tails[j], 0), V::load(s, &scales[j], 0));
            let r2 = r * r;
            let p23 = r.mul_add_as(V::splat(s, C3), V::splat(s, C2), fused);
            let p45 = r.mul_add_as(V::splat(s, C5), V::splat(s, C4), fused);
            let tmp = p23.mul_add_as(r2, r + tail, fused);
            let tmp = (r2 * r2).mul_add_as(p45, tmp, fused);
            let y = scale.mul_add_as(tmp, scale, fused);
            // 2^-54 <= |x| < 512 is glibc's fast path (false for NaN).
            let ax = x.abs();
            let slow = ax.lt(V::splat(s, TINY)).select(
                V::splat(s, 1.0),
                ax.lt(V::splat(s, 512.0)).select(V::splat(s, 0.0), V::splat(s, 1.0)),
            );
            xs[j] = if slow.any_abs_above(0.5) {
                off_fast_path_lanes(x, y)
            } else {
                y
            };
        }
    }
}

/// How many values [`V::exp_each`] computes together (the trajectory compensator's
/// largest grid side).
const EXP_BATCH: usize = 15;

/// `y` with the lanes where `x` is off glibc's fast path replaced by glibc's result there.
#[inline(always)]
fn off_fast_path_lanes<S: pulp::Simd>(x: V<S>, y: V<S>) -> V<S> {
    let s = x.0;
    let (mut xs, mut ys) = (F64x::splat(0.0), F64x::splat(0.0));
    x.store(&mut xs, 0);
    y.store(&mut ys, 0);
    for l in 0..V::<S>::WIDTH {
        if let Some(v) = off_fast_path(xs.0[l]) {
            ys.0[l] = v;
        }
    }
    V::load(s, &ys, 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::simd::{Kernel, LaneOp, LANES};

    struct Exp(F64x, LaneExp);
    impl LaneOp for Exp {
        type Output = F64x;
        #[inline(always)]
        fn run<S: pulp::Simd>(self, simd: S) -> F64x {
            let mut out = F64x::splat(0.0);
            for c in 0..V::<S>::CHUNKS {
                V::load(simd, &self.0, c).exp(self.1).store(&mut out, c);
            }
            out
        }
    }

    /// `exp_each` on `M` values at once.
    struct ExpEach<const M: usize>([F64x; M], LaneExp);
    impl<const M: usize> LaneOp for ExpEach<M> {
        type Output = [F64x; M];
        #[inline(always)]
        fn run<S: pulp::Simd>(self, simd: S) -> [F64x; M] {
            let mut out = [F64x::splat(0.0); M];
            for c in 0..V::<S>::CHUNKS {
                let mut v: [V<S>; M] = std::array::from_fn(|j| V::load(simd, &self.0[j], c));
                V::exp_each(&mut v, self.1);
                for j in 0..M {
                    v[j].store(&mut out[j], c);
                }
            }
            out
        }
    }

    #[test]
    fn batched_exps_equal_the_scalar_port_value_by_value() {
        // 40 values per call: more than one batch, special values mixed into every one.
        let inputs: Vec<f64> = self_test_inputs().collect();
        let kernels = [Some(Kernel::detect()), Kernel::named("avx2"), Kernel::named("portable")];
        for kernel in kernels.into_iter().flatten() {
            for how in [
                LaneExp::Glibc { fused: true },
                LaneExp::Glibc { fused: false },
                LaneExp::Libm,
            ] {
                for block in inputs.chunks(40 * LANES).take(40) {
                    let x: [F64x; 40] = std::array::from_fn(|j| {
                        F64x::from_fn(|l| block.get(j * LANES + l).copied().unwrap_or(f64::NAN))
                    });
                    let got = kernel.run(ExpEach(x, how));
                    for j in 0..40 {
                        for l in 0..LANES {
                            let xl = x[j].0[l];
                            let want = match how {
                                LaneExp::Glibc { fused } => exp_scalar(xl, fused),
                                LaneExp::Libm => xl.exp(),
                            };
                            let g = got[j].0[l];
                            assert!(
                                g.to_bits() == want.to_bits() || (g.is_nan() && want.is_nan()),
                                "exp({xl:e})"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_libm_fallback_is_libm_in_every_lane() {
        let inputs: Vec<f64> = self_test_inputs().collect();
        for kernel in [Some(Kernel::detect()), Kernel::named("portable")]
            .into_iter()
            .flatten()
        {
            for chunk in inputs.chunks(LANES) {
                let x = F64x::from_fn(|l| chunk.get(l).copied().unwrap_or(1.0));
                let got = kernel.run(Exp(x, LaneExp::Libm));
                for l in 0..chunk.len() {
                    let want = x.0[l].exp();
                    assert!(got.0[l].to_bits() == want.to_bits() || (got.0[l].is_nan() && want.is_nan()));
                }
            }
        }
    }

    #[test]
    fn lanes_equal_the_scalar_port_on_every_isa_and_both_variants() {
        let inputs: Vec<f64> = self_test_inputs().collect();
        let kernels = [Some(Kernel::detect()), Kernel::named("avx2"), Kernel::named("portable")];
        for kernel in kernels.into_iter().flatten() {
            for fused in [true, false] {
                for chunk in inputs.chunks(LANES) {
                    let x = F64x::from_fn(|l| chunk.get(l).copied().unwrap_or(1.0));
                    let got = kernel.run(Exp(x, LaneExp::Glibc { fused }));
                    for l in 0..chunk.len() {
                        let want = exp_scalar(x.0[l], fused);
                        assert!(
                            got.0[l].to_bits() == want.to_bits() || (got.0[l].is_nan() && want.is_nan()),
                            "{} fused={fused} exp({:e}): {:e} against {:e}",
                            kernel.isa(),
                            x.0[l],
                            got.0[l],
                            want
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_port_is_within_two_ulp_of_any_libm() {
        for x in self_test_inputs().filter(|x| x.is_finite() && x.abs() < 700.0) {
            for fused in [true, false] {
                let (got, want) = (exp_scalar(x, fused), x.exp());
                assert!(
                    (got - want).abs() <= 2.0 * f64::EPSILON * want,
                    "exp({x:e}) = {got:e}, libm {want:e}"
                );
            }
        }
    }

    #[test]
    fn on_glibc_the_port_is_libm_bit_for_bit() {
        let detected = LaneExp::detect();
        // glibc on x86-64 (the project's platform) must match; elsewhere any answer is valid.
        if cfg!(all(target_os = "linux", target_env = "gnu", target_arch = "x86_64")) {
            assert!(matches!(detected, LaneExp::Glibc { .. }), "{detected:?}");
        }
        if let LaneExp::Glibc { fused } = detected {
            for x in self_test_inputs() {
                assert!(exp_scalar(x, fused).to_bits() == x.exp().to_bits() || x.is_nan());
            }
        }
    }
}
