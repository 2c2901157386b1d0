//! The ROV under its optional base controller, one physics step at a time. The env's
//! agent step and the standalone [`simulate`] both drive this type, so a zero
//! residual reproduces the controller alone bit for bit.

use super::config::RovConfig;
use super::episode::EpisodeDraw;
use super::task_config::ActionMode;
use crate::error::CoreResult;
use crate::processes::pose_reference::{RovRefPoint, RovReference};
use crate::sim::record::l1_change;
use crate::sim::TaskConfig;
use crate::sim::{SubstepTally, ZeroOrderHold};
use crate::vehicles::rov::allocation::{Allocation, THRUSTERS};
use crate::vehicles::rov::control::{RovBaseController, RovControlTerms, RovController};
use crate::vehicles::rov::model::{inertial_to_body, RovState};
use crate::vehicles::rov::plant::{Diverged, PlantStep, RovPlant};
use crate::vehicles::rov::sensors::{sensing, Sensors};
use crate::vehicles::rov::thrusters::CommandConversion;

/// What the agent adds at every physics step (the whole command without a base).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Residual {
    /// Body-frame force [N, N, N, N m], added to the base force before allocation.
    Force([f64; 4]),
    /// Thruster commands [units], added to the base commands after allocation.
    Thrusters([f64; THRUSTERS]),
    /// Factors on the base's sliding-surface slopes and switching gains (x, y, z, psi).
    Gains {
        /// lambda_i factors.
        lambda: [f64; 4],
        /// K_i factors.
        switching: [f64; 4],
    },
}

impl Residual {
    /// The neutral residual of `mode`: the base controller alone.
    pub fn zero(mode: ActionMode) -> Self {
        match mode {
            ActionMode::Force => Residual::Force([0.0; 4]),
            ActionMode::Thrusters => Residual::Thrusters([0.0; THRUSTERS]),
            ActionMode::Gains => Residual::Gains {
                lambda: [1.0; 4],
                switching: [1.0; 4],
            },
        }
    }
}

/// What one physics step commanded and applied.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct SubstepRecord {
    /// Requested body-frame force [N, N, N, N m]: base + residual in force mode; in
    /// thruster mode B (m_hat u), the force the commands ask for under the controller's slopes.
    pub tau_command: [f64; 4],
    /// Thruster commands u = Omega|Omega| sent (before any command limit) [units].
    pub thrust_command: [f64; THRUSTERS],
    /// Thrust after the limit and dead zone [N].
    pub thrust_applied: [f64; THRUSTERS],
    /// Body-frame force B T that reached the vehicle [N, N, N, N m].
    pub tau_applied: [f64; 4],
    /// Disturbance held over the step [N, N, N, N m].
    pub disturbance: [f64; 4],
    /// |u - u_previous|_1: this step's share of the command total variation [units].
    pub command_change: f64,
    /// |T - T_previous|_1 of the applied thrust [N].
    pub applied_change: f64,
    /// Thrusters whose command sat strictly inside the dead band (0 to 8).
    pub channels_in_band: u32,
}

impl crate::sim::StepRecord for SubstepRecord {
    fn disturbance(&self) -> &[f64] {
        &self.disturbance
    }

    fn command_change(&self) -> f64 {
        self.command_change
    }

    fn channels_in_band(&self) -> u32 {
        self.channels_in_band
    }

    fn applied(&self) -> &[f64] {
        &self.thrust_applied
    }

    fn applied_change(&self) -> f64 {
        self.applied_change
    }

    fn command_fields(&self, f: &mut dyn FnMut(&str, crate::sim::Value<'_>)) {
        use crate::sim::Value::Floats;
        f("tau_command", Floats(&self.tau_command));
        f("thrust_command", Floats(&self.thrust_command));
        f("thrust_applied", Floats(&self.thrust_applied));
    }
}

/// What one physics step commands: the requested body force and the thruster commands.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Requested body-frame force [N, N, N, N m] (the record's `tau_command`).
    pub force: [f64; 4],
    /// Thruster commands u = Omega|Omega| [units].
    pub thrusts: [f64; THRUSTERS],
}

