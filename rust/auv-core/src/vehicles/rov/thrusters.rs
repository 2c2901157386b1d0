//! The eight thrusters: Bessa's non-symmetric dead zone T = D(u) on the command
//! u = Omega|Omega| (B.2 Eq. 3), the controller-side conversion u = T / m_hat(T)
//! (B.4, no dead-zone inverse), an optional command limit, and their configuration.

use serde::{Deserialize, Serialize};

use super::allocation::{default_matrix, Allocation, THRUSTERS};
use crate::config::{check_positive, check_range};
use crate::error::{CoreError, CoreResult};
pub use crate::processes::actuator_dynamics::{ActuatorDynamicsConfig, ActuatorLag};
pub use crate::processes::actuators::Saturation;
use crate::rng::{self, Stream};

/// The thrusters' lag on their commands u, off by default. Time constant 0.05 s
/// ([CHOICE], a T200-class thruster: MarineGym's `t200.py` lags the rotor speed with a
/// 0.01 s time constant behind a throttle filter of gain 0.43 per control step).
/// Rate limit, when switched on: 200 units per s, four times the default command limit
/// per second ([CHOICE]).
pub fn default_actuator_dynamics() -> ActuatorDynamicsConfig<THRUSTERS> {
    ActuatorDynamicsConfig::off([0.05; THRUSTERS], [200.0; THRUSTERS])
}

/// Per-thruster dead-zone parameters (normalized units, slope about 1 N per unit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ThrusterDeadZoneConfig {
    /// Apply the dead band. Off: delta_l = delta_r = 0 (a linear thruster with slopes m_l, m_r). Default true.
    pub enabled: bool,
    /// Left slope m_l [N per unit of Omega|Omega|], each > 0. Default 0.8.
    pub m_l: [f64; THRUSTERS],
    /// Right slope m_r [N per unit], each > 0. Default 1.0.
    pub m_r: [f64; THRUSTERS],
    /// Left break point delta_l [units], each <= 0. Default -3.
    pub delta_l: [f64; THRUSTERS],
    /// Right break point delta_r [units], each >= 0. Default 2.
    pub delta_r: [f64; THRUSTERS],
    /// Draw each thruster's break points and slopes per episode (stream DeadZone). Default false.
    pub randomize: bool,
    /// Randomized: each break point times U(width_scale_range). Default [0.5, 1.5].
    pub width_scale_range: [f64; 2],
    /// Randomized: each slope times U(1 - r, 1 + r), r in [0, 1). Default 0.2.
    pub slope_range: f64,
}

impl Default for ThrusterDeadZoneConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            m_l: [0.8; THRUSTERS],
            m_r: [1.0; THRUSTERS],
            delta_l: [-3.0; THRUSTERS],
            delta_r: [2.0; THRUSTERS],
            randomize: false,
            width_scale_range: [0.5, 1.5],
            slope_range: 0.2,
        }
    }
}

/// The thruster set: geometry, true dead zones, the controller's slope estimates, limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ThrusterConfig {
    /// Allocation matrix B [rows X, Y, Z (N per N of thrust), N (m)], 4 x 8. Default: B.1's vectored layout.
    pub allocation: [[f64; THRUSTERS]; 4],
    /// The true dead zone D(.) of each thruster.
    pub dead_zone: ThrusterDeadZoneConfig,
    /// Slope estimate m_hat_l used for T < 0 by the conversion u = T / m_hat [N per unit], > 0. Default 0.9.
    pub m_hat_l: [f64; THRUSTERS],
    /// Slope estimate m_hat_r used for T > 0 [N per unit], > 0. Default 0.9.
    pub m_hat_r: [f64; THRUSTERS],
    /// Clip every command to |u| <= command_limit before the dead zone. Default false (Paper B has no limit).
    pub saturate: bool,
    /// Command limit [units], > 0. Default 50.
    pub command_limit: f64,
}

impl Default for ThrusterConfig {
    fn default() -> Self {
        Self {
            allocation: default_matrix(),
            dead_zone: ThrusterDeadZoneConfig::default(),
            m_hat_l: [0.9; THRUSTERS],
            m_hat_r: [0.9; THRUSTERS],
            saturate: false,
            command_limit: 50.0,
        }
    }
}

