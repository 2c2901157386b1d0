//! A base controller under a zero-order hold: it runs every `steps_per_update`
//! physics steps and its terms are held in between. Controllers know nothing of envs:
//! they map a state and a target to their terms.

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::timing::Timing;

/// A classical controller as the closed loop runs it.
pub trait Controller: Clone + std::fmt::Debug + Send + Sync + Serialize + DeserializeOwned {
    /// The state it measures.
    type State;
    /// What it tracks at one instant.
    type Target;
    /// Its output and internal terms (reported in info as `base_*`).
    type Terms: Copy + Default + std::fmt::Debug + PartialEq + Send + Sync + Serialize + DeserializeOwned;
    /// Clears its adaptive state (start of an episode).
    fn reset(&mut self);
    /// Update interval [s] (its adaptive laws integrate over it).
    fn period(&self) -> f64;
    /// One update: the terms for `state` tracking `target`.
    fn compute(&mut self, state: &Self::State, target: &Self::Target) -> Self::Terms;
}

/// An optional controller, its update interval and its held terms.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(bound = "")]
pub struct ZeroOrderHold<C: Controller> {
    controller: Option<C>,
    steps_per_update: u64,
    terms: C::Terms,
}

impl<C: Controller> ZeroOrderHold<C> {
    /// The fields that change during an episode (paths in its JSON form), given the
    /// controller's own.
    pub fn evolving(controller: &[String]) -> Vec<String> {
        let mut paths = vec!["terms".to_string()];
        paths.extend(crate::sim::restore::under("controller", controller));
        paths
    }

    /// Holds `controller` (reset here), updating it every `period` of the controller
    /// in whole physics steps of `timing`.
    pub fn new(controller: Option<C>, timing: &Timing) -> Self {
        let controller = controller.map(|mut c| {
            c.reset();
            c
        });
        let steps_per_update = controller.as_ref().map_or(1, |c| timing.steps_per_update(c.period()));
        Self {
            controller,
            steps_per_update,
            terms: C::Terms::default(),
        }
    }

    /// At physics step `step`, recomputes the terms if an update is due (tracking
    /// `target()`); returns whether it did. Without a controller nothing happens.
    pub fn update(&mut self, step: u64, state: &C::State, target: impl FnOnce() -> C::Target) -> bool {
        if !self.due(step) {
            return false;
        }
        match self.controller.as_mut() {
            Some(ctrl) => {
                self.terms = ctrl.compute(state, &target());
                true
            }
            None => false,
        }
    }

    /// Whether an update is due at physics step `step` (never without a controller).
    #[inline]
    pub fn due(&self, step: u64) -> bool {
        // Most controllers update at every physics step: skip the integer division then.
        self.controller.is_some() && (self.steps_per_update == 1 || step.is_multiple_of(self.steps_per_update))
    }

    /// Holds `terms`, an update computed by the caller (the lane driver) when `due`;
    /// nothing without a controller.
    pub fn hold(&mut self, terms: C::Terms) {
        if self.controller.is_some() {
            self.terms = terms;
        }
    }

    /// Whether a controller runs.
    pub fn is_active(&self) -> bool {
        self.controller.is_some()
    }

    /// The controller, if any.
    pub fn controller(&self) -> Option<&C> {
        self.controller.as_ref()
    }

    /// The controller, if any, to hand it measurements between updates.
    pub fn controller_mut(&mut self) -> Option<&mut C> {
        self.controller.as_mut()
    }

    /// The held terms (zeros without a controller or before the first update).
    pub fn terms(&self) -> &C::Terms {
        &self.terms
    }
}