/// Plant, reference, allocation and base controller of one episode.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ClosedLoop {
    plant: RovPlant,
    reference: RovReference,
    base: ZeroOrderHold<RovController>,
    allocation: Allocation,
    conversion: CommandConversion,
    base_force: [f64; 4],
    /// None at the start of an episode: leaving rest is not chattering.
    last_command: Option<[f64; THRUSTERS]>,
    last_applied: Option<[f64; THRUSTERS]>,
    /// Per inertial DOF, the thrusters acting on it (for the base's anti-windup).
    dof_thrusters: [[bool; THRUSTERS]; 4],
    /// What the base and the agent see instead of the state (`sensing`); a state saved
    /// before sensing existed has none.
    #[serde(default)]
    sensors: Option<Sensors<8>>,
}

impl ClosedLoop {
    /// Builds the episode `draw` with the base controller of `cfg` (if any), reset.
    pub fn new(cfg: &RovConfig, draw: EpisodeDraw) -> CoreResult<Self> {
        let oracle = cfg.base_controller == RovBaseController::Oracle;
        let controller = if oracle {
            Some(RovController::oracle(&cfg.controller, draw.plant.params())?)
        } else if cfg.has_base() {
            Some(RovController::new(cfg.base_controller, &cfg.controller, &cfg.plant)?)
        } else {
            None
        };
        let conversion = if oracle {
            CommandConversion::exact(&draw.dead_zone)
        } else {
            cfg.thrusters.conversion()
        };
        let allocation = Allocation::new(&cfg.thrusters.allocation, "thrusters.allocation")?;
        let plant = RovPlant::new(
            draw.plant,
            allocation.clone(),
            draw.dead_zone,
            cfg.thrusters.saturation(),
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
            allocation,
            conversion,
            base_force: [0.0; 4],
            last_command: None,
            last_applied: None,
            dof_thrusters: dof_thrusters(&cfg.thrusters.allocation),
            sensors: draw.sensors,
        })
    }

    /// This loop as a causal planner models it: the plant's
    /// [`RovPlant::causal_model`], and the sensors with no noise to come
    /// ([`Sensors::without_future_noise`]).
    pub fn causal_model(&self, external: [f64; 4]) -> Self {
        Self {
            plant: self.plant.causal_model(external),
            sensors: self.sensors.as_ref().map(Sensors::without_future_noise),
            ..self.clone()
        }
    }

    /// This loop as a model-predictive controller models it: the nominal plant and
    /// thruster dead zones of `cfg` ([`RovPlant::nominal_model`]) at the measured state,
    /// which the base then sees as it is (no sensors).
    pub fn nominal_model(&self, cfg: &RovConfig) -> CoreResult<Self> {
        let model = crate::vehicles::rov::model::RovModel::new(&cfg.plant, "plant.")?;
        let plant = self
            .plant
            .nominal_model(model, cfg.thrusters.nominal_dead_zone(), *self.seen_state());
        Ok(Self {
            plant,
            sensors: None,
            ..self.clone()
        })
    }

    /// One physics step with the agent's `residual` held over it (a gains residual's
    /// schedule is set once per agent step by [`ClosedLoop::schedule_gains`]).
    #[inline]
    pub fn substep(&mut self, residual: &Residual) -> Result<SubstepRecord, Diverged> {
        let command = self.command(residual)?;
        let step = self.plant.substep(&command.thrusts)?;
        Ok(self.record(command, step))
    }

    /// The command of this physics step: the base controller's (updated when due)
    /// with the residual; `Err` for a non-finite command.
    #[inline(always)]
    pub(super) fn command(&mut self, residual: &Residual) -> Result<Command, Diverged> {
        let (reference, t) = (&self.reference, self.plant.time());
        let state = sensing::seen(self.sensors.as_ref(), self.plant.state());
        if self.base.update(self.plant.steps(), state, || reference.at(t)) {
            // tau = J^T tau_bar (Eq. 17), held with the controller's zero-order hold.
            self.base_force = inertial_to_body(state[3], &self.base.terms().total);
        }
        self.held_command(residual)
    }

    /// The gains the residual schedules on the base (`action_mode = "gains"`), once
    /// per agent step ([`crate::sim::Task::begin_agent_step`]).
    pub(super) fn schedule_gains(&mut self, residual: &Residual) {
        if let (Residual::Gains { lambda, switching }, Some(c)) = (residual, self.base.controller_mut()) {
            c.schedule_gains(*lambda, *switching);
        }
    }

    /// `command` up to the base's update: the target when an update is due at this
    /// physics step (the lane driver computes it).
    #[inline(always)]
    pub(super) fn base_target(&mut self) -> Option<RovRefPoint> {
        self.base
            .due(self.plant.steps())
            .then(|| self.reference.at(self.plant.time()))
    }

    /// Holds `terms`, the base's update at this physics step computed elsewhere.
    #[inline(always)]
    pub(super) fn hold_terms(&mut self, terms: RovControlTerms) {
        if self.base.is_active() {
            self.base.hold(terms);
            self.base_force = inertial_to_body(self.seen_state()[3], &self.base.terms().total);
        }
    }

    /// `command` after the base's update: the held base force with the residual.
    #[inline(always)]
    pub(super) fn held_command(&self, residual: &Residual) -> Result<Command, Diverged> {
        let (tau_command, u) = match residual {
            Residual::Gains { .. } => (
                self.base_force,
                self.conversion.commands(&self.allocation.thrusts(&self.base_force)),
            ),
            Residual::Force(f) => {
                let tau: [f64; 4] = std::array::from_fn(|i| self.base_force[i] + f[i]);
                (tau, self.conversion.commands(&self.allocation.thrusts(&tau)))
            }
            Residual::Thrusters(du) => {
                let base = self.conversion.commands(&self.allocation.thrusts(&self.base_force));
                let u: [f64; THRUSTERS] = std::array::from_fn(|j| base[j] + du[j]);
                (self.allocation.force(&self.conversion.thrusts(&u)), u)
            }
        };
        // A non-finite command (e.g. from extreme controller gains) must end the episode as
        // diverged: the dead zone would otherwise map NaN to zero thrust and hide it.
        if u.iter().chain(&tau_command).any(|v| !v.is_finite()) {
            return Err(Diverged);
        }
        Ok(Command {
            force: tau_command,
            thrusts: u,
        })
    }

    /// The record of a completed physics step under `command` (and the base's
    /// saturation flags for its next update).
    #[inline(always)]
    pub(super) fn record(&mut self, command: Command, step: PlantStep) -> SubstepRecord {
        if let Some(s) = self.sensors.as_mut() {
            s.sample(self.plant.state());
        }
        let u = command.thrusts;
        self.saturation_seen(&u);
        let command_change = self
            .last_command
            .map_or(0.0, |last| (0..THRUSTERS).map(|j| (u[j] - last[j]).abs()).sum());
        self.last_command = Some(u);
        let applied_change = l1_change(&mut self.last_applied, &step.thrust_applied);
        Self::record_of(&command, &step, command_change, applied_change)
    }

    /// Tells the base which inertial DOFs saturated under thruster commands `u` (its
    /// anti-windup reads them at the next update).
    fn saturation_seen(&mut self, u: &[f64; THRUSTERS]) {
        if let Some(c) = self.base.controller_mut() {
            let sat = self.plant.saturation().saturated(u);
            let map = &self.dof_thrusters;
            c.set_saturated(std::array::from_fn(|i| (0..THRUSTERS).any(|j| sat[j] && map[i][j])));
        }
    }

    /// The record of a physics step under `command` with these changes.
    fn record_of(command: &Command, step: &PlantStep, command_change: f64, applied_change: f64) -> SubstepRecord {
        SubstepRecord {
            tau_command: command.force,
            thrust_command: command.thrusts,
            thrust_applied: step.thrust_applied,
            tau_applied: step.tau_applied,
            disturbance: step.disturbance,
            command_change,
            applied_change,
            channels_in_band: step.in_band,
        }
    }

    /// The plant.
    pub fn plant(&self) -> &RovPlant {
        &self.plant
    }

    /// What the base controller and the agent see: the sensors' estimate of the state,
    /// or the state itself without sensors.
    pub fn seen_state(&self) -> &RovState {
        sensing::seen(self.sensors.as_ref(), self.plant.state())
    }

    /// The sensors, if any.
    pub fn sensors(&self) -> Option<&Sensors<8>> {
        self.sensors.as_ref()
    }

    /// The reference.
    pub fn reference(&self) -> &RovReference {
        &self.reference
    }

    /// The base controller, if any.
    pub fn controller(&self) -> Option<&RovController> {
        self.base.controller()
    }

    /// The latest base-controller terms (zeros without a base or before the first step).
    pub fn terms(&self) -> &RovControlTerms {
        self.base.terms()
    }

    /// The base controller's held body-frame force J^T tau_bar (zeros without a base).
    pub fn base_force(&self) -> &[f64; 4] {
        &self.base_force
    }

    /// The base controller's thruster commands for the held force (zeros without a base).
    pub fn base_commands(&self) -> [f64; THRUSTERS] {
        self.conversion.commands(&self.allocation.thrusts(&self.base_force))
    }
}

