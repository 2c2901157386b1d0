//! Lanes of f64 for the batch kernels: [`F64x`] holds one value of [`LANES`] envs
//! and its operators are element-wise IEEE operations in the order written, so a lane
//! kernel written like its scalar original gives bit-identical results (Rust never
//! contracts `a * b + c` into a fused multiply-add). [`Kernel`] runs such code under
//! the widest instruction set the CPU offers, detected at run time (pulp), where the
//! fixed-size loops compile to AVX-512 (one register per `F64x`) or AVX2 (two).

// Register loops are written with indices: the same shape as the lane loops.
#![allow(clippy::needless_range_loop, clippy::manual_memcpy)]

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Envs stepped together by one lane kernel call.
pub const LANES: usize = 8;

/// One f64 per lane, the storage of lane kernels (aligned to a 512-bit register);
/// they compute on [`V`], register by register.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(align(64))]
pub struct F64x(pub [f64; LANES]);

impl Default for F64x {
    fn default() -> Self {
        Self([0.0; LANES])
    }
}

impl F64x {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Self([v; LANES])
    }

    /// Lane `l` of `f(l)` (for gathering outside kernels).
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        let mut out = [0.0; LANES];
        for (l, o) in out.iter_mut().enumerate() {
            *o = f(l);
        }
        Self(out)
    }
}

/// The instruction set lane kernels run under, chosen once from the CPU's features.
#[derive(Debug, Clone, Copy)]
pub struct Kernel {
    arch: pulp::Arch,
}

impl Default for Kernel {
    fn default() -> Self {
        Self::detect()
    }
}

impl Kernel {
    /// The widest instruction set this CPU supports.
    pub fn detect() -> Self {
        Self {
            arch: pulp::Arch::new(),
        }
    }

    /// A named instruction set: `"avx512"` or `"avx2"` (`None` where this CPU lacks
    /// it) or `"portable"` (the same lanes in plain scalar code, on any CPU).
    pub fn named(isa: &str) -> Option<Self> {
        let arch = match isa {
            "portable" => pulp::Arch::Scalar,
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            "avx512" => pulp::Arch::V4(pulp::x86::V4::try_new()?),
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            "avx2" => pulp::Arch::V3(pulp::x86::V3::try_new()?),
            _ => return None,
        };
        Some(Self { arch })
    }

    /// Runs `op` compiled for that instruction set (what `op` calls must be
    /// `#[inline(always)]` to be compiled for it).
    #[inline(always)]
    pub fn run<K: LaneOp>(&self, op: K) -> K::Output {
        self.arch.dispatch(Dispatch(op))
    }

    /// "avx512", "avx2" or "portable" (the fallback: the same lanes, no SIMD).
    pub fn isa(&self) -> &'static str {
        match self.arch {
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            pulp::Arch::V4(_) => "avx512",
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            pulp::Arch::V3(_) => "avx2",
            #[allow(unreachable_patterns)]
            _ => "portable",
        }
    }
}

/// A lane computation [`Kernel::run`] compiles for each instruction set: `run`
/// gets the dispatched `simd` and processes the [`LANES`] lanes in chunks of
/// [`V::WIDTH`] lanes (8 with AVX-512, 4 with AVX2, 1 on the portable fallback).
pub trait LaneOp {
    /// What it returns.
    type Output;
    /// The computation; implementations are `#[inline(always)]`.
    fn run<S: pulp::Simd>(self, simd: S) -> Self::Output;
}

struct Dispatch<K>(K);

impl<K: LaneOp> pulp::WithSimd for Dispatch<K> {
    type Output = K::Output;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> K::Output {
        self.0.run(simd)
    }
}

/// Registers per [`V`]. Two would give the CPU two independent dependency chains
/// per operation (an RK4 step is a long chain, divisions among them), but out-of-order
/// execution already overlaps consecutive lane groups: on the project's AVX-512 machine
/// two registers (16 lanes) ran at 31.2 ns per env-substep and one (8 lanes) at 31.5
/// (N = 1024), while 8 lanes waste half as much on small batches (8 SB3 envs: 23.5
/// against 32.0 us per step). Kept as a constant to measure again on other CPUs.
pub const REGISTERS: usize = 1;

