//! The REMUS actuators on [X, Z, M] [N, N, N m]: an optional symmetric saturation
//! followed by Paper A's asymmetric unit-slope dead zone (A.2), both the generic
//! per-channel processes of [`crate::processes::actuators`]; here the REMUS's
//! values and its `saturation` config section.

use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};
pub use crate::processes::actuator_dynamics::{ActuatorDynamicsConfig, ActuatorLag};
pub use crate::processes::actuators::Saturation;

/// The REMUS dead zone on [X, Z, M] (break points [N, N, N m]).
pub type DeadZone = crate::processes::actuators::DeadZone<3>;

/// Paper A's narrow dead zone (A.2), the default.
pub fn narrow_dead_zone() -> DeadZone {
    DeadZone {
        b_minus: [-2.5, -2.5, -1.2],
        b_plus: [2.0, 2.0, 1.0],
    }
}

/// Paper A's wide dead zone, about 2.5x the narrow widths (A.2).
pub fn wide_dead_zone() -> DeadZone {
    DeadZone {
        b_minus: [-6.0, -6.0, -2.5],
        b_plus: [5.0, 5.0, 2.0],
    }
}

/// The REMUS actuators' lag on [X, Z, M], off by default. Time constants 1 s: Fossen's
/// `remus100.py` (PythonVehicleSimulator) gives its stern planes and its propeller a
/// first-order lag of 1 s (T_delta, T_n); the generalized forces follow them, so the
/// lag is put on the forces ([CHOICE]: linear at a fixed speed). Rate limits, when
/// switched on: each channel's default saturation limit per second ([CHOICE]).
pub fn default_actuator_dynamics() -> ActuatorDynamicsConfig<3> {
    ActuatorDynamicsConfig::off([1.0; 3], SaturationConfig::default().limit)
}

/// Symmetric actuator limits |tau_i| <= limit_i, applied before the dead zone (`saturation`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SaturationConfig {
    /// Whether the limits are applied (off in Paper A's scenario).
    pub enabled: bool,
    /// Limits [N, N, N m], each > 0.
    pub limit: [f64; 3],
}

impl Default for SaturationConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            limit: [50.0, 500.0, 100.0],
        }
    }
}

impl SaturationConfig {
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

    /// The saturation process (no limits when disabled).
    pub fn process(&self) -> Saturation<3> {
        Saturation::new(self.enabled.then_some(self.limit))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_zone_is_continuous_and_unit_slope_outside_the_band() {
        let dz = wide_dead_zone();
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
        assert!((narrow_dead_zone().apply(&[0.0, 0.0, -2.2])[2] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn saturation_clips_only_when_enabled() {
        let mut s = SaturationConfig {
            enabled: false,
            limit: [1.0, 1.0, 1.0],
        };
        assert_eq!(s.process().apply(&[5.0, -5.0, 0.5]), [5.0, -5.0, 0.5]);
        s.enabled = true;
        assert_eq!(s.process().apply(&[5.0, -5.0, 0.5]), [1.0, -1.0, 0.5]);
        s.limit[1] = -1.0;
        let err = s.validate("saturation.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "saturation.limit[1]"));
    }
}
