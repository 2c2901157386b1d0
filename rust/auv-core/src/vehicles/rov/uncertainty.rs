//! What a ROV episode draws about its vehicle: the plant's departure from the
//! nominal model, with the `uncertainty` config section. (The thruster dead zones'
//! draw is `ThrusterConfig::draw_dead_zone`.)

use serde::{Deserialize, Serialize};

use super::model::RovModel;
use super::params::{RovParams, RovScales};
use crate::config::check_positive;
use crate::error::{CoreError, CoreResult};
use crate::rng::{self, Stream};

/// How the simulated plant departs from the nominal model (`plant`); the controllers
/// keep their own estimates (`controller.mass_*_scale`, `controller.damping_scale`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UncertaintyConfig {
    /// Fixed per-coefficient multipliers of the plant relative to `plant`. Default 1.
    pub scale: RovScales,
    /// Draw extra multipliers per episode (stream Plant), on top of `scale`. Default false.
    pub randomize: bool,
    /// Half-width r of the mass multiplier U(1 - r, 1 + r), in [0, 1). Default 0.25 (B.6).
    pub mass_range: f64,
    /// Half-width of the linear and quadratic damping multipliers, in [0, 1). Default 0.25.
    pub damping_range: f64,
}

impl Default for UncertaintyConfig {
    fn default() -> Self {
        Self {
            scale: RovScales::default(),
            randomize: false,
            mass_range: 0.25,
            damping_range: 0.25,
        }
    }
}

impl UncertaintyConfig {
    /// Checks the scales and ranges and that the scaled `plant` is a valid model.
    pub fn validate(&self, plant: &RovParams) -> CoreResult<()> {
        let u = self;
        for (name, s) in u.scale.groups() {
            check_positive(&format!("uncertainty.scale.{name}"), s)?;
        }
        for (name, r) in [("mass_range", u.mass_range), ("damping_range", u.damping_range)] {
            if !(r.is_finite() && (0.0..1.0).contains(&r)) {
                return Err(CoreError::config(
                    format!("uncertainty.{name}"),
                    format!("must be in [0, 1), got {r}"),
                ));
            }
        }
        // Multipliers in (0, 2) keep a valid plant valid; only overflow could break it.
        RovModel::new(&plant.scaled(&u.scale), "uncertainty.scale.")?;
        Ok(())
    }
}

/// Plant = nominal x scale x (randomized) U(1 +- range) (stream Plant); draws
/// mass[0..4], then quadratic_damping[0..4], then linear_damping[0..4].
pub fn draw_plant(u: &UncertaintyConfig, plant: &RovParams, seed: u64) -> CoreResult<RovModel> {
    let mut scales = u.scale;
    if u.randomize {
        let mut r = rng::stream(seed, Stream::Plant);
        for (name, group) in scales.groups_mut() {
            let half = if name == "mass" { u.mass_range } else { u.damping_range };
            for s in group.iter_mut() {
                *s *= rng::uniform(&mut r, 1.0 - half, 1.0 + half);
            }
        }
    }
    RovModel::new(&plant.scaled(&scales), "uncertainty.")
}
