//! What one episode draws from its seed: the plant, the dead zone, the disturbance
//! process, the reference, the initial state, the sensors, the events and the sea.

use super::config::DepthConfig;
use crate::error::CoreResult;
use crate::processes::depth_reference::DepthReference;
use crate::rng::{self, Stream};
use crate::vehicles::remus::actuators::DeadZone;
use crate::vehicles::remus::disturbance::RemusDisturbance;
use crate::vehicles::remus::events::RemusEvents;
use crate::vehicles::remus::sea::RemusSea;
use crate::vehicles::remus::sensors::Sensors;
use crate::vehicles::remus::uncertainty::{draw_dead_zone, draw_plant};
use crate::vehicles::remus::{RemusModel, RemusState};

/// The random draws of one episode.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct EpisodeDraw {
    /// The simulated plant.
    pub plant: RemusModel,
    /// The dead zone of this episode.
    pub dead_zone: DeadZone,
    /// The disturbance process.
    pub disturbance: RemusDisturbance,
    /// The depth reference.
    pub reference: DepthReference,
    /// [x, z, theta, u, w, q] at t = 0.
    pub initial_state: RemusState,
    /// The sensors (`sensing`), having sampled the initial state; `None` when off.
    pub sensors: Option<Sensors<6>>,
    /// The unannounced events (`events`).
    pub events: RemusEvents,
    /// The waves and the current (`sea`).
    pub sea: RemusSea,
}

impl EpisodeDraw {
    /// Draws everything for episode seed `seed`; each part uses its own stream.
    pub fn new(cfg: &DepthConfig, seed: u64) -> CoreResult<Self> {
        let plant = draw_plant(&cfg.uncertainty, &cfg.plant, seed)?;
        Ok(Self {
            sea: cfg.sea.process(seed, cfg.physics_dt, &plant),
            plant,
            dead_zone: draw_dead_zone(&cfg.dead_zone, seed),
            disturbance: cfg.disturbance.process(seed, cfg.physics_dt),
            reference: DepthReference::new(&cfg.reference, seed, cfg.episode_time + 60.0),
            initial_state: [0.0; 6],
            sensors: None,
            events: cfg.events.process(seed, cfg.physics_dt),
        }
        .with_initial_state(cfg, seed)
        .with_sensors(cfg, seed))
    }

    fn with_sensors(mut self, cfg: &DepthConfig, seed: u64) -> Self {
        self.sensors = cfg.sensing.process(seed, cfg.physics_dt, &self.initial_state);
        self
    }

    fn with_initial_state(mut self, cfg: &DepthConfig, seed: u64) -> Self {
        let i = &cfg.initial;
        let z_ref = self.reference.at(0.0).z;
        self.initial_state = if i.randomize {
            let mut r = rng::stream(seed, Stream::Initial);
            let offset = rng::symmetric(&mut r, i.depth_offset_range);
            let pitch = rng::symmetric(&mut r, i.pitch_range);
            let surge = rng::uniform(&mut r, i.surge_range[0], i.surge_range[1]);
            let heave = rng::symmetric(&mut r, i.heave_range);
            let pitch_rate = rng::symmetric(&mut r, i.pitch_rate_range);
            [0.0, z_ref + offset, pitch, surge, heave, pitch_rate]
        } else {
            [0.0, z_ref + i.depth_offset, i.pitch, i.surge, i.heave, i.pitch_rate]
        };
        self
    }
}
