//! What every vehicle's base controllers share in lanes: the controllers of a chunk
//! gathered into one lane group ([`LaneGroup`]: `PaperALanes`, `RovLanes`), the due
//! members ([`Due`]) updated together at a physics step, and the adaptive states
//! written back at the end.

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