/// One physics step of a standalone closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sample {
    /// Time at the end of the step [s].
    pub time: f64,
    /// State at the end of the step.
    pub state: RovState,
    /// Reference pose at the end of the step [m, m, m, rad].
    pub pose_ref: [f64; 4],
    /// What the step commanded and applied.
    pub record: SubstepRecord,
    /// Base-controller terms in force during the step.
    pub terms: RovControlTerms,
}

/// Runs the base controller of `cfg` alone (zero residual) for `steps` physics steps
/// of the first episode of master seed `seed`, exactly as the env seeds it. Stops
/// early if the plant diverges.
pub fn simulate(cfg: &RovConfig, seed: u64, steps: u64) -> CoreResult<Vec<Sample>> {
    crate::sim::simulate::<super::env::RovTask>(cfg, seed, steps)
}

/// Which thrusters act on each inertial DOF, from the allocation matrix B (body
/// frame): the body surge and sway rotate into both inertial x and y with the yaw.
fn dof_thrusters(b: &[[f64; THRUSTERS]; 4]) -> [[bool; THRUSTERS]; 4] {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let horizontal = b[0][j] != 0.0 || b[1][j] != 0.0;
            if i < 2 {
                horizontal
            } else {
                b[i][j] != 0.0
            }
        })
    })
}