impl ThrusterConfig {
    /// Checks geometry, dead zones (nominal and, when randomized, the extreme corners) and estimates.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        Allocation::new(&self.allocation, &format!("{prefix}allocation"))?;
        self.nominal_dead_zone().validate(&format!("{prefix}dead_zone."))?;
        let d = &self.dead_zone;
        check_range(
            &format!("{prefix}dead_zone.width_scale_range"),
            d.width_scale_range,
            0.0,
        )?;
        if !(d.slope_range.is_finite() && (0.0..1.0).contains(&d.slope_range)) {
            return Err(CoreError::config(
                format!("{prefix}dead_zone.slope_range"),
                format!("must be in [0, 1), got {}", d.slope_range),
            ));
        }
        if d.width_scale_range[1] > 1e6 {
            return Err(CoreError::config(
                format!("{prefix}dead_zone.width_scale_range"),
                "upper bound must be <= 1e6",
            ));
        }
        check_positive(&format!("{prefix}m_hat_l"), &self.m_hat_l)?;
        check_positive(&format!("{prefix}m_hat_r"), &self.m_hat_r)?;
        check_positive(&format!("{prefix}command_limit"), &[self.command_limit])?;
        Ok(())
    }

    /// The dead zone without randomization (widths zeroed when disabled).
    pub fn nominal_dead_zone(&self) -> ThrusterDeadZone {
        let d = &self.dead_zone;
        let on = if d.enabled { 1.0 } else { 0.0 };
        ThrusterDeadZone {
            m_l: d.m_l,
            m_r: d.m_r,
            delta_l: d.delta_l.map(|v| v * on),
            delta_r: d.delta_r.map(|v| v * on),
        }
    }

    /// The dead zone of the episode with seed `seed` (stream DeadZone); per thruster
    /// the draws are delta_l, delta_r, m_l, m_r.
    pub fn draw_dead_zone(&self, seed: u64) -> ThrusterDeadZone {
        let mut dz = self.nominal_dead_zone();
        let d = &self.dead_zone;
        if d.randomize {
            let mut r = rng::stream(seed, Stream::DeadZone);
            let [lo, hi] = d.width_scale_range;
            let (slo, shi) = (1.0 - d.slope_range, 1.0 + d.slope_range);
            for j in 0..THRUSTERS {
                dz.delta_l[j] *= rng::uniform(&mut r, lo, hi);
                dz.delta_r[j] *= rng::uniform(&mut r, lo, hi);
                dz.m_l[j] *= rng::uniform(&mut r, slo, shi);
                dz.m_r[j] *= rng::uniform(&mut r, slo, shi);
            }
        }
        dz
    }

    /// The controller-side conversion u = T / m_hat(T).
    pub fn conversion(&self) -> CommandConversion {
        CommandConversion {
            m_hat_l: self.m_hat_l,
            m_hat_r: self.m_hat_r,
            delta_l: [0.0; THRUSTERS],
            delta_r: [0.0; THRUSTERS],
        }
    }

    /// The command limit |u_j| <= command_limit on every thruster (none when `saturate` is off).
    pub fn saturation(&self) -> Saturation<THRUSTERS> {
        Saturation::uniform(self.saturate.then_some(self.command_limit))
    }
}

/// Bessa's dead zone of each thruster (B.2 Eq. 3), the true plant values.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ThrusterDeadZone {
    /// Left slopes m_l.
    pub m_l: [f64; THRUSTERS],
    /// Right slopes m_r.
    pub m_r: [f64; THRUSTERS],
    /// Left break points delta_l <= 0.
    pub delta_l: [f64; THRUSTERS],
    /// Right break points delta_r >= 0.
    pub delta_r: [f64; THRUSTERS],
}

impl ThrusterDeadZone {
    /// Rejects m <= 0, delta_l > 0, delta_r < 0 and non-finite values, naming the thruster.
    pub fn validate(&self, prefix: &str) -> CoreResult<()> {
        check_positive(&format!("{prefix}m_l"), &self.m_l)?;
        check_positive(&format!("{prefix}m_r"), &self.m_r)?;
        for j in 0..THRUSTERS {
            let (l, r) = (self.delta_l[j], self.delta_r[j]);
            if !(l.is_finite() && l <= 0.0) {
                return Err(CoreError::config(
                    format!("{prefix}delta_l[{j}]"),
                    format!("must be finite and <= 0, got {l}"),
                ));
            }
            if !(r.is_finite() && r >= 0.0) {
                return Err(CoreError::config(
                    format!("{prefix}delta_r[{j}]"),
                    format!("must be finite and >= 0, got {r}"),
                ));
            }
        }
        Ok(())
    }

    /// Thrust T_j = D(u_j) of every thruster for commands u = Omega|Omega|.
    pub fn apply(&self, u: &[f64; THRUSTERS]) -> [f64; THRUSTERS] {
        std::array::from_fn(|j| {
            let x = u[j];
            if x <= self.delta_l[j] {
                self.m_l[j] * (x - self.delta_l[j])
            } else if x >= self.delta_r[j] {
                self.m_r[j] * (x - self.delta_r[j])
            } else {
                0.0
            }
        })
    }

