//! The actuated plant of one episode: command -> saturation -> dead zone ->
//! (+ disturbance) -> RK4 substep. No task logic lives here.

use crate::integrate::rk4;
use crate::vehicles::remus::actuators::{ActuatorLag, DeadZone, Saturation};
use crate::vehicles::remus::disturbance::RemusDisturbance;
use crate::vehicles::remus::events::RemusEvents;
use crate::vehicles::remus::model::RemusField;
use crate::vehicles::remus::sea::RemusSea;
use crate::vehicles::remus::{rotate_trig, RemusModel, RemusState};

/// One physics step's actuator and disturbance values.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Substep {
    /// Force after saturation and the dead zone [N, N, N m].
    pub tau_applied: [f64; 3],
    /// External force held over the step [N, N, N m]: the disturbance, plus a payload
    /// change once it acts (`events`), plus the waves' and the current's (`sea`).
    pub disturbance: [f64; 3],
}

pub use crate::sim::Diverged;

/// The simulated vehicle with its actuators and disturbance.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ActuatedPlant {
    pub(super) model: RemusModel,
    dead_zone: DeadZone,
    saturation: Saturation<3>,
    pub(super) disturbance: RemusDisturbance,
    pub(super) state: RemusState,
    pub(super) dt: f64,
    pub(super) steps: u64,
    pub(super) divergence_limit: f64,
    /// sin and cos of the current pitch, carried from step to step (see [`ActuatedPlant::substep`]).
    pub(super) pitch_trig: (f64, f64),
    /// The actuators' lag ahead of the saturation, if any (`actuator_dynamics`).
    #[serde(default)]
    pub(super) lag: Option<ActuatorLag<3>>,
    /// Unannounced events (`events`); a state saved before they existed has none.
    #[serde(default)]
    pub(super) events: RemusEvents,
    /// Waves and a current (`sea`); a state saved before they existed has none.
    #[serde(default)]
    pub(super) sea: RemusSea,
}

/// Physics steps between exact re-evaluations of the carried sin/cos of the pitch.
pub(super) const TRIG_REANCHOR_STEPS: u64 = 1024;

