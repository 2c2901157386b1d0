//! The ROV physics of up to [`LANES`] episodes at once (structure of arrays): the
//! one env's generic RK4 step of [`RovField`] on registers of lanes (the yaw's
//! `sin_cos` is libm's, lane by lane), so every lane is bit for bit the plant stepped
//! alone. Without a controller, the command is the same at every physics step, so the
//! thrusters and the allocation act once per agent step and the whole agent step runs
//! in lanes ([`AgentLanes`]; the disturbance draw stays per episode). With a base,
//! the Paper B bases of the group update together in lanes ([`RovLanes`]) and the
//! thrusters, allocation, disturbance draw and records stay per episode:
//! [`substeps_lanes`] interleaves them.

// Lane and state indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use pulp::Simd;

use super::control::{RovControlTerms, RovController};
use super::control_lanes::{RovInputs, RovLanes};
use super::model::{RovCoefficients, RovField};
use super::plant::{PlantStep, RovPlant};
use super::{RovState, THRUSTERS};
use crate::integrate::rk4;
use crate::processes::pose_reference::RovRefPoint;
use crate::sim::agent_lanes::{
    lane_of, pick, set_lane, AgentLanes, Channels, PlantCoefficients, PlantLanes, SinusoidLanes, Source, StepLanes,
};
use crate::sim::lane_group::{gather_bases, update_bases, write_back_bases, BaseLoop};
use crate::sim::real::{LaneStore, RegStore};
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

    /// `Some(begin(residual))` when no controller runs under the agent, so the command
    /// is the same at every physics step of the agent step and `begin` has no other
    /// effect; `end_into` then adds [`RovLoop::record_of`] with the changes from
    /// [`RovLoop::baselines`]. Such loops run the whole agent step in lanes.
    fn constant_command(&mut self, _residual: &Self::Residual) -> Option<Result<Self::Command, Diverged>> {
        None
    }
    /// The previous physics step's thruster commands and applied thrusts (`None` at
    /// the start of an episode), from which `end_into` takes the changes.
    fn baselines(&self) -> (Option<[f64; THRUSTERS]>, Option<[f64; THRUSTERS]>);
    /// What `end_into` leaves as the baselines after a step that commanded `command` and applied `applied`.
    fn set_baselines(&mut self, command: [f64; THRUSTERS], applied: [f64; THRUSTERS]);
    /// The record `end_into` makes of a step under `command` with these changes.
    fn record_of(command: &Self::Command, step: &PlantStep, command_change: f64, applied_change: f64) -> Self::Record;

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
    let coefficients = Coefficients::gather(loops[..n].iter_mut().map(|l| {
        let p = l.plant_mut();
        (p.model().coefficients(), p.dt(), p.divergence_limit())
    }));
    let mut constant = [None; LANES];
    for k in 0..n {
        match loops[k].constant_command(&residuals[k]) {
            Some(c) => constant[k] = Some(c),
            None => break,
        }
    }
    if constant[..n].iter().all(Option::is_some) {
        let commands = constant.map(|c| c.unwrap_or(Err(Diverged)));
        kernel.run(AgentLanes {
            plant: ConstantLanes::new(&mut loops[..n], commands, &coefficients),
            substeps,
            tallies: &mut tallies[..n],
        });
        return;
    }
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
        let next = kernel.run(Rk4Op {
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

/// Each lane's model coefficients, physics step and divergence limit.
type Coefficients = PlantCoefficients<RovCoefficients<F64x>>;

/// The generic [`rk4`] of [`RovField`] (the scalar plant's own code), dispatched.
struct Rk4Op<'a> {
    x: [F64x; 8],
    force: [F64x; 4],
    c: &'a Coefficients,
}

impl LaneOp for Rk4Op<'_> {
    type Output = [F64x; 8];

    #[inline(always)]
    fn run<S: Simd>(self, simd: S) -> [F64x; 8] {
        rk4_lanes(simd, &self.x, &self.force, self.c)
    }
}

/// The RK4 step of every lane under `force`, register by register.
#[inline(always)]
fn rk4_lanes<S: Simd>(simd: S, x: &[F64x; 8], force: &[F64x; 4], c: &Coefficients) -> [F64x; 8] {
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

/// The ROV lanes of an agent step without a controller: each lane's command, and
/// what its thrusters apply, are the same at every physics step.
struct ConstantLanes<'a, 'b, L: RovLoop> {
    loops: &'a mut [&'b mut L],
    commands: [Result<L::Command, Diverged>; LANES],
    /// What each lane's thrusters apply ([`RovPlant::actuators`]).
    steps: [PlantStep; LANES],
    tau_applied: [F64x; 4],
    c: &'a Coefficients,
    x: [F64x; 8],
    /// The RK4 step's result, until the lanes that did not diverge take it.
    next: [F64x; 8],
}

