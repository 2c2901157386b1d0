//! The numbers every model, controller and process is written in, once: [`Real`] is
//! `f64` for one env (one lane, `select` is an `if`) and [`V`](super::simd::V) for a
//! register of lanes under the batch's instruction set. Both have only IEEE operations
//! in the order written (Rust never contracts to FMA) and libm's `sin_cos` and `exp`
//! bits, so code generic over `Real` gives the one env and each lane the same bits.
//!
//! ```
//! use auv_core::sim::real::Real;
//! /// Paper A's unit-slope dead zone, for one env and for lanes alike.
//! fn dead_zone<R: Real>(t: R, b_minus: R, b_plus: R) -> R {
//!     let zero = t.splat(0.0);
//!     R::select(t.ge(b_plus), t - b_plus, R::select(t.le(b_minus), t - b_minus, zero))
//! }
//! assert_eq!(dead_zone(3.0, -1.0, 2.0), 1.0);
//! ```
//!
//! Data that lanes keep between calls is declared once with [`lane_struct!`] as a
//! struct generic over its number type: `f64` in one env, [`F64x`] (one value per lane)
//! in the batch, `V<S>` in registers; the macro writes the loads, stores and lane
//! accessors.

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::lane_exp::LaneExp;
use super::simd::{F64x, LANES, V};

/// A real number of one lane (`f64`) or of a register of lanes (`V<S>`).
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// Which lanes a comparison held in (`bool` for one lane; false where NaN).
    type Mask: Copy;

    /// `v` in every lane (of this value's instruction set).
    fn splat(self, v: f64) -> Self;
    /// |x| (the sign bit cleared).
    fn abs(self) -> Self;
    /// The correctly rounded square root.
    fn sqrt(self) -> Self;
    /// Lanes where `self < rhs`.
    fn lt(self, rhs: Self) -> Self::Mask;
    /// Lanes where `self > rhs`.
    fn gt(self, rhs: Self) -> Self::Mask;
    /// Lanes where `self <= rhs`.
    fn le(self, rhs: Self) -> Self::Mask;
    /// Lanes where `self >= rhs`.
    fn ge(self, rhs: Self) -> Self::Mask;
    /// Lanes where `self` is +-0.
    fn is_zero(self) -> Self::Mask;
    /// `if_true` in the lanes of `mask`, `if_false` elsewhere.
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;
    /// libm's sin and cos of every lane.
    fn sin_cos(self) -> (Self, Self);
    /// libm's exp of each value, in place (`how` picks the lanes' bit-exact port).
    fn exp_each(xs: &mut [Self], how: LaneExp);
    /// `f` (a libm function) of every lane.
    fn map_lanes(self, f: fn(f64) -> f64) -> Self;
    /// Whether |x| > `t` in any lane (a gate for rare branches; NaN is not above).
    fn any_abs_above(self, t: f64) -> bool;

    /// `f64::clamp` for `lo <= hi` (`lo` below `lo`, `hi` above `hi`, NaN kept); no
    /// panic for `lo > hi` (then `hi`).
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        let low = Self::select(self.lt(lo), lo, self);
        Self::select(low.gt(hi), hi, low)
    }
}

impl Real for f64 {
    type Mask = bool;

    #[inline(always)]
    fn splat(self, v: f64) -> f64 {
        v
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn lt(self, rhs: f64) -> bool {
        self < rhs
    }
    #[inline(always)]
    fn gt(self, rhs: f64) -> bool {
        self > rhs
    }
    #[inline(always)]
    fn le(self, rhs: f64) -> bool {
        self <= rhs
    }
    #[inline(always)]
    fn ge(self, rhs: f64) -> bool {
        self >= rhs
    }
    #[inline(always)]
    fn is_zero(self) -> bool {
        self == 0.0
    }
    #[inline(always)]
    fn select(mask: bool, if_true: f64, if_false: f64) -> f64 {
        if mask {
            if_true
        } else {
            if_false
        }
    }
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn exp_each(xs: &mut [f64], _how: LaneExp) {
        for x in xs {
            *x = x.exp();
        }
    }
    #[inline(always)]
    fn map_lanes(self, f: fn(f64) -> f64) -> f64 {
        f(self)
    }
    #[inline(always)]
    fn any_abs_above(self, t: f64) -> bool {
        self.abs() > t
    }
}

impl<S: pulp::Simd> Real for V<S> {
    type Mask = super::simd::Mask<S>;

