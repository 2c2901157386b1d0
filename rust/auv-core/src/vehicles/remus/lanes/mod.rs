//! The REMUS physics of up to [`LANES`] episodes at once (structure of arrays): the
//! one env's own generic code (the RK4 step of `RemusField` with the carried pitch
//! trigonometry, the actuators, the Paper A update) on registers of lanes, so every
//! lane is bit for bit the plant stepped alone ([`ActuatedPlant`]).
//! [`substeps_lanes`] runs a whole agent step in lanes (`agent_step.rs`) when no
//! controller runs or when every loop's Paper A base belongs to one lane group
//! ([`PaperALanes`](super::control::lanes::PaperALanes)): the command, the
//! saturation, the dead zone, a sinusoidal disturbance, the records and the base's
//! update then stay in lanes, and only the reference (at each update), a drawn
//! disturbance and the step counters are per episode. A group that mixes bases of
//! different shapes (only a hand-edited state makes one) steps env by env.

// Lane and channel indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

mod agent_step;
mod rk4;

use super::control::lanes::PaperALanes;
use super::control::{ControlTerms, DepthTarget, PaperAController};
use super::plant::{ActuatedPlant, Substep};
use crate::sim::agent_lanes::AgentLanes;
use crate::sim::lane_group::LaneGroup;
use crate::sim::simd::{Kernel, LANES};
use crate::sim::tally;
use crate::sim::{CommandRecord, Diverged, SubstepTally};
use agent_step::{Commands, RemusLanes};
use rk4::Coefficients;

/// A REMUS closed loop as the lane driver runs it: one physics step is `begin`
/// (the command), the plant's `actuate`, the RK4 step, then `end` (the record). With a
/// Paper A base, `begin` is split so that the bases update in lanes: `base_target`,
/// then (the lane update) `hold_terms`, then the held terms' command plus
/// `residual_force`, which the lane kernel computes.
pub trait RemusLoop {
    /// What the agent changes at every physics step.
    type Residual;
    /// The command of this physics step (base update and residual); `Err` for a
    /// non-finite command, which ends the episode as diverged.
    fn begin(&mut self, residual: &Self::Residual) -> Result<[f64; 3], Diverged>;
    /// The plant.
    fn plant_mut(&mut self) -> &mut ActuatedPlant;
    /// The record of a completed physics step (and the loop's own bookkeeping).
    fn end(&mut self, command: [f64; 3], sub: Substep) -> CommandRecord<3>;

    /// Channels summed in the record's command change, in order.
    const CHANGE_CHANNELS: &'static [usize];
    /// Channels counted in the dead band.
    const BAND_CHANNELS: &'static [usize];
    /// `Some(begin(residual))` when no controller runs under the agent, so the command
    /// is the same at every physics step of the agent step and `begin` has no other
    /// effect; `end` is then [`CommandRecord`] from the command, what the plant
    /// applies, the disturbance and the changes from [`RemusLoop::baselines`].
    /// Such loops run the whole agent step in lanes. `None`: a controller updates it.
    fn constant_command(&mut self, residual: &Self::Residual) -> Option<Result<[f64; 3], Diverged>>;
    /// The previous physics step's command and applied force (`None` at the start of
    /// an episode), from which `end` takes the changes.
    fn baselines(&self) -> (Option<[f64; 3]>, Option<[f64; 3]>);
    /// What `end` leaves as the baselines after a step that commanded `command` and applied `applied`.
    fn set_baselines(&mut self, command: [f64; 3], applied: [f64; 3]);