impl<'a, 'b, L: RovLoop> ConstantLanes<'a, 'b, L> {
    fn new(loops: &'a mut [&'b mut L], commands: [Result<L::Command, Diverged>; LANES], c: &'a Coefficients) -> Self {
        let zero = F64x::splat(0.0);
        Self {
            loops,
            commands,
            steps: [PlantStep::default(); LANES],
            tau_applied: [zero; 4],
            c,
            x: [zero; 8],
            next: [zero; 8],
        }
    }
}

impl<L: RovLoop> PlantLanes for ConstantLanes<'_, '_, L> {
    type Record = L::Record;
    const COMMAND: usize = THRUSTERS;
    const APPLIED: usize = THRUSTERS;
    const DISTURBANCE: usize = 4;
    const CHANGE_CHANNELS: &'static [usize] = &[0, 1, 2, 3, 4, 5, 6, 7];

    fn loops(&self) -> usize {
        self.loops.len()
    }

    fn gather(&mut self, k: usize, st: &mut StepLanes, _sinus: &mut SinusoidLanes) -> Result<Source, Diverged> {
        let command = self.commands[k]?;
        let (last_command, last_applied) = self.loops[k].baselines();
        st.set_baselines(
            k,
            last_command.as_ref().map(|c| &c[..]),
            last_applied.as_ref().map(|a| &a[..]),
        );
        let p = self.loops[k].plant_mut();
        let u = L::thrusts(&command);
        let step = p.actuators(u);
        st.set_command(k, u, &step.thrust_applied, step.in_band);
        self.tau_applied.gather_lane(k, &step.tau_applied);
        self.steps[k] = step;
        self.x.gather_lane(k, p.state());
        // The plant's disturbance adds its bias to the random process: drawn per episode.
        Ok(Source::Drawn)
    }

    fn command<S: Simd>(&mut self, _simd: S, _st: &mut StepLanes, _live: &[bool; LANES]) -> [bool; LANES] {
        [false; LANES]
    }

    fn draw(&mut self, k: usize, dist: &mut Channels) {
        set_lane(dist, k, &self.loops[k].plant_mut().sample_disturbance());
    }

    fn time(&mut self, k: usize) -> f64 {
        self.loops[k].plant_mut().time()
    }

    #[inline(always)]
    fn integrate<S: Simd>(
        &mut self,
        simd: S,
        _st: &StepLanes,
        dist: &Channels,
        _live: &[bool; LANES],
    ) -> [bool; LANES] {
        // M v' + k + h + d = tau: d enters with a minus sign (B.1).
        let mut force = [F64x::splat(0.0); 4];
        for ch in 0..V::<S>::CHUNKS {
            for i in 0..4 {
                (V::load(simd, &self.tau_applied[i], ch) - V::load(simd, &dist[i], ch)).store(&mut force[i], ch);
            }
        }
        self.next = rk4_lanes(simd, &self.x, &force, self.c);
        self.c.diverged(&self.next)
    }

    #[inline(always)]
    fn commit<S: Simd>(&mut self, simd: S, chunk: usize, ok: V<S>, _st: &StepLanes) {
        for i in 0..8 {
            let v = V::load(simd, &self.next[i], chunk);
            pick(simd, chunk, ok, &mut self.x[i], v);
        }
    }

    fn completed(&mut self, k: usize) {
        self.loops[k].plant_mut().count_step();
    }

    fn record(&mut self, k: usize, st: &StepLanes) -> L::Record {
        let (command, applied) = (lane_of(&st.last_command, k), lane_of(&st.last_applied, k));
        self.loops[k].set_baselines(command, applied);
        let step = PlantStep {
            disturbance: lane_of(&st.last_dist, k),
            in_band: st.last_band.0[k] as u32,
            ..self.steps[k]
        };
        let cmd = self.commands[k].unwrap_or_default();
        L::record_of(&cmd, &step, st.last_command_change.0[k], st.last_applied_change.0[k])
    }

    fn scatter(&mut self, k: usize, _st: &StepLanes, _carrier: Option<((f64, f64), u64)>) {
        let mut state = RovState::default();
        self.x.scatter_lane(k, &mut state);
        self.loops[k].plant_mut().set_stepped_state(state);
    }
}
