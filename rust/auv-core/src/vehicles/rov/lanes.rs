//! The ROV physics of up to [`LANES`] episodes at once (structure of arrays): a whole
//! agent step in lanes ([`AgentLanes`]), the one env's generic RK4 step of
//! [`RovField`] on registers of lanes (the yaw's `sin_cos` is libm's, lane by lane),
//! so every lane is bit for bit the plant stepped alone. Without a controller the
//! command is the same at every physics step, so each env's thrusters, dead zones and
//! allocation act once per agent step. With a base, the Paper B bases of the group
//! update together in lanes ([`RovLanes`]) where due, and each env's command,
//! thrusters and allocation are the scalar code's, at every physics step; the
//! disturbance is drawn per env. A group that mixes bases of different shapes (only a
//! hand-edited state makes one) steps env by env.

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
use crate::sim::lane_group::LaneGroup;
use crate::sim::real::{LaneStore, RegStore};
use crate::sim::simd::{F64x, Kernel, LANES, V};
use crate::sim::tally;
use crate::sim::{Diverged, StepRecord, SubstepTally};

/// An ROV closed loop as the lane driver runs it: one physics step is `begin` (the
/// command), the plant's `actuate`, the RK4 step, then `end_into` (the record). With a
/// Paper B base, `begin` is split so that the bases update in lanes: `base_target`,
/// then (the lane update) `hold_terms`, then `held_command`.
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
    /// `hold_terms`, `held_command` and `saturation_seen` too: the defaults are those
    /// of a loop without a base.
    fn base(&self) -> Option<&RovController> {
        None
    }
    /// The same, to return the states the lane driver advanced.
    fn base_mut(&mut self) -> Option<&mut RovController> {
        None
    }
    /// `begin` up to the base's update: the target when an update is due at this
    /// physics step (what the residual sets in the base, it set once per agent step).
    fn base_target(&mut self) -> Option<RovRefPoint> {
        None
    }
    /// Holds the base's terms of this physics step's update.
    fn hold_terms(&mut self, _terms: RovControlTerms) {}
    /// `begin` after the base's update: the command from the held terms.
    fn held_command(&mut self, residual: &Self::Residual) -> Result<Self::Command, Diverged> {
        self.begin(residual)
    }
    /// What `end_into` tells the base of a completed step under `command` (the
    /// saturation flags its anti-windup reads at the next update).
    fn saturation_seen(&mut self, _command: &Self::Command) {}

    /// The scalar physics step: `begin`, the plant's step, `end_into`.
    fn substep_into(
        &mut self,
        residual: &Self::Residual,
        tally: &mut SubstepTally<Self::Record>,
    ) -> Result<(), Diverged> {
        let command = self.begin(residual)?;
        let step = self.plant_mut().substep(Self::thrusts(&command))?;
        self.end_into(&command, &step, tally);
        Ok(())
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
    let mut lagging = 0;
    for l in loops[..n].iter_mut() {
        lagging += usize::from(l.plant_mut().lags());
    }
    if lagging != 0 && lagging != n {
        // Plants with and without a thruster lag (only a hand-edited state mixes them).
        return each_alone(&mut loops[..n], residuals, substeps, tallies);
    }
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
    let mut group: Option<RovLanes>;
    let commands = if constant[..n].iter().all(Option::is_some) {
        Commands::Constant(constant.map(|c| c.unwrap_or(Err(Diverged))))
    } else {
        let mut bases = [None; LANES];
        for (slot, l) in bases.iter_mut().zip(loops[..n].iter()) {
            *slot = l.base();
        }
        group = RovLanes::gather(&bases);
        match group.as_mut() {
            Some(group) if (0..n).all(|k| group.is_member(k)) => Commands::Base {
                group,
                residuals: &residuals[..n],
            },
            // Bases of different shapes: env by env, as the scalar path.
            _ => return each_alone(&mut loops[..n], residuals, substeps, tallies),
        }
    };
    kernel.run(AgentLanes {
        plant: RovAgentLanes::new(&mut loops[..n], commands, &coefficients),
        substeps,
        tallies: &mut tallies[..n],
    });
}

