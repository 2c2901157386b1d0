//! Per-channel actuator nonlinearities, generic over the channel count `N`: a
//! symmetric saturation and Paper A's asymmetric unit-slope dead zone (A.2). A
//! vehicle picks `N` and its units (REMUS: [X, Z, M] in [N, N, N m]; the ROV's
//! saturation: eight thruster commands in units of Omega|Omega|).

use crate::error::{CoreError, CoreResult};
use crate::sim::real::Real;

/// One channel through symmetric limits: `x` clipped to [-limit, limit] (infinite
/// without limits; NaN kept).
#[inline(always)]
pub fn saturate<R: Real>(x: R, limit: R) -> R {
    x.clamp(-limit, limit)
}

/// One channel through the unit-slope dead zone `x - clip(x, b_minus, b_plus)`:
/// shifted by b+ at or above b+, by b- at or below b-, zero between (and for NaN).
#[inline(always)]
pub fn dead_zone<R: Real>(x: R, b_minus: R, b_plus: R) -> R {
    let zero = x.splat(0.0);
    R::select(x.ge(b_plus), x - b_plus, R::select(x.le(b_minus), x - b_minus, zero))
}

/// 1 where |x| is at or beyond `limit` (the channel saturates), else 0.
#[inline(always)]
pub fn saturated<R: Real>(x: R, limit: R) -> R {
    R::select(x.abs().ge(limit), x.splat(1.0), x.splat(0.0))
}

/// 1 where `x` lies strictly inside the dead band (b-, b+), else 0.
#[inline(always)]
pub fn in_band<R: Real>(x: R, b_minus: R, b_plus: R) -> R {
    let (zero, one) = (x.splat(0.0), x.splat(1.0));
    R::select(x.gt(b_minus), R::select(x.lt(b_plus), one, zero), zero)
}

/// Symmetric limits |x_i| <= limit_i, or none.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Saturation<const N: usize> {
    /// Per-channel limits (in the channel's unit), each > 0; `None`: no limit.
    #[serde(with = "option_array")]
    limit: Option<[f64; N]>,
}

impl<const N: usize> Saturation<N> {
    /// Limits `limit` (`None`: pass everything through).
    pub fn new(limit: Option<[f64; N]>) -> Self {
        Self { limit }
    }

    /// The same limit on every channel.
    pub fn uniform(limit: Option<f64>) -> Self {
        Self::new(limit.map(|l| [l; N]))
    }

    /// The limits, `None` when disabled.
    pub fn limits(&self) -> Option<[f64; N]> {
        self.limit
    }

    /// Which channels of `x` are at or beyond their limit (none without limits).
    #[inline]
    pub fn saturated(&self, x: &[f64; N]) -> [bool; N] {
        match &self.limit {
            Some(l) => std::array::from_fn(|i| saturated(x[i], l[i]) != 0.0),
            None => [false; N],
        }
    }

    /// The command clipped to the limits (unchanged without limits).
    #[inline]
    pub fn apply(&self, x: &[f64; N]) -> [f64; N] {
        match &self.limit {
            Some(l) => std::array::from_fn(|i| saturate(x[i], l[i])),
            None => *x,
        }
    }
}

/// Per-channel unit-slope dead zone `D(x) = x - clip(x, b_minus, b_plus)`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DeadZone<const N: usize> {
    /// Lower break points b-, each <= 0.
    #[serde(with = "crate::serde_array")]
    pub b_minus: [f64; N],
    /// Upper break points b+, each >= 0.
    #[serde(with = "crate::serde_array")]
    pub b_plus: [f64; N],
}

impl<const N: usize> DeadZone<N> {
    /// Rejects b- > 0, b+ < 0 and non-finite break points (fields `<prefix>b_minus[i]`, `<prefix>b_plus[i]`).
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        for i in 0..N {
            let (lo, hi) = (self.b_minus[i], self.b_plus[i]);
            if !(lo.is_finite() && lo <= 0.0) {
                return Err(CoreError::config(
                    format!("{prefix}b_minus[{i}]"),
                    format!("must be finite and <= 0, got {lo}"),
                ));
            }
            if !(hi.is_finite() && hi >= 0.0) {
                return Err(CoreError::config(
                    format!("{prefix}b_plus[{i}]"),
                    format!("must be finite and >= 0, got {hi}"),
                ));
            }
        }
        Ok(())
    }

    /// What passes the dead zone for command `x`.
    #[inline]
    pub fn apply(&self, x: &[f64; N]) -> [f64; N] {
        std::array::from_fn(|i| dead_zone(x[i], self.b_minus[i], self.b_plus[i]))
    }

    /// Whether channel `i` of `x` lies strictly inside the dead band.
    #[inline]
    pub fn in_band(&self, x: &[f64; N], i: usize) -> bool {
        in_band(x[i], self.b_minus[i], self.b_plus[i]) != 0.0
    }
}

/// serde for `Option<[f64; N]>` (null or a list of N numbers).
mod option_array {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(serde::Serialize, serde::Deserialize)]
    struct Wrap<const N: usize>(#[serde(with = "crate::serde_array")] [f64; N]);

    pub fn serialize<S: Serializer, const N: usize>(a: &Option<[f64; N]>, s: S) -> Result<S::Ok, S::Error> {
        a.map(Wrap).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Option<[f64; N]>, D::Error> {
        Ok(Option::<Wrap<N>>::deserialize(d)?.map(|w| w.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_zone_has_the_three_branches_of_a2() {
        let dz = DeadZone {
            b_minus: [-2.5, -2.5, -1.2],
            b_plus: [2.0, 2.0, 1.0],
        };
        // Above b+: shifted by b+; inside: zero; below b-: shifted by b-.
        assert_eq!(dz.apply(&[5.0, 2.0, 1.5]), [3.0, 0.0, 0.5]);
        assert_eq!(dz.apply(&[1.9, -2.4, 0.0]), [0.0, 0.0, 0.0]);
        assert_eq!(dz.apply(&[-3.0, -2.5, -2.2])[..2], [-0.5, 0.0]);
        assert!(dz.in_band(&[1.9, 0.0, 0.0], 0));
        assert!(!dz.in_band(&[2.0, 0.0, 0.0], 0));
    }

    #[test]
    fn dead_zone_validation_names_the_channel() {
        let dz = DeadZone {
            b_minus: [-1.0, 0.5],
            b_plus: [1.0, 1.0],
        };
        let err = dz.validate("dead_zone.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "dead_zone.b_minus[1]"));
    }

    #[test]
    fn saturation_clips_only_with_limits_and_round_trips() {
        assert_eq!(Saturation::<3>::new(None).apply(&[5.0, -5.0, 0.5]), [5.0, -5.0, 0.5]);
        let s = Saturation::new(Some([1.0, 2.0, 1.0]));
        assert_eq!(s.apply(&[5.0, -5.0, 0.5]), [1.0, -2.0, 0.5]);
        assert_eq!(Saturation::<2>::uniform(Some(3.0)).apply(&[4.0, -4.0]), [3.0, -3.0]);
        let text = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<Saturation<3>>(&text).unwrap(), s);
    }
}