/// [`REGISTERS`] registers of lanes under instruction set `S`, with the IEEE
/// operators (no fused multiply-add), so kernels read like their scalar originals.
/// No closures anywhere in lane code: a closure the compiler does not inline is
/// compiled without the dispatched instruction set, and its intrinsics become calls.
#[derive(Debug, Clone, Copy)]
pub struct V<S: pulp::Simd>(pub S, pub [S::f64s; REGISTERS]);

impl<S: pulp::Simd> V<S> {
    /// Lanes in one `V`.
    pub const WIDTH: usize = REGISTERS * S::F64_LANES;
    /// `V`s per [`LANES`] lanes.
    pub const CHUNKS: usize = LANES / Self::WIDTH;

    /// Lanes `chunk * WIDTH ..` of `x`. `F64x` is aligned for any register, so the
    /// registers are read in place (pulp's partial loads are out-of-line calls).
    #[inline(always)]
    pub fn load(simd: S, x: &F64x, chunk: usize) -> Self {
        let k = REGISTERS * chunk;
        let mut out = [simd.splat_f64s(0.0); REGISTERS];
        match pulp::bytemuck::try_cast_slice::<f64, S::f64s>(&x.0) {
            Ok(regs) if k + REGISTERS <= regs.len() => {
                for r in 0..REGISTERS {
                    out[r] = regs[k + r];
                }
            }
            _ => {
                let w = S::F64_LANES;
                for r in 0..REGISTERS {
                    let o = (k + r) * w;
                    out[r] = simd.partial_load_f64s(&x.0[o..o + w]);
                }
            }
        }
        V(simd, out)
    }

    /// Writes lanes `chunk * WIDTH ..` of `x`.
    #[inline(always)]
    pub fn store(self, x: &mut F64x, chunk: usize) {
        let k = REGISTERS * chunk;
        match pulp::bytemuck::try_cast_slice_mut::<f64, S::f64s>(&mut x.0) {
            Ok(regs) if k + REGISTERS <= regs.len() => {
                for r in 0..REGISTERS {
                    regs[k + r] = self.1[r];
                }
            }
            _ => {
                let w = S::F64_LANES;
                for r in 0..REGISTERS {
                    let o = (k + r) * w;
                    self.0.partial_store_f64s(&mut x.0[o..o + w], self.1[r]);
                }
            }
        }
    }

    /// `v` in every lane.
    #[inline(always)]
    pub fn splat(simd: S, v: f64) -> Self {
        V(simd, [simd.splat_f64s(v); REGISTERS])
    }

    /// |x| (the sign bit cleared, as `f64::abs`).
    #[inline(always)]
    pub fn abs(self) -> Self {
        let (s, mut out) = (self.0, self.1);
        for r in 0..REGISTERS {
            out[r] = s.abs_f64s(self.1[r]);
        }
        V(s, out)
    }

    /// `if_zero` where this is +-0, else `other`.
    #[inline(always)]
    pub fn select_zero(self, if_zero: Self, other: Self) -> Self {
        let (s, mut out) = (self.0, self.1);
        let z = s.splat_f64s(0.0);
        for r in 0..REGISTERS {
            out[r] = s.select_f64s(s.equal_f64s(self.1[r], z), if_zero.1[r], other.1[r]);
        }
        V(s, out)
    }

    /// Whether |x| > `t` in any lane (a gate for rare per-lane branches; NaN lanes
    /// count as not above, as the comparison does in scalar code).
    #[inline(always)]
    pub fn any_abs_above(self, t: f64) -> bool {
        let s = self.0;
        let (one, zero, limit) = (s.splat_f64s(1.0), s.splat_f64s(0.0), s.splat_f64s(t));
        let mut any = false;
        for r in 0..REGISTERS {
            let above = s.greater_than_f64s(s.abs_f64s(self.1[r]), limit);
            any |= s.reduce_max_f64s(s.select_f64s(above, one, zero)) > 0.5;
        }
        any
    }
}