/// `substeps` physics steps of each loop alone, as the scalar path.
fn each_alone<L: RovLoop>(
    loops: &mut [&mut L],
    residuals: &[L::Residual],
    substeps: usize,
    tallies: &mut [SubstepTally<L::Record>],
) {
    tally::each_alone(loops, residuals, substeps, tallies, |lp, r, t| lp.substep_into(r, t));
}

/// Each lane's model coefficients, physics step and divergence limit.
type Coefficients = PlantCoefficients<RovCoefficients<F64x>>;

/// The generic [`rk4`] of [`RovField`] (the scalar plant's own code) of every lane
/// under `force`, register by register.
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

/// Where the lanes' commands come from (built once per agent step on the stack:
/// boxing the larger variant would cost an allocation per step).
#[allow(clippy::large_enum_variant)]
enum Commands<'a, L: RovLoop> {
    /// The same command at every physics step (no controller); `Err` for a
    /// non-finite one, which ends the episode as diverged before its first step.
    Constant([Result<L::Command, Diverged>; LANES]),
    /// Every loop's Paper B base, all of them members of `group`, and each residual.
    Base {
        group: &'a mut RovLanes,
        residuals: &'a [L::Residual],
    },
}

/// The ROV lanes of one agent step of up to [`LANES`] loops.
struct RovAgentLanes<'a, 'b, L: RovLoop> {
    loops: &'a mut [&'b mut L],
    commands: Commands<'a, L>,
    inputs: RovInputs,
    /// Each lane's command at this physics step, what its thrusters apply
    /// ([`RovPlant::actuators`]), and the same of
    /// its last completed step (under a base, where the command changes).
    now: [(L::Command, PlantStep); LANES],
    last: [(L::Command, PlantStep); LANES],
    tau_applied: [F64x; 4],
    c: &'a Coefficients,
    x: [F64x; 8],
    /// The RK4 step's result, until the lanes that did not diverge take it.
    next: [F64x; 8],
    /// Whether the thrusters lag: then what they apply changes at every physics step
    /// even under a constant command.
    lags: bool,
}

impl<'a, 'b, L: RovLoop> RovAgentLanes<'a, 'b, L> {
    fn new(loops: &'a mut [&'b mut L], commands: Commands<'a, L>, c: &'a Coefficients) -> Self {
        let zero = F64x::splat(0.0);
        let lags = loops.first_mut().is_some_and(|l| l.plant_mut().lags());
        Self {
            loops,
            commands,
            inputs: RovInputs::default(),
            now: [(L::Command::default(), PlantStep::default()); LANES],
            last: [(L::Command::default(), PlantStep::default()); LANES],
            tau_applied: [zero; 4],
            c,
            x: [zero; 8],
            next: [zero; 8],
            lags,
        }
    }

    /// Whether each step's command and thrust must be kept for the record (they change
    /// from step to step).
    fn varies(&self) -> bool {
        self.lags || matches!(self.commands, Commands::Base { .. })
    }

    /// Lane `k` commands `command`: what its thrusters apply, into `st`.
    fn actuate(&mut self, k: usize, command: L::Command, st: &mut StepLanes) {
        let u = L::thrusts(&command);
        let step = self.loops[k].plant_mut().actuators(u);
        st.set_command(k, u, &step.thrust_applied, step.in_band);
        self.tau_applied.gather_lane(k, &step.tau_applied);
        self.now[k] = (command, step);
    }
}

impl<L: RovLoop> PlantLanes for RovAgentLanes<'_, '_, L> {
    type Record = L::Record;
    const COMMAND: usize = THRUSTERS;
    const APPLIED: usize = THRUSTERS;
    const DISTURBANCE: usize = 4;
    const CHANGE_CHANNELS: &'static [usize] = &[0, 1, 2, 3, 4, 5, 6, 7];

