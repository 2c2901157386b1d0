//! The ROV's sea (`sea`): a current, off by default ([`crate::processes::current`]) on
//! [x, y, z] (NED). The damping acts on the relative velocity v_r = v - v_c with
//! v_c = J(psi)^T [V_x, V_y, V_z, 0] (body frame), so the current adds
//! d_c = h(v_r) - h(v) to the disturbance d (B.1: M v' + k + h + d = tau), evaluated
//! at each physics step's start and held over it [CHOICE: the Coriolis terms keep the
//! vehicle's velocity; the current's acceleration exerts no force]. The records'
//! `disturbance` includes it.

use serde::{Deserialize, Serialize};

use crate::error::CoreResult;
use crate::processes::current::{Current, CurrentConfig};
use crate::vehicles::rov::model::{damping_of, RovCoefficients};

/// The ROV's sea. Default: no current.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RovSeaConfig {
    /// The current on [x, y, z] (NED). Default off; when on, each horizontal axis
    /// starts in [-0.1, 0.1] m/s and moves to [-0.3, 0.3] m/s (up to 0.42 m/s, 0.8
    /// knot), starting at 10 to 25 s (within the `benchmark` scenario's 30 s) over 0
    /// to 10 s; none vertically ([CHOICE]: a
    /// tidal current turning during a dive, within what a work-class ROV holds station in).
    pub current: CurrentConfig<3>,
}

impl Default for RovSeaConfig {
    fn default() -> Self {
        Self {
            current: CurrentConfig {
                enabled: false,
                initial_range: [[-0.1, 0.1], [-0.1, 0.1], [0.0, 0.0]],
                final_range: [[-0.3, 0.3], [-0.3, 0.3], [0.0, 0.0]],
                change_time_range: [10.0, 25.0],
                ramp_duration_range: [0.0, 10.0],
            },
        }
    }
}

impl RovSeaConfig {
    /// Checks every value; the error names the key.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        self.current.validate(&format!("{prefix}current."))
    }

    /// Whether a current acts.
    pub fn any(&self) -> bool {
        self.current.enabled
    }

    /// The sea of episode `seed` with physics step `dt` [s].
    pub fn process(&self, seed: u64, dt: f64) -> RovSea {
        RovSea {
            current: self.current.process(seed, dt),
        }
    }
}

/// One episode's sea.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RovSea {
    /// The current, if any.
    pub current: Option<Current<3>>,
}

impl RovSea {
    /// Adds the current's d_c over physics step `step` to `d`, for a vehicle at
    /// `state` [x, y, z, psi, v_x, v_y, v_z, w_z] with model coefficients `c`.
    #[inline]
    pub fn add_to(&self, step: u64, state: &[f64; 8], c: &RovCoefficients<f64>, d: &mut [f64; 4]) {
        let Some(current) = &self.current else {
            return;
        };
        let [vx, vy, vz] = current.velocity(step);
        let (s, co) = state[3].sin_cos();
        let v = [state[4], state[5], state[6], state[7]];
        let relative = [v[0] - (co * vx + s * vy), v[1] - (-s * vx + co * vy), v[2] - vz, v[3]];
        let (h_r, h) = (damping_of(c, &relative), damping_of(c, &v));
        for i in 0..4 {
            d[i] += h_r[i] - h[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicles::rov::model::rotate_z;
    use crate::vehicles::rov::RovParams;

    #[test]
    fn a_current_is_the_damping_of_the_relative_velocity() {
        let cfg = RovSeaConfig {
            current: CurrentConfig {
                enabled: true,
                ..RovSeaConfig::default().current
            },
        };
        let sea = cfg.process(9, 0.001);
        let c = RovCoefficients::of(&RovParams::default());
        let psi: f64 = 0.7;
        let [vx, vy, vz] = sea.current.unwrap().velocity(0);
        // A vehicle drifting with the water (its NED velocity the current's) feels no current force.
        let body = rotate_z((-psi.sin(), psi.cos()), &[vx, vy, vz, 0.0]);
        let ned = rotate_z(psi.sin_cos(), &body);
        assert!((ned[0] - vx).abs() < 1e-15 && (ned[1] - vy).abs() < 1e-15);
        let state = [0.0, 0.0, 0.0, psi, body[0], body[1], body[2], 0.0];
        let mut d = [0.0; 4];
        sea.add_to(0, &state, &c, &mut d);
        let own = damping_of(&c, &[body[0], body[1], body[2], 0.0]);
        for i in 0..4 {
            assert!((d[i] + own[i]).abs() < 1e-12, "{i}: {d:?} {own:?}");
        }
        // At rest in a current of speed V along body x, the drag is -(l V + c V |V|).
        let state = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut d = [0.0; 4];
        sea.add_to(0, &state, &c, &mut d);
        let expected = damping_of(&c, &[-vx, -vy, -vz, 0.0]);
        assert_eq!(d, expected);
        assert!(d[0] * vx <= 0.0, "the water pushes the vehicle along: d = -force");
    }
}
