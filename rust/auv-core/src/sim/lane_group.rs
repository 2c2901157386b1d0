//! The part of a lane driver that every vehicle shares: the base controllers of a
//! chunk gathered into one lane group ([`LaneGroup`]: `PaperALanes`, `RovLanes`),
//! the due members' inputs set and updated together at each physics step, their terms
//! handed back to their loops, and the adaptive states written back at the end.

use super::simd::{F64x, Kernel, LANES};

/// Which lanes of a group update at a physics step.
#[derive(Debug, Clone, Default)]
pub struct Due {
    due: [bool; LANES],
    /// `due` as lanes of 1.0 and 0.0.
    mask: F64x,
}

impl Due {
    /// Lane `l` updates (nothing past the end).
    pub fn set(&mut self, l: usize) {
        if l < LANES {
            self.due[l] = true;
            self.mask.0[l] = 1.0;
        }
    }

    /// No lane updates.
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    /// Whether lane `l` updates.
    pub fn is_due(&self, l: usize) -> bool {
        self.due.get(l).copied().unwrap_or(false)
    }

    /// Whether any lane updates.
    pub fn any(&self) -> bool {
        self.due.contains(&true)
    }

    /// The due lanes as 1.0 and 0.0.
    pub fn mask(&self) -> &F64x {
        &self.mask
    }
}

/// Up to [`LANES`] base controllers of one shape, updated together in lanes.
pub trait LaneGroup: Sized {
    /// One env's controller.
    type Controller;
    /// What it measures.
    type State: Copy;
    /// What it tracks at one update.
    type Target;
    /// What one update returns.
    type Terms;
    /// One update's inputs of the group.
    type Inputs: Default;

    /// The controllers of the first lane's shape; `None` without any controller.
    /// Lanes of another shape (or none) are not members: they update alone.
    fn gather(controllers: &[Option<&Self::Controller>; LANES]) -> Option<Self>;
    /// Whether lane `l` is stepped here.
    fn is_member(&self, l: usize) -> bool;
    /// Lane `l` updates `c` for `state` tracking `target`.
    fn set(inputs: &mut Self::Inputs, l: usize, c: &Self::Controller, state: &Self::State, target: &Self::Target);
    /// The lanes that update.
    fn due(inputs: &mut Self::Inputs) -> &mut Due;
    /// One update of every due lane: its terms (those of other lanes are meaningless).
    fn update(&mut self, kernel: &Kernel, inputs: &Self::Inputs) -> [Self::Terms; LANES];
    /// Returns lane `l`'s adaptive states to its controller.
    fn write_back(&self, l: usize, c: &mut Self::Controller);
}

/// What the driver asks of a closed loop whose base belongs to group `G`.
pub trait BaseLoop<G: LaneGroup> {
    /// What the agent changes at every physics step.
    type Residual;
    /// The base under the agent, if any.
    fn base(&self) -> Option<&G::Controller>;
    /// The same, to return the states the group advanced.
    fn base_mut(&mut self) -> Option<&mut G::Controller>;
    /// Applies what the residual changes in the base and returns the target when an
    /// update is due at this physics step.
    fn base_target(&mut self, residual: &Self::Residual) -> Option<G::Target>;
    /// Holds the base's terms of this physics step's update.
    fn hold_terms(&mut self, terms: G::Terms);
    /// The plant's state.
    fn measured(&mut self) -> G::State;
}

/// The lane group of the first `n` loops' bases.
pub fn gather_bases<G: LaneGroup, L: BaseLoop<G>>(loops: &[&mut L]) -> Option<G> {
    let mut controllers: [Option<&G::Controller>; LANES] = std::array::from_fn(|_| None);
    for (slot, l) in controllers.iter_mut().zip(loops) {
        *slot = l.base();
    }
    G::gather(&controllers)
}

/// One physics step's base updates: every live member whose update is due updates in
/// lanes and holds its terms. Returns the members (live or not), whose command then
/// comes from their held terms.
pub fn update_bases<G: LaneGroup, L: BaseLoop<G>>(
    kernel: &Kernel,
    group: &mut G,
    inputs: &mut G::Inputs,
    loops: &mut [&mut L],
    residuals: &[L::Residual],
    live: &[bool; LANES],
) -> [bool; LANES] {
    let mut in_lanes = [false; LANES];
    G::due(inputs).clear();
    for (k, (lp, r)) in loops.iter_mut().zip(residuals).enumerate().take(LANES) {
        if !(live[k] && group.is_member(k)) {
            continue;
        }
        in_lanes[k] = true;
        if let Some(target) = lp.base_target(r) {
            let state = lp.measured();
            if let Some(c) = lp.base() {
                G::set(inputs, k, c, &state, &target);
            }
        }
    }
    if G::due(inputs).any() {
        let terms = group.update(kernel, inputs);
        for (k, (lp, t)) in loops.iter_mut().zip(terms).enumerate() {
            if G::due(inputs).is_due(k) {
                lp.hold_terms(t);
            }
        }
    }
    in_lanes
}

/// Returns the group's adaptive states to the loops' bases.
pub fn write_back_bases<G: LaneGroup, L: BaseLoop<G>>(group: &G, loops: &mut [&mut L]) {
    for (k, lp) in loops.iter_mut().enumerate().take(LANES) {
        if let Some(c) = lp.base_mut() {
            group.write_back(k, c);
        }
    }
}
