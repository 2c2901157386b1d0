//! The ROV physics of up to [`LANES`] episodes at once (structure of arrays): the
//! one env's generic RK4 step of [`RovField`] on registers of lanes (the yaw's
//! `sin_cos` is libm's, lane by lane), so every lane is bit for bit the plant stepped
//! alone. The Paper B bases of the group update together
//! in lanes too ([`RovLanes`]). The thrusters, allocation, disturbance draw and
//! records stay per episode: [`substeps_lanes`] interleaves them.

// Lane and state indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use pulp::Simd;

use super::control::{RovControlTerms, RovController};
use super::control_lanes::{RovInputs, RovLanes};
use super::model::{RovCoefficients, RovField};
use super::plant::{PlantStep, RovPlant};
use super::RovState;
use crate::integrate::rk4;
use crate::processes::pose_reference::RovRefPoint;
use crate::sim::lane_group::{gather_bases, update_bases, write_back_bases, BaseLoop};
use crate::sim::real::{gather, LaneStore, RegStore};
use crate::sim::simd::{F64x, Kernel, LaneOp, LANES, V};
use crate::sim::{Diverged, StepRecord, SubstepTally};

/// An ROV closed loop as the lane driver runs it: one physics step is `begin` (the
/// command), the plant's `actuate`, the RK4 step, then `end` (the record).
pub trait RovLoop {
    /// What the agent changes at every physics step.
    type Residual;
    /// What a physics step commands.
    type Command: Copy + Default;
    /// The record of a physics step.
    type Record: StepRecord;
    /// The command of this physics step; `Err` for a non-finite command.
    fn begin(&mut self, residual: &Self::Residual) -> Result<Self::Command, Diverged>;
    /// The thruster commands of `command`.
    fn thrusts(command: &Self::Command) -> &[f64; super::THRUSTERS];
    /// The plant.
    fn plant_mut(&mut self) -> &mut RovPlant;
    /// The record of a completed physics step, added to `tally`.
    fn end_into(&mut self, command: &Self::Command, step: &PlantStep, tally: &mut SubstepTally<Self::Record>);

    /// The Paper B base under the agent, if any (the lane driver updates it in
    /// lanes). A loop that has one must implement `base_mut`, `base_target`,
    /// `hold_terms` and `held_command` too: the defaults are those of a loop without a base.
    fn base(&self) -> Option<&RovController> {
        None
    }
    /// The same, to return the states the lane driver advanced.
    fn base_mut(&mut self) -> Option<&mut RovController> {
        None
    }
    /// `begin` up to the base's update: applies what the residual changes in the
    /// base, and returns the target when an update is due at this physics step.
    fn base_target(&mut self, _residual: &Self::Residual) -> Option<RovRefPoint> {
        None
    }
    /// Holds the base's terms of this physics step's update.
    fn hold_terms(&mut self, _terms: RovControlTerms) {}
    /// `begin` after the base's update: the command from the held terms.
    fn held_command(&mut self, residual: &Self::Residual) -> Result<Self::Command, Diverged> {
        self.begin(residual)
    }
}

