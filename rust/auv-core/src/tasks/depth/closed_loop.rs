//! The plant under its optional base controller, one physics step at a time.
//! The env's agent step and the standalone [`simulate`] both drive this type, so a
//! zero residual reproduces the controller alone exactly.

use super::config::DepthConfig;
use super::episode::EpisodeDraw;
use crate::error::CoreResult;
use crate::processes::depth_reference::DepthReference;
use crate::sim::record::l1_change;
use crate::sim::TaskConfig;
use crate::sim::{CommandRecord, ZeroOrderHold};
use crate::vehicles::remus::control::{BaseController, ControlTerms, DepthTarget, PaperAController};
use crate::vehicles::remus::plant::{ActuatedPlant, Diverged, Substep};
use crate::vehicles::remus::sensors::{sensing, Sensors};
use crate::vehicles::remus::RemusState;

/// What one physics step commanded and applied on [X, Z, M] [N, N, N m]; the command
/// change is |command - previous|_1 and up to 3 channels count in the band.
pub type SubstepRecord = CommandRecord<3>;

/// Plant, reference and base controller of one episode.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ClosedLoop {
    plant: ActuatedPlant,
    reference: DepthReference,
    base: ZeroOrderHold<PaperAController>,
    last_command: Option<[f64; 3]>,
    last_applied: Option<[f64; 3]>,
    /// What the base and the agent see instead of the state (`sensing`); a state saved
    /// before sensing existed has none.
    #[serde(default)]
    sensors: Option<Sensors<6>>,
}

impl ClosedLoop {
    /// Builds the episode `draw` with the base controller of `cfg` (if any), reset.
    pub fn new(cfg: &DepthConfig, draw: EpisodeDraw) -> CoreResult<Self> {
        let controller = match cfg.base_controller {
            BaseController::None => None,
            BaseController::Oracle => Some(PaperAController::oracle(
                &cfg.controller,
                &cfg.plant,
                draw.plant.clone(),
                (draw.dead_zone.b_minus, draw.dead_zone.b_plus),
            )?),
            kind => Some(PaperAController::new(kind, &cfg.controller, &cfg.plant)?),
        };
        let plant = ActuatedPlant::new(
            draw.plant,
            draw.dead_zone,
            cfg.saturation.process(),
            draw.disturbance,
            draw.initial_state,
            cfg.physics_dt,
            cfg.envelope.divergence_limit,
            cfg.actuator_dynamics.process(cfg.physics_dt),
            draw.events,
            draw.sea,
        );
        Ok(Self {
            plant,
            reference: draw.reference,
            base: ZeroOrderHold::new(controller, &cfg.timing()),
            last_command: None,
            last_applied: None,
            sensors: draw.sensors,
        })
    }

    /// This loop as a causal planner models it: the plant's
    /// [`ActuatedPlant::causal_model`], and the sensors with no noise to come
    /// ([`Sensors::without_future_noise`]).
    pub fn causal_model(&self, external: [f64; 3]) -> Self {
        Self {
            plant: self.plant.causal_model(external),
            sensors: self.sensors.as_ref().map(Sensors::without_future_noise),
            ..self.clone()
        }
    }

    /// This loop as a model-predictive controller models it: the nominal plant and dead
    /// zone of `cfg` ([`ActuatedPlant::nominal_model`]) at the measured state, which the
    /// base then sees as it is (no sensors).
    pub fn nominal_model(&self, cfg: &DepthConfig) -> CoreResult<Self> {
        let model = crate::vehicles::remus::RemusModel::new(&cfg.plant, "plant.")?;
        let plant = self
            .plant
            .nominal_model(model, cfg.dead_zone.nominal(), *self.seen_state());
        Ok(Self {
            plant,
            sensors: None,
            ..self.clone()
        })
    }

    /// One physics step. `extra_force` is added to the base command (or is the
    /// whole command without a base); `ref_shift` [m] moves the depth the base tracks.
    pub fn substep(&mut self, extra_force: &[f64; 3], ref_shift: f64) -> Result<SubstepRecord, Diverged> {
        let command = self.command(extra_force, ref_shift)?;
        let sub = self.plant.substep(&command)?;
        Ok(self.record(command, sub))
    }

    /// The command of this physics step: the base controller's (updated when due)
    /// plus `extra_force`.
    pub(super) fn command(&mut self, extra_force: &[f64; 3], ref_shift: f64) -> Result<[f64; 3], Diverged> {
        let reference = &self.reference;
        let t = self.plant.time();
        let seen = sensing::seen(self.sensors.as_ref(), self.plant.state());
        self.base
            .update(self.plant.steps(), seen, || target(reference, t, ref_shift));
        self.held_command(extra_force)
    }

    /// What the base tracks now, when its update is due at this physics step.
    pub(super) fn due_target(&self, ref_shift: f64) -> Option<DepthTarget> {
        self.base
            .due(self.plant.steps())
            .then(|| target(&self.reference, self.plant.time(), ref_shift))
    }

    /// The base controller, if any.
    pub(super) fn controller(&self) -> Option<&PaperAController> {
        self.base.controller()
    }