    fn loops(&self) -> usize {
        match &self.commands {
            Commands::Base { residuals, .. } => self.loops.len().min(residuals.len()),
            Commands::Constant(_) => self.loops.len(),
        }
    }

    fn gather(&mut self, k: usize, st: &mut StepLanes, _sinus: &mut SinusoidLanes) -> Result<Source, Diverged> {
        if let Commands::Constant(cmds) = &self.commands {
            let command = cmds[k]?;
            // With a lag the thrusters act at every physics step (`command`).
            if !self.lags {
                self.actuate(k, command, st);
            }
        }
        let (last_command, last_applied) = self.loops[k].baselines();
        st.set_baselines(
            k,
            last_command.as_ref().map(|c| &c[..]),
            last_applied.as_ref().map(|a| &a[..]),
        );
        self.x.gather_lane(k, self.loops[k].plant_mut().state());
        // The plant's disturbance adds its bias to the random process: drawn per episode.
        Ok(Source::Drawn)
    }

    #[inline(always)]
    fn command<S: Simd>(&mut self, simd: S, st: &mut StepLanes, live: &[bool; LANES]) -> [bool; LANES] {
        let mut bad = [false; LANES];
        let residuals: &[L::Residual] = match &self.commands {
            Commands::Base { residuals, .. } => residuals,
            Commands::Constant(cmds) => {
                if self.lags {
                    let cmds = *cmds;
                    for k in 0..self.loops.len().min(LANES) {
                        if let (true, Ok(c)) = (live[k], cmds[k]) {
                            self.actuate(k, c, st);
                        }
                    }
                }
                return bad;
            }
        };
        let n = residuals.len().min(self.loops.len()).min(LANES);
        // The bases' update where due (each loop reads the state at the update, which
        // the lanes hold), then each env's command and thrusters.
        self.inputs.due_mut().clear();
        for k in 0..n {
            if !live[k] {
                continue;
            }
            if let Some(target) = self.loops[k].base_target() {
                let mut state = RovState::default();
                self.x.scatter_lane(k, &mut state);
                self.loops[k].plant_mut().set_stepped_state(state);
                if let Some(b) = self.loops[k].base() {
                    self.inputs.set(k, b, &state, &target);
                }
            }
        }
        if let (true, Commands::Base { group, .. }) = (self.inputs.due().any(), &mut self.commands) {
            let terms = group.update_in(simd, &self.inputs);
            for k in 0..n {
                if self.inputs.due().is_due(k) {
                    let mut t = RovControlTerms::default();
                    terms.scatter_lane(k, &mut t);
                    self.loops[k].hold_terms(t);
                }
            }
        }
        for k in 0..n {
            if !live[k] {
                continue;
            }
            match self.loops[k].held_command(&residuals[k]) {
                Ok(command) => self.actuate(k, command, st),
                Err(Diverged) => bad[k] = true,
            }
        }
        bad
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
        if matches!(self.commands, Commands::Base { .. }) {
            self.loops[k].saturation_seen(&self.now[k].0);
        }
        if self.varies() {
            self.last[k] = self.now[k];
        }
    }

    fn record(&mut self, k: usize, st: &StepLanes) -> L::Record {
        let (command, applied) = (lane_of(&st.last_command, k), lane_of(&st.last_applied, k));
        self.loops[k].set_baselines(command, applied);
        let (cmd, step) = if self.varies() { self.last[k] } else { self.now[k] };
        let step = PlantStep {
            disturbance: lane_of(&st.last_dist, k),
            in_band: st.last_band.0[k] as u32,
            ..step
        };
        L::record_of(&cmd, &step, st.last_command_change.0[k], st.last_applied_change.0[k])
    }

    fn scatter(&mut self, k: usize, _carrier: Option<((f64, f64), u64)>) {
        let mut state = RovState::default();
        self.x.scatter_lane(k, &mut state);
        let lp = &mut self.loops[k];
        lp.plant_mut().set_stepped_state(state);
        if let (Commands::Base { group, .. }, Some(b)) = (&self.commands, lp.base_mut()) {
            group.write_back(k, b);
        }
    }
}