/// `sin_cos` of the first `width` lanes of `x` (compiled without the kernel's
/// instruction set, so that a call from a kernel spills its registers once).
#[inline(never)]
fn sin_cos_lanes(x: &F64x, width: usize, sin: &mut F64x, cos: &mut F64x) {
    for l in 0..width.min(LANES) {
        (sin.0[l], cos.0[l]) = x.0[l].sin_cos();
    }
}

/// The lanes where a comparison of [`V`]s held (IEEE: false in NaN lanes).
#[derive(Debug, Clone, Copy)]
pub struct Mask<S: pulp::Simd>(S, [S::m64s; REGISTERS]);

impl<S: pulp::Simd> Mask<S> {
    /// `if_true` in the lanes of the mask, `if_false` elsewhere.
    #[inline(always)]
    pub fn select(self, if_true: V<S>, if_false: V<S>) -> V<S> {
        let (s, mut out) = (self.0, if_true.1);
        for r in 0..REGISTERS {
            out[r] = s.select_f64s(self.1[r], if_true.1[r], if_false.1[r]);
        }
        V(s, out)
    }
}

impl<S: pulp::Simd> V<S> {
    /// Lanes where this is greater than `rhs`.
    #[inline(always)]
    pub fn gt(self, rhs: Self) -> Mask<S> {
        let s = self.0;
        let mut m = [s.less_than_f64s(self.1[0], self.1[0]); REGISTERS];
        for r in 0..REGISTERS {
            m[r] = s.greater_than_f64s(self.1[r], rhs.1[r]);
        }
        Mask(s, m)
    }

    /// Lanes where this is less than `rhs`.
    #[inline(always)]
    pub fn lt(self, rhs: Self) -> Mask<S> {
        let s = self.0;
        let mut m = [s.less_than_f64s(self.1[0], self.1[0]); REGISTERS];
        for r in 0..REGISTERS {
            m[r] = s.less_than_f64s(self.1[r], rhs.1[r]);
        }
        Mask(s, m)
    }

    /// Lanes where this is at most `rhs`.
    #[inline(always)]
    pub fn le(self, rhs: Self) -> Mask<S> {
        let s = self.0;
        let mut m = [s.less_than_f64s(self.1[0], self.1[0]); REGISTERS];
        for r in 0..REGISTERS {
            m[r] = s.less_than_or_equal_f64s(self.1[r], rhs.1[r]);
        }
        Mask(s, m)
    }

    /// Lanes where this is at least `rhs`.
    #[inline(always)]
    pub fn ge(self, rhs: Self) -> Mask<S> {
        let s = self.0;
        let mut m = [s.less_than_f64s(self.1[0], self.1[0]); REGISTERS];
        for r in 0..REGISTERS {
            m[r] = s.greater_than_or_equal_f64s(self.1[r], rhs.1[r]);
        }
        Mask(s, m)
    }

    /// Lanes where this equals `rhs` (+0 equals -0).
    #[inline(always)]
    pub fn eq(self, rhs: Self) -> Mask<S> {
        let s = self.0;
        let mut m = [s.less_than_f64s(self.1[0], self.1[0]); REGISTERS];
        for r in 0..REGISTERS {
            m[r] = s.equal_f64s(self.1[r], rhs.1[r]);
        }
        Mask(s, m)
    }

