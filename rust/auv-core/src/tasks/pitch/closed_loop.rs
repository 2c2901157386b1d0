//! The REMUS with the agent's pitch moment and a constant surge force, one physics
//! step at a time (no base controller: the agent commands M directly).

use super::config::PitchConfig;
use crate::error::CoreResult;
use crate::processes::pitch_reference::PitchReference;
use crate::rng::{self, Stream};
use crate::sim::record::l1_change;
use crate::sim::{CommandRecord, Diverged};
use crate::vehicles::remus::lanes::RemusLoop;
use crate::vehicles::remus::plant::{ActuatedPlant, Substep};
use crate::vehicles::remus::sensors::{sensing, Sensors};
use crate::vehicles::remus::uncertainty::{draw_dead_zone, draw_plant};
use crate::vehicles::remus::RemusState;

/// What one physics step commanded and applied on [X, Z, M] [N, N, N m]; the command
/// change is |M - M_prev| [N m] and only the pitch moment counts in the band (0 or 1).
pub type PitchRecord = CommandRecord<3>;

/// One physics step of a standalone run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PitchSample {
    /// Time at the end of the step [s].
    pub time: f64,
    /// State at the end of the step.
    pub state: RemusState,
    /// theta_d at the end of the step [rad].
    pub pitch_ref: f64,
    /// What the step commanded and applied.
    pub record: PitchRecord,
}

/// Plant and reference of one episode.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PitchLoop {
    plant: ActuatedPlant,
    reference: PitchReference,
    surge_force: f64,
    last_moment: Option<f64>,
    last_applied: Option<[f64; 3]>,
    /// What the agent sees instead of the state (`sensing`); a state saved before
    /// sensing existed has none.
    #[serde(default)]
    sensors: Option<Sensors<6>>,
}

impl PitchLoop {
    /// Everything episode seed `seed` draws: plant, dead zone, disturbance, reference,
    /// initial pitch and sensors.
    pub fn new(cfg: &PitchConfig, seed: u64) -> CoreResult<Self> {
        let r = &cfg.reference;
        let i = &cfg.initial;
        let pitch = if i.randomize {
            i.pitch + rng::symmetric(&mut rng::stream(seed, Stream::Initial), i.pitch_range)
        } else {
            i.pitch
        };
        let initial = [0.0, 0.0, pitch, i.surge, 0.0, i.pitch_rate];
        let model = draw_plant(&cfg.uncertainty, &cfg.plant, seed)?;
        let sea = cfg.sea.process(seed, cfg.physics_dt, &model);
        let plant = ActuatedPlant::new(
            model,
            draw_dead_zone(&cfg.dead_zone, seed),
            cfg.saturation.process(),
            cfg.disturbance.process(seed, cfg.physics_dt),
            initial,
            cfg.physics_dt,
            cfg.envelope.divergence_limit,
            cfg.actuator_dynamics.process(cfg.physics_dt),
            cfg.events.process(seed, cfg.physics_dt),
            sea,
        );
        Ok(Self {
            plant,
            reference: PitchReference::new(r.offset, r.amplitude, r.period, r.randomize, seed),
            surge_force: cfg.surge_force,
            last_moment: None,
            last_applied: None,
            sensors: cfg.sensing.process(seed, cfg.physics_dt, &initial),
        })
    }

    /// One physics step with pitch moment `moment` [N m] held over it.
    pub fn substep(&mut self, moment: f64) -> Result<PitchRecord, Diverged> {
        RemusLoop::substep(self, &moment)
    }

    /// The plant.
    pub fn plant(&self) -> &ActuatedPlant {
        &self.plant
    }

    /// What the agent sees: the sensors' estimate of the state, or the state itself
    /// without sensors.
    pub fn seen_state(&self) -> &RemusState {
        sensing::seen(self.sensors.as_ref(), self.plant.state())
    }

    /// The sensors, if any.
    pub fn sensors(&self) -> Option<&Sensors<6>> {
        self.sensors.as_ref()
    }

    /// The reference.
    pub fn reference(&self) -> &PitchReference {
        &self.reference
    }
}

/// The agent's moment `M` [N m] with the constant surge force is the whole command.
impl RemusLoop for PitchLoop {
    type Residual = f64;

    fn begin(&mut self, moment: &f64) -> Result<[f64; 3], Diverged> {
        if !moment.is_finite() {
            return Err(Diverged);
        }
        Ok([self.surge_force, 0.0, *moment])
    }

    fn plant_mut(&mut self) -> &mut ActuatedPlant {
        &mut self.plant
    }

    fn end(&mut self, command: [f64; 3], sub: Substep) -> PitchRecord {
        if let Some(s) = self.sensors.as_mut() {
            s.sample(self.plant.state());
        }
        let moment = command[2];
        let command_change = self.last_moment.map_or(0.0, |m| (moment - m).abs());
        self.last_moment = Some(moment);
        PitchRecord {
            command,
            tau_applied: sub.tau_applied,
            disturbance: sub.disturbance,
            command_change,
            applied_change: l1_change(&mut self.last_applied, &sub.tau_applied),
            channels_in_band: u32::from(self.plant.dead_zone().in_band(&command, 2)),
        }
    }

    const CHANGE_CHANNELS: &'static [usize] = &[2];
    const BAND_CHANNELS: &'static [usize] = &[2];

    fn constant_command(&mut self, moment: &f64) -> Option<Result<[f64; 3], Diverged>> {
        Some(self.begin(moment))
    }

    fn baselines(&self) -> (Option<[f64; 3]>, Option<[f64; 3]>) {
        (self.last_moment.map(|m| [self.surge_force, 0.0, m]), self.last_applied)
    }

    fn set_baselines(&mut self, command: [f64; 3], applied: [f64; 3]) {
        (self.last_moment, self.last_applied) = (Some(command[2]), Some(applied));
    }
}