    /// How many commands lie strictly inside their dead band.
    pub fn count_in_band(&self, u: &[f64; THRUSTERS]) -> u32 {
        (0..THRUSTERS)
            .filter(|&j| u[j] > self.delta_l[j] && u[j] < self.delta_r[j])
            .count() as u32
    }
}

/// u = T / m_hat(T) + delta(T), m_hat = m_hat_r and delta = delta_r for T > 0, m_hat_l
/// and delta_l for T < 0. Paper B's controllers use their slope estimates and no offset
/// (B.4, no dead-zone inverse); the oracle the true dead zone's slopes and break points,
/// its exact inverse ([`CommandConversion::exact`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CommandConversion {
    m_hat_l: [f64; THRUSTERS],
    m_hat_r: [f64; THRUSTERS],
    /// The break points the commands are shifted past (zeros but for the oracle; a
    /// state saved before the oracle existed has none).
    #[serde(default)]
    delta_l: [f64; THRUSTERS],
    #[serde(default)]
    delta_r: [f64; THRUSTERS],
}

impl CommandConversion {
    /// The exact inverse of `dead_zone`: each command lands where the dead zone gives
    /// the desired thrust (zero thrust: zero command, inside the band).
    pub fn exact(dead_zone: &ThrusterDeadZone) -> Self {
        Self {
            m_hat_l: dead_zone.m_l,
            m_hat_r: dead_zone.m_r,
            delta_l: dead_zone.delta_l,
            delta_r: dead_zone.delta_r,
        }
    }

    /// Commands u = Omega|Omega| for desired thrusts `thrust`.
    pub fn commands(&self, thrust: &[f64; THRUSTERS]) -> [f64; THRUSTERS] {
        std::array::from_fn(|j| {
            let t = thrust[j];
            // Without offsets (Paper B) the additions are exact: the commands are t / m_hat.
            if t > 0.0 {
                t / self.m_hat_r[j] + self.delta_r[j]
            } else if t < 0.0 {
                t / self.m_hat_l[j] + self.delta_l[j]
            } else {
                t / self.m_hat_l[j]
            }
        })
    }

    /// Thrusts that commands `u` produce under this conversion's slopes and break points
    /// (without offsets: m_hat(u) u, no dead zone).
    pub fn thrusts(&self, u: &[f64; THRUSTERS]) -> [f64; THRUSTERS] {
        std::array::from_fn(|j| {
            let x = u[j];
            if x > self.delta_r[j] {
                (x - self.delta_r[j]) * self.m_hat_r[j]
            } else if x < self.delta_l[j] {
                (x - self.delta_l[j]) * self.m_hat_l[j]
            } else {
                0.0 * x
            }
        })
    }
}

/// Propeller speed Omega = sgn(u) sqrt(|u|) of a command u = Omega|Omega|.
pub fn propeller_speed(u: f64) -> f64 {
    u.signum() * u.abs().sqrt()
}