    /// The correctly rounded square root (as `f64::sqrt`).
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        let (s, mut out) = (self.0, self.1);
        for r in 0..REGISTERS {
            out[r] = s.sqrt_f64s(self.1[r]);
        }
        V(s, out)
    }

    /// `f64::sin_cos` of every lane (libm's, so bit for bit the scalar code's),
    /// computed out of line: one call per register instead of one per lane.
    #[inline(always)]
    pub fn sin_cos(self) -> (Self, Self) {
        let (mut x, mut sin, mut cos) = (F64x::splat(0.0), F64x::splat(0.0), F64x::splat(0.0));
        self.store(&mut x, 0);
        sin_cos_lanes(&x, Self::WIDTH, &mut sin, &mut cos);
        (V::load(self.0, &sin, 0), V::load(self.0, &cos, 0))
    }

    /// `f` (a libm function) of every lane, one lane at a time: the lane path's
    /// results stay bit for bit the scalar path's.
    #[inline(always)]
    pub fn map_lanes(self, f: fn(f64) -> f64) -> Self {
        let mut x = F64x::splat(0.0);
        self.store(&mut x, 0);
        for l in 0..Self::WIDTH {
            x.0[l] = f(x.0[l]);
        }
        V::load(self.0, &x, 0)
    }
}

macro_rules! v_op {
    ($trait:ident, $method:ident, $simd:ident) => {
        impl<S: pulp::Simd> $trait for V<S> {
            type Output = V<S>;
            #[inline(always)]
            fn $method(self, rhs: V<S>) -> V<S> {
                let (s, mut out) = (self.0, self.1);
                for r in 0..REGISTERS {
                    out[r] = s.$simd(self.1[r], rhs.1[r]);
                }
                V(s, out)
            }
        }
        impl<S: pulp::Simd> $trait<V<S>> for f64 {
            type Output = V<S>;
            #[inline(always)]
            fn $method(self, rhs: V<S>) -> V<S> {
                V::splat(rhs.0, self).$method(rhs)
            }
        }
        impl<S: pulp::Simd> $trait<f64> for V<S> {
            type Output = V<S>;
            #[inline(always)]
            fn $method(self, rhs: f64) -> V<S> {
                let b = V::splat(self.0, rhs);
                self.$method(b)
            }
        }
    };
}

v_op!(Add, add, add_f64s);
v_op!(Sub, sub, sub_f64s);
v_op!(Mul, mul, mul_f64s);
v_op!(Div, div, div_f64s);

impl<S: pulp::Simd> Neg for V<S> {
    type Output = V<S>;
    #[inline(always)]
    fn neg(self) -> V<S> {
        let (s, mut out) = (self.0, self.1);
        for r in 0..REGISTERS {
            out[r] = s.neg_f64s(self.1[r]);
        }
        V(s, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lane_ops_are_the_scalar_ops_in_every_lane() {
        let a = F64x::from_fn(|l| 0.1 * l as f64 - 0.35);
        let b = F64x::from_fn(|l| 1.0 / (l as f64 + 3.0));
        struct Op(F64x, F64x);
        impl LaneOp for Op {
            type Output = (F64x, F64x);
            #[inline(always)]
            fn run<S: pulp::Simd>(self, simd: S) -> (F64x, F64x) {
                let mut out = (F64x::splat(0.0), F64x::splat(0.0));
                for c in 0..V::<S>::CHUNKS {
                    let (a, b) = (V::load(simd, &self.0, c), V::load(simd, &self.1, c));
                    (a * b + 2.0 * a - b / 7.0).store(&mut out.0, c);
                    (-a).abs().store(&mut out.1, c);
                }
                out
            }
        }
        let kernel = Kernel::detect();
        let got = kernel.run(Op(a, b));
        for l in 0..LANES {
            let (x, y) = (a.0[l], b.0[l]);
            assert_eq!(got.0 .0[l].to_bits(), (x * y + 2.0 * x - y / 7.0).to_bits());
            assert_eq!(got.1 .0[l], x.abs());
        }
        assert!(["avx512", "avx2", "portable"].contains(&kernel.isa()));
        assert_eq!(Kernel::named("portable").map(|k| k.isa()), Some("portable"));
        assert!(Kernel::named("sse9").is_none());
    }
}
