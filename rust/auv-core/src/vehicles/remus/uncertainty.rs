//! What a REMUS episode draws about its vehicle: the plant's departure from the
//! nominal model and the actuator dead zone, with the config sections (`uncertainty`,
//! `dead_zone`) every REMUS task embeds under the same keys.

use serde::{Deserialize, Serialize};

use super::actuators::{narrow_dead_zone, DeadZone};
use super::params::is_hydrodynamic;
use super::{PlantScales, RemusModel, RemusParams};
use crate::error::{CoreError, CoreResult};
use crate::rng::{self, Stream};

/// How the simulated plant departs from the nominal model (`plant`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UncertaintyConfig {
    /// Fixed per-coefficient multipliers of the plant relative to the nominal model.
    pub scale: PlantScales,
    /// Draw extra multipliers per episode (on top of `scale`).
    pub randomize: bool,
    /// Relative half-width of the per-episode multiplier of each added-mass and
    /// hydrodynamic coefficient: U(1 - r, 1 + r). In [0, 1).
    pub hydro_range: f64,
    /// Relative half-width for the rigid-body mass and inertia. In [0, 1).
    pub rigid_range: f64,
}

impl Default for UncertaintyConfig {
    fn default() -> Self {
        Self {
            scale: PlantScales::default(),
            randomize: false,
            hydro_range: 0.25,
            rigid_range: 0.1,
        }
    }
}

/// The actuator dead zone and its per-episode randomization.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeadZoneConfig {
    /// Lower break points b- [N, N, N m], each <= 0.
    pub b_minus: [f64; 3],
    /// Upper break points b+ [N, N, N m], each >= 0.
    pub b_plus: [f64; 3],
    /// Multiply each of the six break points by U(scale_range) per episode.
    pub randomize: bool,
    /// Range of the break-point multiplier; [0.5, 2.5] spans Paper A's narrow and wide zones.
    pub scale_range: [f64; 2],
}

impl Default for DeadZoneConfig {
    fn default() -> Self {
        let dz = narrow_dead_zone();
        Self {
            b_minus: dz.b_minus,
            b_plus: dz.b_plus,
            randomize: false,
            scale_range: [0.5, 2.5],
        }
    }
}

impl DeadZoneConfig {
    /// The nominal (not randomized) dead zone.
    pub fn nominal(&self) -> DeadZone {
        DeadZone {
            b_minus: self.b_minus,
            b_plus: self.b_plus,
        }
    }
}

impl UncertaintyConfig {
    /// Rejects `hydro_range` or `rigid_range` outside [0, 1) (field `uncertainty.<name>`).
    pub fn validate_ranges(&self) -> CoreResult<()> {
        for (name, r) in [("hydro_range", self.hydro_range), ("rigid_range", self.rigid_range)] {
            if !(r.is_finite() && (0.0..1.0).contains(&r)) {
                return Err(CoreError::config(
                    format!("uncertainty.{name}"),
                    format!("must be in [0, 1), got {r}"),
                ));
            }
        }
        Ok(())
    }
}

/// The simulated REMUS of episode seed `seed`: `plant` scaled by `u.scale` and, when
/// randomized, by U(1 +- range) per coefficient (stream Plant).
pub fn draw_plant(u: &UncertaintyConfig, plant: &RemusParams, seed: u64) -> CoreResult<RemusModel> {
    let mut scales = u.scale;
    if u.randomize {
        let mut r = rng::stream(seed, Stream::Plant);
        for (name, s) in scales.entries_mut() {
            let half = if is_hydrodynamic(name) {
                u.hydro_range
            } else {
                u.rigid_range
            };
            *s *= rng::uniform(&mut r, 1.0 - half, 1.0 + half);
        }
    }
    // Validation checked the extreme corners, so this cannot fail for a validated config.
    RemusModel::new(&plant.scaled(&scales), "uncertainty.")
}

/// The REMUS dead zone of episode seed `seed`: nominal break points, each scaled by
/// U(scale_range) when randomized (stream DeadZone).
pub fn draw_dead_zone(cfg: &DeadZoneConfig, seed: u64) -> DeadZone {
    let mut dz = cfg.nominal();
    if cfg.randomize {
        let mut r = rng::stream(seed, Stream::DeadZone);
        let [lo, hi] = cfg.scale_range;
        for b in dz.b_minus.iter_mut().chain(dz.b_plus.iter_mut()) {
            *b *= rng::uniform(&mut r, lo, hi);
        }
    }
    dz
}