/// `substeps` physics steps of every loop (at most [`LANES`]), each recorded in its
/// tally as the scalar loop would, each stopped at its own divergence.
pub fn substeps_lanes<L: RovLoop>(
    kernel: &Kernel,
    loops: &mut [&mut L],
    residuals: &[L::Residual],
    substeps: usize,
    tallies: &mut [SubstepTally<L::Record>],
) {
    let n = loops.len().min(LANES).min(residuals.len()).min(tallies.len());
    let coefficients = Coefficients::gather(loops[..n].iter_mut().map(|l| &*l.plant_mut()));
    let mut live = [false; LANES];
    live[..n].fill(true);
    let mut commands = [L::Command::default(); LANES];
    let mut steps = [PlantStep::default(); LANES];
    // The bases of one shape update together in lanes; any other updates alone in `begin`.
    let mut base: Option<RovLanes> = gather_bases(&loops[..n]);
    let mut inputs = RovInputs::default();
    for _ in 0..substeps {
        let in_lanes = match base.as_mut() {
            Some(b) => update_bases(kernel, b, &mut inputs, &mut loops[..n], residuals, &live),
            None => [false; LANES],
        };
        let mut x = [[0.0; LANES]; 8];
        let mut force = [[0.0; LANES]; 4];
        for k in 0..n {
            if !live[k] {
                continue;
            }
            let command = if in_lanes[k] {
                loops[k].held_command(&residuals[k])
            } else {
                loops[k].begin(&residuals[k])
            };
            match command {
                Ok(command) => {
                    commands[k] = command;
                    let plant = loops[k].plant_mut();
                    let (step, f) = plant.actuate(L::thrusts(&commands[k]));
                    steps[k] = step;
                    let s = plant.state();
                    for i in 0..8 {
                        x[i][k] = s[i];
                    }
                    for i in 0..4 {
                        force[i][k] = f[i];
                    }
                }
                Err(Diverged) => {
                    live[k] = false;
                    tallies[k].diverged = true;
                }
            }
        }
        let next = kernel.run(Rk4 {
            x: x.map(F64x),
            force: force.map(F64x),
            c: &coefficients,
        });
        for k in 0..n {
            if !live[k] {
                continue;
            }
            let state: RovState = std::array::from_fn(|i| next[i].0[k]);
            if loops[k].plant_mut().commit(state).is_err() {
                live[k] = false;
                tallies[k].diverged = true;
            } else {
                loops[k].end_into(&commands[k], &steps[k], &mut tallies[k]);
            }
        }
        if !live.contains(&true) {
            break;
        }
    }
    if let Some(b) = base.as_ref() {
        write_back_bases(b, &mut loops[..n]);
    }
}

impl<L: RovLoop> BaseLoop<RovLanes> for L {
    type Residual = L::Residual;

    fn base(&self) -> Option<&RovController> {
        RovLoop::base(self)
    }
    fn base_mut(&mut self) -> Option<&mut RovController> {
        RovLoop::base_mut(self)
    }
    fn base_target(&mut self, residual: &L::Residual) -> Option<RovRefPoint> {
        RovLoop::base_target(self, residual)
    }
    fn hold_terms(&mut self, terms: RovControlTerms) {
        RovLoop::hold_terms(self, terms);
    }
    fn measured(&mut self) -> RovState {
        *self.plant_mut().state()
    }
}

/// Each lane's model coefficients and physics step.
struct Coefficients {
    model: RovCoefficients<F64x>,
    dt: F64x,
}

impl Coefficients {
    /// Lanes past the plants given copy the first plant (their results are dropped).
    fn gather<'a>(plants: impl Iterator<Item = &'a RovPlant>) -> Self {
        let mut dt = [0.0; LANES];
        let mut models = [RovCoefficients::default(); LANES];
        let mut n = 0;
        for ((d, m), p) in dt.iter_mut().zip(models.iter_mut()).zip(plants) {
            (*d, *m) = (p.dt(), p.model().coefficients());
            n += 1;
        }
        for l in n.max(1)..LANES {
            dt[l] = dt[0];
        }
        let model = match gather(&models[..n]) {
            Some((m, _)) => m,
            None => LaneStore::splat_lane(&RovCoefficients::default()),
        };
        Self { model, dt: F64x(dt) }
    }
}

/// The generic [`rk4`] of [`RovField`] (the scalar plant's own code), lane by lane.
struct Rk4<'a> {
    x: [F64x; 8],
    force: [F64x; 4],
    c: &'a Coefficients,
}

impl LaneOp for Rk4<'_> {
    type Output = [F64x; 8];

    #[inline(always)]
    fn run<S: Simd>(self, simd: S) -> [F64x; 8] {
        let Rk4 { x, force, c } = self;
        let mut next = [F64x::splat(0.0); 8];
        for ch in 0..V::<S>::CHUNKS {
            let model = c.model.load(simd, ch);
            let field = RovField {
                c: &model,
                force: force.load(simd, ch),
            };
            next.store(rk4(&field, &x.load(simd, ch), c.dt.load(simd, ch)), ch);
        }
        next
    }
}
