//! The actuated ROV of one episode: thruster commands -> optional limit -> dead
//! zones -> B T (+ disturbance) -> RK4 substep. No task logic lives here.

use super::allocation::{Allocation, THRUSTERS};
use super::disturbance::RovDisturbance;
use super::events::RovEvents;
use super::model::{RovField, RovModel, RovState};
use super::sea::RovSea;
use super::thrusters::{ActuatorLag, Saturation, ThrusterDeadZone};
use crate::integrate::rk4;

/// One physics step's actuator and disturbance values.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct PlantStep {
    /// Thrust of every thruster after the limit and the dead zone [N].
    pub thrust_applied: [f64; THRUSTERS],
    /// Body-frame force B T [N, N, N, N m].
    pub tau_applied: [f64; 4],
    /// Disturbance d held over the step [N, N, N, N m].
    pub disturbance: [f64; 4],
    /// Commands strictly inside their dead band (0 to 8).
    pub in_band: u32,
}

pub use crate::sim::Diverged;

/// The simulated vehicle with its thrusters and disturbance.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RovPlant {
    model: RovModel,
    allocation: Allocation,
    dead_zone: ThrusterDeadZone,
    saturation: Saturation<THRUSTERS>,
    disturbance: RovDisturbance,
    state: RovState,
    dt: f64,
    steps: u64,
    divergence_limit: f64,
    /// The thrusters' lag ahead of the limit, if any (`actuator_dynamics`).
    #[serde(default)]
    lag: Option<ActuatorLag<THRUSTERS>>,
    /// Unannounced events (`events`); a state saved before they existed has none.
    #[serde(default)]
    events: RovEvents,
    /// A current (`sea`); a state saved before it existed has none.
    #[serde(default)]
    sea: RovSea,
}