    /// The Paper A base under the agent, if any (the lane driver gathers it). A loop
    /// that has one must implement `base_mut`, `base_target`, `hold_terms`,
    /// `held_terms` and `residual_force` too, with `begin` the held terms' command
    /// plus the residual force after the update: the defaults are those of a loop
    /// without a base.
    fn base(&self) -> Option<&PaperAController> {
        None
    }
    /// The same, to return the states the lane driver advanced.
    fn base_mut(&mut self) -> Option<&mut PaperAController> {
        None
    }
    /// `begin` up to the base's update: the target (with the residual's reference
    /// shift) when an update is due at this physics step. The lane driver then
    /// computes it and hands it to [`RemusLoop::hold_terms`].
    fn base_target(&mut self, _residual: &Self::Residual) -> Option<DepthTarget> {
        None
    }
    /// Holds the base's terms of this physics step's update.
    fn hold_terms(&mut self, _terms: ControlTerms) {}
    /// The base's held terms (zeros without a base or before its first update).
    fn held_terms(&self) -> ControlTerms {
        ControlTerms::default()
    }
    /// What `begin` adds to the held terms' command.
    fn residual_force(&self, _residual: &Self::Residual) -> [f64; 3] {
        [0.0; 3]
    }

    /// The scalar physics step: `begin`, `actuate`, RK4, `end`.
    fn substep(&mut self, residual: &Self::Residual) -> Result<CommandRecord<3>, Diverged> {
        let command = self.begin(residual)?;
        let sub = self.plant_mut().substep(&command)?;
        Ok(self.end(command, sub))
    }
}

/// `substeps` physics steps of every loop (at most [`LANES`]), each recorded in its
/// tally as the scalar loop would, each stopped at its own divergence.
pub fn substeps_lanes<L: RemusLoop>(
    kernel: &Kernel,
    loops: &mut [&mut L],
    residuals: &[L::Residual],
    substeps: usize,
    tallies: &mut [SubstepTally<CommandRecord<3>>],
) {
    let n = loops.len().min(LANES).min(residuals.len()).min(tallies.len());
    let mut lagged = 0;
    for l in loops[..n].iter_mut() {
        lagged += usize::from(l.plant_mut().lag.is_some());
    }
    if lagged != 0 && lagged != n {
        // Plants with and without an actuator lag (only a hand-edited state mixes them).
        return each_alone(&mut loops[..n], residuals, substeps, tallies);
    }
    let coefficients = Coefficients::gather(loops[..n].iter_mut().map(|l| {
        let p = l.plant_mut();
        (p.model.coefficients(), p.dt, p.divergence_limit)
    }));
    let mut commands = [None; LANES];
    for k in 0..n {
        match loops[k].constant_command(&residuals[k]) {
            Some(c) => commands[k] = Some(c),
            None => break,
        }
    }
    if commands[..n].iter().all(Option::is_some) {
        let commands = commands.map(|c| c.unwrap_or(Err(Diverged)));
        kernel.run(AgentLanes {
            plant: RemusLanes::new(&mut loops[..n], Commands::Constant(commands), &coefficients),
            substeps,
            tallies: &mut tallies[..n],
        });
        return;
    }
    // The bases of one shape update together in lanes; any other updates alone in `begin`.
    let mut bases = [None; LANES];
    for (slot, l) in bases.iter_mut().zip(loops[..n].iter()) {
        *slot = l.base();
    }
    let base = PaperALanes::gather(&bases);
    if let Some(mut b) = base {
        if (0..n).all(|k| b.is_member(k)) {
            let commands = Commands::Base {
                base: &mut b,
                residuals: &residuals[..n],
            };
            kernel.run(AgentLanes {
                plant: RemusLanes::new(&mut loops[..n], commands, &coefficients),
                substeps,
                tallies: &mut tallies[..n],
            });
            return;
        }
    }
    // A group that mixes bases of different shapes (a hand-edited state) steps env by env.
    each_alone(&mut loops[..n], residuals, substeps, tallies);
}

/// `substeps` physics steps of each loop alone, as the scalar path.
fn each_alone<L: RemusLoop>(
    loops: &mut [&mut L],
    residuals: &[L::Residual],
    substeps: usize,
    tallies: &mut [SubstepTally<CommandRecord<3>>],
) {
    tally::each_alone(loops, residuals, substeps, tallies, |lp, r, t| {
        lp.substep(r).map(|rec| t.add(rec))
    });
}