    #[inline(always)]
    fn splat(self, v: f64) -> Self {
        V::splat(self.0, v)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        V::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        V::sqrt(self)
    }
    #[inline(always)]
    fn lt(self, rhs: Self) -> Self::Mask {
        V::lt(self, rhs)
    }
    #[inline(always)]
    fn gt(self, rhs: Self) -> Self::Mask {
        V::gt(self, rhs)
    }
    #[inline(always)]
    fn le(self, rhs: Self) -> Self::Mask {
        V::le(self, rhs)
    }
    #[inline(always)]
    fn ge(self, rhs: Self) -> Self::Mask {
        V::ge(self, rhs)
    }
    #[inline(always)]
    fn is_zero(self) -> Self::Mask {
        V::eq(self, V::splat(self.0, 0.0))
    }
    #[inline(always)]
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self {
        mask.select(if_true, if_false)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        V::sin_cos(self)
    }
    #[inline(always)]
    fn exp_each(xs: &mut [Self], how: LaneExp) {
        V::exp_each(xs, how)
    }
    #[inline(always)]
    fn map_lanes(self, f: fn(f64) -> f64) -> Self {
        V::map_lanes(self, f)
    }
    #[inline(always)]
    fn any_abs_above(self, t: f64) -> bool {
        V::any_abs_above(self, t)
    }
}

/// Where generic code keeps values between calls, and reads and writes them: one
/// env's `f64`s ([`One`]) or register `chunk` of a lane group's [`F64x`]s ([`Chunk`]).
pub trait Lanes: Copy {
    /// The numbers it computes on.
    type R: Real;
    /// What it keeps one number in.
    type Store: Copy;
    /// The kept value.
    fn load(self, x: &Self::Store) -> Self::R;
    /// Keeps `v`.
    fn store(self, x: &mut Self::Store, v: Self::R);
    /// `v` in every lane.
    fn splat(self, v: f64) -> Self::R;
}

/// One env: values kept as `f64`.
#[derive(Debug, Clone, Copy, Default)]
pub struct One;

impl Lanes for One {
    type R = f64;
    type Store = f64;

    #[inline(always)]
    fn load(self, x: &f64) -> f64 {
        *x
    }
    #[inline(always)]
    fn store(self, x: &mut f64, v: f64) {
        *x = v;
    }
    #[inline(always)]
    fn splat(self, v: f64) -> f64 {
        v
    }
}

/// Register `.1` of lane groups kept as [`F64x`], under instruction set `.0`.
#[derive(Debug, Clone, Copy)]
pub struct Chunk<S>(pub S, pub usize);

impl<S: pulp::Simd> Lanes for Chunk<S> {
    type R = V<S>;
    type Store = F64x;

