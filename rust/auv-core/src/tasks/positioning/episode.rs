//! What one episode draws from its seed: the plant, the thruster dead zones, the
//! disturbance process, the reference, the initial state, the sensors, the events and the sea, each
//! from its own stream.

use super::config::RovConfig;
use crate::error::CoreResult;
use crate::processes::pose_reference::RovReference;
use crate::rng::{self, Stream};
use crate::vehicles::rov::disturbance::RovDisturbance;
use crate::vehicles::rov::events::RovEvents;
use crate::vehicles::rov::model::{RovModel, RovState};
use crate::vehicles::rov::sea::RovSea;
use crate::vehicles::rov::sensors::Sensors;
use crate::vehicles::rov::thrusters::ThrusterDeadZone;
use crate::vehicles::rov::uncertainty::draw_plant;

/// The random draws of one episode.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct EpisodeDraw {
    /// The simulated plant.
    pub plant: RovModel,
    /// The true thruster dead zones.
    pub dead_zone: ThrusterDeadZone,
    /// The disturbance process.
    pub disturbance: RovDisturbance,
    /// The pose reference.
    pub reference: RovReference,
    /// [x, y, z, psi, v_x, v_y, v_z, w_z] at t = 0.
    pub initial_state: RovState,
    /// The sensors (`sensing`), having sampled the initial state; `None` when off.
    pub sensors: Option<Sensors<8>>,
    /// The unannounced events (`events`).
    pub events: RovEvents,
    /// The current (`sea`).
    pub sea: RovSea,
}

impl EpisodeDraw {
    /// Draws everything for episode seed `seed` (a validated config).
    pub fn new(cfg: &RovConfig, seed: u64) -> CoreResult<Self> {
        let initial_state = draw_initial(cfg, seed);
        let plant = draw_plant(&cfg.uncertainty, &cfg.plant, seed)?;
        let events = cfg.events.process(seed, cfg.physics_dt, &plant.params().mass);
        Ok(Self {
            plant,
            dead_zone: cfg.thrusters.draw_dead_zone(seed),
            disturbance: cfg.disturbance.process(seed, cfg.physics_dt),
            reference: RovReference::new(&cfg.reference, seed),
            initial_state,
            sensors: cfg.sensing.process(seed, cfg.physics_dt, &initial_state),
            events,
            sea: cfg.sea.process(seed, cfg.physics_dt),
        })
    }
}

/// Initial pose and velocity, plus U(-range, range) offsets when randomized (pose first).
fn draw_initial(cfg: &RovConfig, seed: u64) -> RovState {
    let i = &cfg.initial;
    let (mut pose, mut vel) = (i.pose, i.velocity);
    if i.randomize {
        let mut r = rng::stream(seed, Stream::Initial);
        for (p, h) in pose.iter_mut().zip(i.pose_range) {
            *p += rng::symmetric(&mut r, h);
        }
        for (v, h) in vel.iter_mut().zip(i.velocity_range) {
            *v += rng::symmetric(&mut r, h);
        }
    }
    [pose[0], pose[1], pose[2], pose[3], vel[0], vel[1], vel[2], vel[3]]
}