impl RovPlant {
    /// A plant at `state`, t = 0.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: RovModel,
        allocation: Allocation,
        dead_zone: ThrusterDeadZone,
        saturation: Saturation<THRUSTERS>,
        disturbance: RovDisturbance,
        state: RovState,
        dt: f64,
        divergence_limit: f64,
        lag: Option<ActuatorLag<THRUSTERS>>,
        events: RovEvents,
        sea: RovSea,
    ) -> Self {
        Self {
            model,
            allocation,
            dead_zone,
            saturation,
            disturbance,
            state,
            dt,
            steps: 0,
            divergence_limit,
            lag,
            events,
            sea,
        }
    }

    /// This plant as a causal planner models it ([`crate::sim::Task::causal_model`]):
    /// the true vehicle, allocation, dead zones and lag, and a thruster fault once it has
    /// happened; the external force (disturbance, a payload's weight, the current) held
    /// at `external` [N, N, N, N m], its estimate now; no event to come. A payload that
    /// has acted is only in `external`: the model leaves out its mass [CHOICE].
    pub fn causal_model(&self, external: [f64; 4]) -> Self {
        let fault = self.events.fault.filter(|f| f.at_step <= self.steps);
        Self {
            disturbance: RovDisturbance::constant(external, self.dt),
            events: RovEvents { payload: None, fault },
            sea: RovSea::default(),
            ..self.clone()
        }
    }

    /// This plant as a model-predictive controller models it: `model` and `dead_zone`
    /// (its nominal ones) at `state` (its measurement), the allocation and lag as
    /// configured, no external force and no event (no fault either).
    pub fn nominal_model(&self, model: RovModel, dead_zone: ThrusterDeadZone, state: RovState) -> Self {
        Self {
            model,
            dead_zone,
            state,
            events: RovEvents::default(),
            ..self.causal_model([0.0; 4])
        }
    }

    /// Advances one physics step under thruster commands `u` = Omega|Omega| (held over the step).
    #[inline]
    pub fn substep(&mut self, u: &[f64; THRUSTERS]) -> Result<PlantStep, Diverged> {
        let (step, force) = self.actuate(u);
        let mut c = self.model.coefficients();
        self.events.add_mass(self.steps, &mut c);
        let next = rk4(&RovField { c: &c, force }, &self.state, self.dt);
        self.commit(next)?;
        Ok(step)
    }

    /// Everything of a physics step before the integration: the limit, the dead
    /// zones, the allocation and the disturbance sample; also the net body force
    /// tau - d that the RK4 step holds.
    #[inline(always)]
    pub fn actuate(&mut self, u: &[f64; THRUSTERS]) -> (PlantStep, [f64; 4]) {
        let mut step = self.actuators(u);
        step.disturbance = self.sample_disturbance();
        // M v' + k + h + d = tau: d enters with a minus sign (B.1).
        let force: [f64; 4] = std::array::from_fn(|i| step.tau_applied[i] - step.disturbance[i]);
        (step, force)
    }

    /// What the thrusters apply under commands `u` (the step without its disturbance;
    /// advances the lag, if any).
    #[inline(always)]
    pub fn actuators(&mut self, u: &[f64; THRUSTERS]) -> PlantStep {
        let u = match self.lag.as_mut() {
            Some(lag) => lag.step(u),
            None => *u,
        };
        let u = self.saturation.apply(&u);
        let mut thrust_applied = self.dead_zone.apply(&u);
        self.events.thrust(self.steps, &mut thrust_applied);
        PlantStep {
            thrust_applied,
            tau_applied: self.allocation.force(&thrust_applied),
            disturbance: [0.0; 4],
            in_band: self.dead_zone.count_in_band(&u),
        }
    }

    /// The disturbance held over the physics step that starts now (advances its process).
    #[inline]
    pub fn sample_disturbance(&mut self) -> [f64; 4] {
        let mut d = self.disturbance.sample(self.time());
        self.events.add_weight(self.steps, &mut d);
        if self.sea.current.is_some() {
            let c = self.model.coefficients();
            self.sea.add_to(self.steps, &self.state, &c, &mut d);
        }
        d
    }

    /// A physics step that a lane kernel completed (its state is written at the end
    /// of the agent step, [`RovPlant::set_stepped_state`]).
    pub(super) fn count_step(&mut self) {
        self.steps += 1;
    }

    /// The state a lane kernel advanced, already checked for divergence.
    pub(super) fn set_stepped_state(&mut self, state: RovState) {
        self.state = state;
    }

    /// Whether the thrusters lag (then what they apply changes at every physics step).
    pub fn lags(&self) -> bool {
        self.lag.is_some()
    }

    /// The bound on |state| beyond which the plant diverged.
    pub fn divergence_limit(&self) -> f64 {
        self.divergence_limit
    }

    /// Ends the physics step at `next` (the state after the RK4 step), unless it diverged.
    #[inline]
    pub fn commit(&mut self, next: RovState) -> Result<(), Diverged> {
        if crate::sim::plant::diverged(&next, self.divergence_limit) {
            return Err(Diverged);
        }
        self.state = next;
        self.steps += 1;
        Ok(())
    }

    /// The physics step [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The thruster command limits.
    pub fn saturation(&self) -> &Saturation<THRUSTERS> {
        &self.saturation
    }

    /// [x, y, z, psi, v_x, v_y, v_z, w_z].
    pub fn state(&self) -> &RovState {
        &self.state
    }

    /// The fields that change during an episode (paths in its JSON form).
    pub fn evolving() -> Vec<String> {
        use crate::sim::restore::under;
        let mut paths: Vec<String> = ["state", "steps"].map(String::from).into();
        paths.extend(under(
            "disturbance/random",
            crate::processes::disturbance::Disturbance::<4>::EVOLVING,
        ));
        paths.extend(under("lag", ActuatorLag::<THRUSTERS>::EVOLVING));
        paths.extend(under("events", &RovEvents::evolving()));
        paths
    }

    /// The invariants of a restored plant's evolving fields (`field` is its path): the
    /// state within the divergence limit and the disturbance's carrier consistent with
    /// its time.
    pub fn check_restored(&self, field: &str) -> crate::error::CoreResult<()> {
        crate::sim::restore::check_within(&format!("{field}.state"), &self.state, self.divergence_limit)?;
        self.disturbance
            .check_restored(self.dt, &format!("{field}.disturbance"))
    }

    /// Physics steps taken since the episode started.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time [s], counted in whole physics steps so it never drifts.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// The episode's events.
    pub fn events(&self) -> &RovEvents {
        &self.events
    }

    /// The simulated (true) model.
    pub fn model(&self) -> &RovModel {
        &self.model
    }

    /// The episode's thruster dead zones.
    pub fn dead_zone(&self) -> &ThrusterDeadZone {
        &self.dead_zone
    }

    /// The disturbance process (its drawn parameters).
    pub fn disturbance(&self) -> &RovDisturbance {
        &self.disturbance
    }
}