    #[inline(always)]
    fn load(self, x: &F64x) -> V<S> {
        V::load(self.0, x, self.1)
    }
    #[inline(always)]
    fn store(self, x: &mut F64x, v: V<S>) {
        v.store(x, self.1)
    }
    #[inline(always)]
    fn splat(self, v: f64) -> V<S> {
        V::splat(self.0, v)
    }
}

/// What a lane group keeps of [`LANES`] envs' values of one shape (`Lane`): gathered
/// from them and scattered back, lane by lane.
pub trait LaneStore: Sized {
    /// The same shape for one env.
    type Lane;
    /// Lane `l` takes `v` (nothing past the end; a shorter `v` sets what it has).
    fn gather_lane(&mut self, l: usize, v: &Self::Lane);
    /// Lane `l` (the last lane past the end) written into `v`.
    fn scatter_lane(&self, l: usize, v: &mut Self::Lane);
    /// `v` in every lane.
    fn splat_lane(v: &Self::Lane) -> Self;
}

/// A [`LaneStore`] of fixed shape that registers hold: loaded and stored as `Reg<S>`.
pub trait RegStore: LaneStore {
    /// The same shape in registers.
    type Reg<S: pulp::Simd>: Copy;
    /// Register `chunk` of every value.
    fn load<S: pulp::Simd>(&self, simd: S, chunk: usize) -> Self::Reg<S>;
    /// Writes register `chunk` of every value.
    fn store<S: pulp::Simd>(&mut self, v: Self::Reg<S>, chunk: usize);
    /// Takes `new`'s values in the lanes of register `chunk` where `due` is not zero.
    fn take_where<S: pulp::Simd>(&mut self, new: &Self, due: V<S>, chunk: usize);
}

impl LaneStore for F64x {
    type Lane = f64;

    #[inline(always)]
    fn gather_lane(&mut self, l: usize, v: &f64) {
        if let Some(x) = self.0.get_mut(l) {
            *x = *v;
        }
    }
    #[inline(always)]
    fn scatter_lane(&self, l: usize, v: &mut f64) {
        *v = self.0[l.min(LANES - 1)];
    }
    #[inline(always)]
    fn splat_lane(v: &f64) -> Self {
        F64x::splat(*v)
    }
}

impl RegStore for F64x {
    type Reg<S: pulp::Simd> = V<S>;

    #[inline(always)]
    fn load<S: pulp::Simd>(&self, simd: S, chunk: usize) -> V<S> {
        V::load(simd, self, chunk)
    }
    #[inline(always)]
    fn store<S: pulp::Simd>(&mut self, v: V<S>, chunk: usize) {
        v.store(self, chunk)
    }
    #[inline(always)]
    fn take_where<S: pulp::Simd>(&mut self, new: &Self, due: V<S>, chunk: usize) {
        let s = due.0;
        due.select_zero(V::load(s, self, chunk), V::load(s, new, chunk))
            .store(self, chunk);
    }
}

/// A shape setting, the same in every lane of a group (its members share their shape):
/// kept from the first lane.
impl LaneStore for bool {
    type Lane = bool;

    #[inline(always)]
    fn gather_lane(&mut self, _l: usize, _v: &bool) {}
    #[inline(always)]
    fn scatter_lane(&self, _l: usize, v: &mut bool) {
        *v = *self;
    }
    #[inline(always)]
    fn splat_lane(v: &bool) -> Self {
        *v
    }
}

impl<T: LaneStore, const N: usize> LaneStore for [T; N] {
    type Lane = [T::Lane; N];

    #[inline(always)]
    fn gather_lane(&mut self, l: usize, v: &Self::Lane) {
        for i in 0..N {
            self[i].gather_lane(l, &v[i]);
        }
    }
    #[inline(always)]
    fn scatter_lane(&self, l: usize, v: &mut Self::Lane) {
        for i in 0..N {
            self[i].scatter_lane(l, &mut v[i]);
        }
    }
    #[inline(always)]
    fn splat_lane(v: &Self::Lane) -> Self {
        std::array::from_fn(|i| T::splat_lane(&v[i]))
    }
}

impl<T: RegStore, const N: usize> RegStore for [T; N] {
    type Reg<S: pulp::Simd> = [T::Reg<S>; N];

    #[inline(always)]
    fn load<S: pulp::Simd>(&self, simd: S, chunk: usize) -> Self::Reg<S> {
        let mut out = [self[0].load(simd, chunk); N];
        for i in 1..N {
            out[i] = self[i].load(simd, chunk);
        }
        out
    }
    #[inline(always)]
    fn store<S: pulp::Simd>(&mut self, v: Self::Reg<S>, chunk: usize) {
        for i in 0..N {
            self[i].store(v[i], chunk);
        }
    }
    #[inline(always)]
    fn take_where<S: pulp::Simd>(&mut self, new: &Self, due: V<S>, chunk: usize) {
        for i in 0..N {
            self[i].take_where(&new[i], due, chunk);
        }
    }
}

/// A list of the same length in every lane of a group (its members share their shape).
impl<T: LaneStore> LaneStore for Vec<T> {
    type Lane = Vec<T::Lane>;