impl ActuatedPlant {
    /// A plant at `state`, t = 0.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: RemusModel,
        dead_zone: DeadZone,
        saturation: Saturation<3>,
        disturbance: RemusDisturbance,
        state: RemusState,
        dt: f64,
        divergence_limit: f64,
        lag: Option<ActuatorLag<3>>,
        events: RemusEvents,
        sea: RemusSea,
    ) -> Self {
        Self {
            model,
            dead_zone,
            saturation,
            disturbance,
            state,
            dt,
            steps: 0,
            divergence_limit,
            pitch_trig: state[2].sin_cos(),
            lag,
            events,
            sea,
        }
    }

    /// This plant as a causal planner models it ([`crate::sim::Task::causal_model`]):
    /// the true vehicle, dead zone and lag, with the external force (disturbance, a
    /// payload change that has acted, the sea) held at `external` [N, N, N m], its
    /// estimate now, and no event to come.
    pub fn causal_model(&self, external: [f64; 3]) -> Self {
        Self {
            disturbance: RemusDisturbance::constant(
                external,
                self.dt,
                crate::rng::stream(0, crate::rng::Stream::Disturbance),
            ),
            events: RemusEvents::default(),
            sea: RemusSea::default(),
            ..self.clone()
        }
    }

    /// This plant as a model-predictive controller models it: `model` and `dead_zone`
    /// (its nominal ones) at `state` (its measurement), the lag as configured, no
    /// external force and no event.
    pub fn nominal_model(&self, model: RemusModel, dead_zone: DeadZone, state: RemusState) -> Self {
        Self {
            model,
            dead_zone,
            state,
            pitch_trig: state[2].sin_cos(),
            ..self.causal_model([0.0; 3])
        }
    }

    /// Advances one physics step under command `tau_command` (held over the step).
    pub fn substep(&mut self, tau_command: &[f64; 3]) -> Result<Substep, Diverged> {
        let (sub, force) = self.actuate(tau_command);
        self.advance(&force)?;
        Ok(sub)
    }

    /// The actuators and the disturbance of one physics step: what is applied and the
    /// total force [N, N, N m] held over it (advances the disturbance process).
    #[inline]
    pub fn actuate(&mut self, tau_command: &[f64; 3]) -> (Substep, [f64; 3]) {
        let tau_applied = match self.lag.as_mut() {
            Some(lag) => {
                let lagged = lag.step(tau_command);
                self.applied(&lagged)
            }
            None => self.applied(tau_command),
        };
        let mut disturbance = self.sample_disturbance();
        if let Some(event) = self.events.force(self.steps, || self.step_trig()) {
            disturbance = std::array::from_fn(|i| disturbance[i] + event[i]);
        }
        if self.sea.any() {
            let sea = self.sea.force(self.steps, &self.state, self.step_trig(), &self.model);
            disturbance = std::array::from_fn(|i| disturbance[i] + sea[i]);
        }
        let force = std::array::from_fn(|i| tau_applied[i] + disturbance[i]);
        (
            Substep {
                tau_applied,
                disturbance,
            },
            force,
        )
    }

    /// What the actuators apply for `tau_command` without a lag (or for the lag's
    /// output): saturation, then the dead zone.
    #[inline]
    pub fn applied(&self, tau_command: &[f64; 3]) -> [f64; 3] {
        self.dead_zone.apply(&self.saturation.apply(tau_command))
    }

    /// The disturbance held over the physics step that starts now (advances its process).
    #[inline]
    pub fn sample_disturbance(&mut self) -> [f64; 3] {
        let t = self.time();
        self.disturbance.sample(t)
    }

    /// The RK4 step under `force`; on divergence the state stays the last finite one.
    /// `vehicles::remus::lanes` does the same for several plants at once.
    fn advance(&mut self, force: &[f64; 3]) -> Result<(), Diverged> {
        let theta0 = self.state[2];
        // The pitch moves by about q h per step, so every sin/cos the four RK4 stages and
        // the next step need follows from the carried pair by angle addition; an exact
        // libm evaluation every TRIG_REANCHOR_STEPS keeps rounding from accumulating.
        let (sin0, cos0) = self.step_trig();
        let k = self.model.coefficients();
        let field = RemusField {
            k: &k,
            force: *force,
            trig0: (sin0, cos0),
            theta0,
        };
        let next = rk4(&field, &self.state, self.dt);
        if crate::sim::plant::diverged(&next, self.divergence_limit) {
            return Err(Diverged);
        }
        self.pitch_trig = rotate_trig(sin0, cos0, theta0, next[2]);
        self.state = next;
        self.steps += 1;
        Ok(())
    }

    /// sin and cos of the pitch at the start of this step: carried, or exact every
    /// `TRIG_REANCHOR_STEPS`.
    #[inline]
    pub(super) fn step_trig(&self) -> (f64, f64) {
        if self.steps.is_multiple_of(TRIG_REANCHOR_STEPS) {
            self.state[2].sin_cos()
        } else {
            self.pitch_trig
        }
    }

    /// [x, z, theta, u, w, q].
    pub fn state(&self) -> &RemusState {
        &self.state
    }

    /// The episode's events.
    pub fn events(&self) -> &RemusEvents {
        &self.events
    }

    /// The fields that change during an episode (paths in its JSON form).
    pub fn evolving() -> Vec<String> {
        use crate::sim::restore::under;
        let mut paths: Vec<String> = ["state", "steps", "pitch_trig"].map(String::from).into();
        paths.extend(under("disturbance", RemusDisturbance::EVOLVING));
        paths.extend(under("lag", ActuatorLag::<3>::EVOLVING));
        paths.extend(under("sea", RemusSea::EVOLVING));
        paths
    }

    /// The invariants of a restored plant's evolving fields (`field` is its path): the
    /// state within the divergence limit, the carried sin and cos of the pitch, the
    /// disturbance's carrier and the waves' consistent with what they cache.
    pub fn check_restored(&self, field: &str) -> crate::error::CoreResult<()> {
        use crate::sim::restore::{check_close, check_within};
        check_within(&format!("{field}.state"), &self.state, self.divergence_limit)?;
        let (s, c) = self.state[2].sin_cos();
        check_close(
            &format!("{field}.pitch_trig"),
            &[self.pitch_trig.0, self.pitch_trig.1],
            &[s, c],
            1e-6,
        )?;
        self.sea.check_restored(&format!("{field}.sea"), self.steps)?;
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

    /// The actuator limits.
    pub fn saturation(&self) -> &Saturation<3> {
        &self.saturation
    }

    /// The episode's dead zone.
    pub fn dead_zone(&self) -> &DeadZone {
        &self.dead_zone
    }

    /// The simulated (true) model.
    pub fn model(&self) -> &RemusModel {
        &self.model
    }

    /// The disturbance process (its drawn parameters).
    pub fn disturbance(&self) -> &RemusDisturbance {
        &self.disturbance
    }
}
