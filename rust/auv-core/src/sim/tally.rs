//! The statistics of one agent step's physics steps, as the env reports them (step
//! mean disturbance, command and applied total variation, dead-band count, the last
//! record), and the reference substep loop that fills them. The scalar path and every
//! lane kernel add records through [`SubstepTally::add`], so both sum in one order.

use super::plant::Diverged;
use super::task::{StepRecord, Task, MAX_ACTION};

/// What the physics steps of one agent step reported so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubstepTally<R> {
    /// The record of the latest completed physics step.
    pub last: Option<R>,
    /// Sum of the disturbance over the completed steps.
    pub dist_sum: [f64; MAX_ACTION],
    /// Sum of the command changes.
    pub tv: f64,
    /// Sum of the applied-force changes.
    pub applied_tv: f64,
    /// Channel-steps spent strictly inside the dead band.
    pub in_band: u32,
    /// Completed physics steps.
    pub done: u32,
    /// A physics step diverged (the loop stopped there).
    pub diverged: bool,
}

impl<R> Default for SubstepTally<R> {
    fn default() -> Self {
        Self {
            last: None,
            dist_sum: [0.0; MAX_ACTION],
            tv: 0.0,
            applied_tv: 0.0,
            in_band: 0,
            done: 0,
            diverged: false,
        }
    }
}

impl<R: StepRecord> SubstepTally<R> {
    /// Counts one completed physics step.
    #[inline]
    pub fn add(&mut self, rec: R) {
        for (sum, d) in self.dist_sum.iter_mut().zip(rec.disturbance()) {
            *sum += d;
        }
        self.tv += rec.command_change();
        self.applied_tv += rec.applied_change();
        self.in_band += rec.channels_in_band();
        self.done += 1;
        self.last = Some(rec);
    }
}

/// [`run_substeps`] of each loop with its residual into its tally, one after the other.
pub fn run_each<T: Task>(
    loops: &mut [&mut T::Loop],
    residuals: &[T::Residual],
    substeps: usize,
    tallies: &mut [SubstepTally<T::Record>],
) {
    each_alone(loops, residuals, substeps, tallies, |lp, r, t| {
        T::substep(lp, r).map(|rec| t.add(rec))
    });
}

/// `substeps` physics steps of each loop with its residual, one loop after the other,
/// each stopped at its divergence: `step` takes one physics step of a loop and adds
/// its record to the tally. The reference loop, and the lane drivers' fallback for
/// groups that cannot step in lanes.
pub fn each_alone<L, R, Rec>(
    loops: &mut [&mut L],
    residuals: &[R],
    substeps: usize,
    tallies: &mut [SubstepTally<Rec>],
    mut step: impl FnMut(&mut L, &R, &mut SubstepTally<Rec>) -> Result<(), Diverged>,
) {
    for ((lp, r), t) in loops.iter_mut().zip(residuals).zip(tallies.iter_mut()) {
        for _ in 0..substeps {
            if step(lp, r, t).is_err() {
                t.diverged = true;
                break;
            }
        }
    }
}

/// The reference substep loop: `substeps` physics steps of `lp`, stopping at divergence.
pub fn run_substeps<T: Task>(
    lp: &mut T::Loop,
    residual: &T::Residual,
    substeps: usize,
    tally: &mut SubstepTally<T::Record>,
) {
    for _ in 0..substeps {
        match T::substep(lp, residual) {
            Ok(rec) => tally.add(rec),
            Err(_) => {
                tally.diverged = true;
                break;
            }
        }
    }
}
