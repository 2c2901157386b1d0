//! Actuator nonlinearities on the commanded generalized forces: an optional
//! symmetric saturation followed by Paper A's asymmetric unit-slope dead zone (A.2).

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};

/// Per-channel unit-slope dead zone `D(tau) = tau - clip(tau, b_minus, b_plus)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeadZone {
    /// Lower break points b- [N, N, N m], each <= 0. Default: Paper A's narrow dead zone.
    pub b_minus: [f64; 3],
    /// Upper break points b+ [N, N, N m], each >= 0.
    pub b_plus: [f64; 3],
}

impl Default for DeadZone {
    fn default() -> Self {
        Self {
            b_minus: [-2.5, -2.5, -1.2],
            b_plus: [2.0, 2.0, 1.0],
        }
    }
}

impl DeadZone {
    /// Paper A's wide dead zone, about 2.5x the default widths (A.2).
    pub fn wide() -> Self {
        Self {
            b_minus: [-6.0, -6.0, -2.5],
            b_plus: [5.0, 5.0, 2.0],
        }
    }

    /// Rejects b- > 0, b+ < 0 and non-finite break points.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        for i in 0..3 {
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

    /// The force that reaches the vehicle for command `tau`.
    pub fn apply(&self, tau: &[f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| {
            let t = tau[i];
            if t >= self.b_plus[i] {
                t - self.b_plus[i]
            } else if t <= self.b_minus[i] {
                t - self.b_minus[i]
            } else {
                0.0
            }
        })
    }

    /// Whether channel `i` of `tau` lies strictly inside the dead band.
    pub fn in_band(&self, tau: &[f64; 3], i: usize) -> bool {
        tau[i] > self.b_minus[i] && tau[i] < self.b_plus[i]
    }
}

/// Symmetric actuator limits |tau_i| <= limit_i, applied before the dead zone.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Saturation {
    /// Whether the limits are applied (off in Paper A's scenario).
    pub enabled: bool,
    /// Limits [N, N, N m], each > 0.
    pub limit: [f64; 3],
}

impl Default for Saturation {
    fn default() -> Self {
        Self {
            enabled: false,
            limit: [50.0, 500.0, 100.0],
        }
    }
}

impl Saturation {
    /// Rejects non-positive or non-finite limits.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        for (i, &l) in self.limit.iter().enumerate() {
            if !(l.is_finite() && l > 0.0) {
                return Err(CoreError::config(
                    format!("{prefix}limit[{i}]"),
                    format!("must be finite and > 0, got {l}"),
                ));
            }
        }
        Ok(())
    }

    /// The command clipped to the limits (unchanged when disabled).
    pub fn apply(&self, tau: &[f64; 3]) -> [f64; 3] {
        if !self.enabled {
            return *tau;
        }
        std::array::from_fn(|i| tau[i].clamp(-self.limit[i], self.limit[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_zone_has_the_three_branches_of_a2() {
        let dz = DeadZone::default();
        // Above b+: shifted by b+; inside: zero; below b-: shifted by b-.
        assert_eq!(dz.apply(&[5.0, 2.0, 1.5]), [3.0, 0.0, 0.5]);
        assert_eq!(dz.apply(&[1.9, -2.4, 0.0]), [0.0, 0.0, 0.0]);
        assert_eq!(dz.apply(&[-3.0, -2.5, -2.2])[..2], [-0.5, 0.0]);
        assert!((dz.apply(&[0.0, 0.0, -2.2])[2] + 1.0).abs() < 1e-12);
        assert!(dz.in_band(&[1.9, 0.0, 0.0], 0));
        assert!(!dz.in_band(&[2.0, 0.0, 0.0], 0));
    }

    #[test]
    fn dead_zone_is_continuous_and_unit_slope_outside_the_band() {
        let dz = DeadZone::wide();
        for i in 0..3 {
            let eps = 1e-9;
            let mut at = [0.0; 3];
            at[i] = dz.b_plus[i] + eps;
            assert!(dz.apply(&at)[i].abs() < 2e-9);
            let mut a = [0.0; 3];
            let mut b = [0.0; 3];
            a[i] = -20.0;
            b[i] = -21.0;
            assert!((dz.apply(&a)[i] - dz.apply(&b)[i] - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn dead_zone_validation_names_the_channel() {
        let dz = DeadZone {
            b_minus: [-1.0, 0.5, -1.0],
            ..DeadZone::default()
        };
        let err = dz.validate("dead_zone.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "dead_zone.b_minus[1]"));
        let dz = DeadZone {
            b_plus: [1.0, 1.0, -0.1],
            ..DeadZone::default()
        };
        assert!(dz.validate("").is_err());
    }

    #[test]
    fn saturation_clips_only_when_enabled() {
        let mut s = Saturation {
            enabled: false,
            limit: [1.0, 1.0, 1.0],
        };
        assert_eq!(s.apply(&[5.0, -5.0, 0.5]), [5.0, -5.0, 0.5]);
        s.enabled = true;
        assert_eq!(s.apply(&[5.0, -5.0, 0.5]), [1.0, -1.0, 0.5]);
    }
}