    #[inline(always)]
    fn gather_lane(&mut self, l: usize, v: &Self::Lane) {
        for (x, v) in self.iter_mut().zip(v) {
            x.gather_lane(l, v);
        }
    }
    #[inline(always)]
    fn scatter_lane(&self, l: usize, v: &mut Self::Lane) {
        for (x, v) in self.iter().zip(v.iter_mut()) {
            x.scatter_lane(l, v);
        }
    }
    #[inline(always)]
    fn splat_lane(v: &Self::Lane) -> Self {
        v.iter().map(T::splat_lane).collect()
    }
}

impl<T: LaneStore> LaneStore for Option<T> {
    type Lane = Option<T::Lane>;

    #[inline(always)]
    fn gather_lane(&mut self, l: usize, v: &Self::Lane) {
        if let (Some(x), Some(v)) = (self, v) {
            x.gather_lane(l, v);
        }
    }
    #[inline(always)]
    fn scatter_lane(&self, l: usize, v: &mut Self::Lane) {
        if let (Some(x), Some(v)) = (self, v) {
            x.scatter_lane(l, v);
        }
    }
    #[inline(always)]
    fn splat_lane(v: &Self::Lane) -> Self {
        v.as_ref().map(T::splat_lane)
    }
}

/// Declares a struct generic over its number type `T` whose fields are `T`, arrays,
/// lists or options of them (or `bool` shape settings), and implements from the one
/// declaration what a lane group does with `Name<F64x>`: [`LaneStore`] (gather from
/// and scatter to `Name<f64>`, lane by lane) and, with `regs` before `struct` (fields
/// of `T` and arrays of `T` only), [`RegStore`] (load and store `Name<V<S>>`).
#[macro_export]
macro_rules! lane_struct {
    (
        $(#[$meta:meta])*
        $vis:vis regs struct $name:ident<$t:ident $(= $default:ty)?> {
            $($(#[$fmeta:meta])* $fvis:vis $field:ident: $ty:ty),* $(,)?
        }
    ) => {
        $crate::lane_struct! {
            $(#[$meta])*
            $vis struct $name<$t $(= $default)?> { $($(#[$fmeta])* $fvis $field: $ty),* }
        }

        impl $crate::sim::real::RegStore for $name<$crate::sim::simd::F64x> {
            type Reg<S: pulp::Simd> = $name<$crate::sim::simd::V<S>>;

            #[inline(always)]
            fn load<S: pulp::Simd>(&self, simd: S, chunk: usize) -> Self::Reg<S> {
                $name { $($field: $crate::sim::real::RegStore::load(&self.$field, simd, chunk)),* }
            }
            #[inline(always)]
            fn store<S: pulp::Simd>(&mut self, v: Self::Reg<S>, chunk: usize) {
                $($crate::sim::real::RegStore::store(&mut self.$field, v.$field, chunk);)*
            }
            #[inline(always)]
            fn take_where<S: pulp::Simd>(&mut self, new: &Self, due: $crate::sim::simd::V<S>, chunk: usize) {
                $($crate::sim::real::RegStore::take_where(&mut self.$field, &new.$field, due, chunk);)*
            }
        }
    };
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident<$t:ident $(= $default:ty)?> {
            $($(#[$fmeta:meta])* $fvis:vis $field:ident: $ty:ty),* $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis struct $name<$t $(= $default)?> {
            $($(#[$fmeta])* $fvis $field: $ty),*
        }

        impl $crate::sim::real::LaneStore for $name<$crate::sim::simd::F64x> {
            type Lane = $name<f64>;

            #[inline(always)]
            fn gather_lane(&mut self, l: usize, v: &Self::Lane) {
                $($crate::sim::real::LaneStore::gather_lane(&mut self.$field, l, &v.$field);)*
            }
            #[inline(always)]
            fn scatter_lane(&self, l: usize, v: &mut Self::Lane) {
                $($crate::sim::real::LaneStore::scatter_lane(&self.$field, l, &mut v.$field);)*
            }
            #[inline(always)]
            fn splat_lane(v: &Self::Lane) -> Self {
                $name { $($field: $crate::sim::real::LaneStore::splat_lane(&v.$field)),* }
            }
        }
    };
}

/// Lanes `0..n` from `values` and the rest copies of the first (harmless values whose
/// results are dropped), and `n` (at most [`LANES`]); `None` without values.
pub fn gather<'a, T: LaneStore>(values: impl IntoIterator<Item = &'a T::Lane>) -> Option<(T, usize)>
where
    T::Lane: 'a,
{
    let mut it = values.into_iter();
    let mut out = T::splat_lane(it.next()?);
    let mut n = 1;
    for (l, v) in (1..LANES).zip(it) {
        out.gather_lane(l, v);
        n = l + 1;
    }
    Some((out, n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::simd::{Kernel, LaneOp};

    crate::lane_struct! {
        #[derive(Debug, Clone, Copy, PartialEq)]
        regs struct Pair<T> {
            a: T,
            b: [T; 2],
        }
    }

    /// The same generic function on f64 and on lanes.
    fn f<R: Real>(x: R, y: R) -> R {
        let zero = x.splat(0.0);
        let d = R::select(x.gt(y), x - y, zero);
        (d * d + 1.5).sqrt() / (x.abs() + 1.0) + x.clamp(-y.abs(), y.abs())
    }

    #[test]
    fn generic_code_gives_each_lane_the_one_lane_bits() {
        let xs = [0.3, -2.0, f64::NAN, 0.0, -0.0, 7.5, 1e300, -1e-300];
        let ys = [0.1, 3.0, 1.0, -0.0, 2.0, f64::INFINITY, -4.0, 0.5];
        let rows: Vec<Pair<f64>> = (0..LANES)
            .map(|l| Pair {
                a: xs[l],
                b: [ys[l], 2.0 * ys[l]],
            })
            .collect();
        let pair: Pair<F64x> = gather(&rows).unwrap().0;
        struct Op(Pair<F64x>);
        impl LaneOp for Op {
            type Output = F64x;
            #[inline(always)]
            fn run<S: pulp::Simd>(self, simd: S) -> F64x {
                let mut out = F64x::splat(0.0);
                for c in 0..V::<S>::CHUNKS {
                    let p = self.0.load(simd, c);
                    f(p.a, p.b[0]).store(&mut out, c);
                }
                out
            }
        }
        for isa in ["portable", "avx2", "avx512"] {
            let Some(kernel) = Kernel::named(isa) else { continue };
            let got = kernel.run(Op(pair));
            for l in 0..LANES {
                assert_eq!(got.0[l].to_bits(), f(xs[l], ys[l]).to_bits(), "{isa} lane {l}");
            }
        }
        let mut third = Pair { a: 0.0, b: [0.0; 2] };
        pair.scatter_lane(1, &mut third);
        assert_eq!(third, rows[1]);
        assert_eq!(<f64 as Real>::clamp(0.5, 2.0, 1.0), 1.0, "no panic for lo > hi");
    }

    #[test]
    fn gather_fills_missing_lanes_with_the_first() {
        let (x, n): (F64x, usize) = gather(&[4.0, 5.0]).unwrap();
        assert_eq!((x.0, n), ([4.0, 5.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0], 2));
        assert!(gather::<F64x>(&[]).is_none());
        let (v, _): (Vec<F64x>, usize) = gather(&[vec![1.0, 2.0], vec![3.0, 4.0]]).unwrap();
        assert_eq!((v[0].0[1], v[1].0[1], v[1].0[7]), (3.0, 4.0, 2.0));
    }
}