/// The whole actuator chain for a body-frame force: allocation, conversion, optional
/// limit, dead zone, and back through B. Returns (commands u, thrusts T, applied force).
pub fn map_generalized_force(
    allocation: &Allocation,
    conversion: &CommandConversion,
    dead_zone: &ThrusterDeadZone,
    saturation: &Saturation<THRUSTERS>,
    tau: &[f64; 4],
) -> ([f64; THRUSTERS], [f64; THRUSTERS], [f64; 4]) {
    let u = saturation.apply(&conversion.commands(&allocation.thrusts(tau)));
    let t = dead_zone.apply(&u);
    (u, t, allocation.force(&t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_zone_has_the_three_branches_of_eq_3() {
        let dz = ThrusterConfig::default().nominal_dead_zone();
        let mut u = [0.0; THRUSTERS];
        u[0] = 5.0; // right branch: 1.0 (5 - 2)
        u[1] = 2.0; // at delta_r: 0
        u[2] = 1.9; // inside
        u[3] = -2.9; // inside
        u[4] = -3.0; // at delta_l: 0
        u[5] = -10.0; // left branch: 0.8 (-10 + 3)
        let t = dz.apply(&u);
        assert_eq!(t[0], 3.0);
        assert_eq!(t[1], 0.0);
        assert_eq!(t[2], 0.0);
        assert_eq!(t[3], 0.0);
        assert_eq!(t[4], 0.0);
        assert!((t[5] + 5.6).abs() < 1e-12);
        // u[2], u[3], u[6], u[7] (zero) are strictly inside the band.
        assert_eq!(dz.count_in_band(&u), 4);
    }

    #[test]
    fn the_exact_conversion_inverts_the_dead_zone_and_the_paper_one_is_unchanged() {
        let cfg = ThrusterConfig::default();
        let dz = cfg.draw_dead_zone(7);
        let exact = CommandConversion::exact(&dz);
        let paper = cfg.conversion();
        for k in 0..50 {
            let t: [f64; THRUSTERS] = std::array::from_fn(|j| ((k * 8 + j) as f64 * 0.37).sin() * 40.0);
            let back = dz.apply(&exact.commands(&t));
            for j in 0..THRUSTERS {
                assert!(
                    (back[j] - t[j]).abs() <= 1e-12 * t[j].abs().max(1.0),
                    "thruster {j}: {} vs {}",
                    back[j],
                    t[j]
                );
            }
            // Paper B's: u = T / m_hat exactly, and back through the slopes alone.
            let u = paper.commands(&t);
            for j in 0..THRUSTERS {
                let m = if t[j] > 0.0 { cfg.m_hat_r[j] } else { cfg.m_hat_l[j] };
                assert_eq!(u[j], t[j] / m);
                assert_eq!(paper.thrusts(&u)[j], u[j] * m);
            }
        }
        assert_eq!(dz.apply(&exact.commands(&[0.0; THRUSTERS])), [0.0; THRUSTERS]);
    }

    #[test]
    fn dead_zone_validation_names_the_thruster() {
        let mut cfg = ThrusterConfig::default();
        cfg.dead_zone.delta_l[3] = 0.5;
        let err = cfg.validate("thrusters.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "thrusters.dead_zone.delta_l[3]"));
        let mut cfg = ThrusterConfig::default();
        cfg.dead_zone.delta_r[7] = -0.1;
        let err = cfg.validate("thrusters.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "thrusters.dead_zone.delta_r[7]"));
        let mut cfg = ThrusterConfig::default();
        cfg.dead_zone.m_l[0] = 0.0;
        let err = cfg.validate("thrusters.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "thrusters.dead_zone.m_l[0]"));
        let mut cfg = ThrusterConfig::default();
        cfg.m_hat_r[2] = -1.0;
        let err = cfg.validate("thrusters.").unwrap_err();
        assert!(matches!(err, CoreError::Config { ref field, .. } if field == "thrusters.m_hat_r[2]"));
    }

    #[test]
    fn chain_is_the_identity_without_dead_zones_and_with_exact_slopes() {
        let mut cfg = ThrusterConfig::default();
        cfg.dead_zone.enabled = false;
        cfg.dead_zone.m_l = cfg.m_hat_l;
        cfg.dead_zone.m_r = cfg.m_hat_r;
        let alloc = Allocation::new(&cfg.allocation, "").unwrap();
        let dz = cfg.nominal_dead_zone();
        for tau in [[10.0, -4.0, 3.0, 0.7], [-25.0, 13.0, -8.0, -2.2], [0.0; 4]] {
            let (_, _, out) = map_generalized_force(&alloc, &cfg.conversion(), &dz, &Saturation::new(None), &tau);
            for i in 0..4 {
                assert!((out[i] - tau[i]).abs() < 1e-9, "{out:?} vs {tau:?}");
            }
        }
    }

    #[test]
    fn dead_zone_swallows_small_forces_and_conversion_uses_the_sign() {
        let cfg = ThrusterConfig::default();
        let alloc = Allocation::new(&cfg.allocation, "").unwrap();
        let dz = cfg.nominal_dead_zone();
        // 1 N of heave spreads 0.25 N over four thrusters: all inside the band.
        let (u, t, out) = map_generalized_force(
            &alloc,
            &cfg.conversion(),
            &dz,
            &Saturation::new(None),
            &[0.0, 0.0, 1.0, 0.0],
        );
        assert!((u[4] - 0.25 / 0.9).abs() < 1e-12);
        assert!(t.iter().all(|&x| x == 0.0) && out.iter().all(|&x| x == 0.0));
        let (u, _, _) = map_generalized_force(
            &alloc,
            &cfg.conversion(),
            &dz,
            &Saturation::uniform(Some(1.0)),
            &[0.0, 0.0, -40.0, 0.0],
        );
        assert_eq!(u[4], -1.0);
        assert!((propeller_speed(-4.0) + 2.0).abs() < 1e-15);
    }

    #[test]
    fn randomized_dead_zones_are_seeded_and_valid() {
        let mut cfg = ThrusterConfig::default();
        cfg.dead_zone.randomize = true;
        let a = cfg.draw_dead_zone(5);
        assert_eq!(a, cfg.draw_dead_zone(5));
        assert_ne!(a, cfg.draw_dead_zone(6));
        a.validate("").unwrap();
        assert!(a.delta_r.iter().all(|&d| (1.0..3.0).contains(&d)));
    }
}