/// The lane driver's view: the command, then the plant, then the record.
impl crate::vehicles::rov::lanes::RovLoop for ClosedLoop {
    type Residual = Residual;
    type Command = Command;
    type Record = SubstepRecord;

    fn begin(&mut self, residual: &Residual) -> Result<Command, Diverged> {
        self.command(residual)
    }

    fn thrusts(command: &Command) -> &[f64; THRUSTERS] {
        &command.thrusts
    }

    fn plant_mut(&mut self) -> &mut RovPlant {
        &mut self.plant
    }

    fn end_into(&mut self, command: &Command, step: &PlantStep, tally: &mut SubstepTally<SubstepRecord>) {
        tally.add(self.record(*command, *step));
    }

    fn constant_command(&mut self, residual: &Residual) -> Option<Result<Command, Diverged>> {
        (!self.base.is_active()).then(|| self.command(residual))
    }

    fn baselines(&self) -> (Option<[f64; THRUSTERS]>, Option<[f64; THRUSTERS]>) {
        (self.last_command, self.last_applied)
    }

    fn set_baselines(&mut self, command: [f64; THRUSTERS], applied: [f64; THRUSTERS]) {
        (self.last_command, self.last_applied) = (Some(command), Some(applied));
    }

    fn record_of(command: &Command, step: &PlantStep, command_change: f64, applied_change: f64) -> SubstepRecord {
        ClosedLoop::record_of(command, step, command_change, applied_change)
    }

    fn base(&self) -> Option<&RovController> {
        self.base.controller()
    }

    fn base_mut(&mut self) -> Option<&mut RovController> {
        self.base.controller_mut()
    }

    fn base_target(&mut self) -> Option<RovRefPoint> {
        ClosedLoop::base_target(self)
    }

    fn hold_terms(&mut self, terms: RovControlTerms) {
        ClosedLoop::hold_terms(self, terms);
    }

    fn held_command(&mut self, residual: &Residual) -> Result<Command, Diverged> {
        ClosedLoop::held_command(self, residual)
    }

    fn saturation_seen(&mut self, command: &Command) {
        ClosedLoop::saturation_seen(self, &command.thrusts);
    }
}