    /// The base controller, if any, to return states computed elsewhere.
    pub(super) fn controller_mut(&mut self) -> Option<&mut PaperAController> {
        self.base.controller_mut()
    }

    /// Holds `terms`, the base's update at this physics step computed elsewhere.
    pub(super) fn hold_terms(&mut self, terms: ControlTerms) {
        self.base.hold(terms);
    }

    /// The command from the held base terms plus `extra_force`.
    pub(super) fn held_command(&self, extra_force: &[f64; 3]) -> Result<[f64; 3], Diverged> {
        let command = if self.base.is_active() {
            let held = &self.base.terms().total;
            std::array::from_fn(|i| held[i] + extra_force[i])
        } else {
            *extra_force
        };
        // A non-finite command (e.g. from extreme controller gains) ends the episode as
        // diverged instead of being silently absorbed by the dead zone.
        if command.iter().any(|v| !v.is_finite()) {
            return Err(Diverged);
        }
        Ok(command)
    }

    /// The record of a completed physics step under `command` (and the base's
    /// saturation flags for its next update).
    #[inline(always)]
    pub(super) fn record(&mut self, command: [f64; 3], sub: Substep) -> SubstepRecord {
        if let Some(s) = self.sensors.as_mut() {
            s.sample(self.plant.state());
        }
        if let Some(c) = self.base.controller_mut() {
            c.set_saturated(self.plant.saturation().saturated(&command));
        }
        let command_change = self
            .last_command
            .map_or(0.0, |last| (0..3).map(|i| (command[i] - last[i]).abs()).sum());
        self.last_command = Some(command);
        let channels_in_band = (0..3).filter(|&i| self.plant.dead_zone().in_band(&command, i)).count() as u32;
        SubstepRecord {
            command,
            tau_applied: sub.tau_applied,
            disturbance: sub.disturbance,
            command_change,
            applied_change: l1_change(&mut self.last_applied, &sub.tau_applied),
            channels_in_band,
        }
    }

    /// The plant, for the lane kernel.
    pub(super) fn plant_mut(&mut self) -> &mut ActuatedPlant {
        &mut self.plant
    }

    /// Whether a base controller computes the command.
    pub(super) fn base_active(&self) -> bool {
        self.base.is_active()
    }

    /// The previous physics step's command and applied force, as `record` keeps them.
    pub(super) fn baselines(&self) -> (Option<[f64; 3]>, Option<[f64; 3]>) {
        (self.last_command, self.last_applied)
    }

    /// Sets what `record` keeps after a step under `command` that applied `applied`.
    pub(super) fn set_baselines(&mut self, command: [f64; 3], applied: [f64; 3]) {
        (self.last_command, self.last_applied) = (Some(command), Some(applied));
    }

    /// Multiplies the base's nominal kp and kv per DOF by these factors from now on
    /// (gain scheduling by the agent; no effect without a base).
    pub fn schedule_gains(&mut self, kp: [f64; 3], kv: [f64; 3]) {
        if let Some(c) = self.base.controller_mut() {
            c.scale_gains(kp, kv);
        }
    }

    /// The plant.
    pub fn plant(&self) -> &ActuatedPlant {
        &self.plant
    }

    /// What the base controller and the agent see: the sensors' estimate of the state,
    /// or the state itself without sensors.
    pub fn seen_state(&self) -> &RemusState {
        sensing::seen(self.sensors.as_ref(), self.plant.state())
    }

    /// The sensors, if any.
    pub fn sensors(&self) -> Option<&Sensors<6>> {
        self.sensors.as_ref()
    }

    /// The reference.
    pub fn reference(&self) -> &DepthReference {
        &self.reference
    }

    /// The latest base-controller terms (zeros without a base or before the first step).
    pub fn terms(&self) -> &ControlTerms {
        self.base.terms()
    }
}

/// The target of the base at time `t` with the depth shifted by `ref_shift` [m].
fn target(reference: &DepthReference, t: f64, ref_shift: f64) -> DepthTarget {
    let r = reference.at(t);
    let (x, x_dot) = reference.along_track(t);
    DepthTarget {
        x,
        x_dot,
        z: r.z + ref_shift,
        z_dot: r.z_dot,
        z_ddot: r.z_ddot,
    }
}

/// One physics step of a standalone closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sample {
    /// Time at the end of the step [s].
    pub time: f64,
    /// State at the end of the step.
    pub state: [f64; 6],
    /// Depth reference at the end of the step [m].
    pub depth_ref: f64,
    /// What the step commanded and applied.
    pub record: SubstepRecord,
    /// Base-controller terms in force during the step.
    pub terms: ControlTerms,
}

/// Runs the base controller of `cfg` alone (zero residual) for `steps` physics
/// steps of the first episode of master seed `seed`, exactly as the env seeds it.
/// Stops early if the plant diverges.
pub fn simulate(cfg: &DepthConfig, seed: u64, steps: u64) -> CoreResult<Vec<Sample>> {
    crate::sim::simulate::<super::env::DepthTask>(cfg, seed, steps)
}
