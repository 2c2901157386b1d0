//! The REMUS in a whole agent step in lanes ([`AgentLanes`] runs the loop, the
//! disturbance and the records): the state and the carried trig in lanes, the RK4
//! step of `rk4.rs`, and a command that is either the same at every physics step (no
//! controller) or the Paper A base's, updated in lanes when due, plus the residual's
//! force, through the saturation and the dead zone in lanes (`processes::actuators`,
//! generic). Masks are lanes of 1.0 (set) and 0.0.

// Lane and channel indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use pulp::Simd;

use super::super::control::lanes::{LaneInputs, LaneTerms, PaperALanes};
use super::super::control::ControlTerms;
use super::super::plant::TRIG_REANCHOR_STEPS;
use super::rk4::{rk4_lanes, Coefficients};
use super::RemusLoop;
use crate::processes::actuator_dynamics::lag_step;
use crate::processes::actuators::{dead_zone, in_band, saturate, saturated};
use crate::processes::disturbance::DisturbanceKind;
use crate::sim::agent_lanes::{lane_of, pick, set_lane, Channels, PlantLanes, SinusoidLanes, Source, StepLanes};
use crate::sim::lane_group::LaneGroup;
use crate::sim::real::{LaneStore, RegStore};
use crate::sim::simd::{F64x, LANES, V};
use crate::sim::{CommandRecord, Diverged};

/// Where the lanes' commands come from (built once per agent step on the stack:
/// boxing the larger variant would cost an allocation per step).
#[allow(clippy::large_enum_variant)]
pub(super) enum Commands<'a, R> {
    /// The same command at every physics step (no controller); `Err` for a
    /// non-finite one, which ends the episode as diverged before its first step.
    Constant([Result<[f64; 3], Diverged>; LANES]),
    /// Every loop's Paper A base, all of them members of `base`, plus each
    /// residual's force.
    Base {
        base: &'a mut PaperALanes,
        residuals: &'a [R],
    },
}

/// The REMUS lanes of one agent step of up to [`LANES`] loops.
pub(super) struct RemusLanes<'a, 'b, L: RemusLoop> {
    loops: &'a mut [&'b mut L],
    commands: Commands<'a, L::Residual>,
    c: &'a Coefficients,
    x: [F64x; 6],
    /// The carried pitch trig (sin, cos of the state's pitch).
    trig: (F64x, F64x),
    /// The RK4 step's result, until the lanes that did not diverge take it.
    next: ([F64x; 6], (F64x, F64x)),
    /// Symmetric limits (infinite when disabled) and the dead zone.
    limit: [F64x; 3],
    b_minus: [F64x; 3],
    b_plus: [F64x; 3],
    /// With a base: the held terms, the residuals' forces, the anti-windup mask, the
    /// channels at their limit at the last completed step (mask per channel), the
    /// update's inputs, and which lanes' held terms changed.
    held: LaneTerms,
    force: [F64x; 3],
    anti_windup: F64x,
    saturated: [F64x; 3],
    inputs: LaneInputs,
    updated: [bool; LANES],
    /// The actuators' lag, when the plants have one: then what they apply changes at
    /// every physics step even under a constant command.
    lag: Option<LagLanes>,
}

/// Each lane's actuator lag ([`ActuatorLag`](crate::processes::actuator_dynamics::ActuatorLag)).
#[derive(Default)]
struct LagLanes {
    gain: [F64x; 3],
    max_step: [F64x; 3],
    output: [F64x; 3],
}

impl<'a, 'b, L: RemusLoop> RemusLanes<'a, 'b, L> {
    /// The lanes of `loops`, whose plants all have an actuator lag or none do.
    pub(super) fn new(loops: &'a mut [&'b mut L], commands: Commands<'a, L::Residual>, c: &'a Coefficients) -> Self {
        let (zero, one) = (F64x::splat(0.0), F64x::splat(1.0));
        let lag = loops
            .first_mut()
            .is_some_and(|l| l.plant_mut().lag.is_some())
            .then(LagLanes::default);
        Self {
            loops,
            commands,
            c,
            x: [zero; 6],
            trig: (zero, one),
            next: ([zero; 6], (zero, one)),
            limit: [F64x::splat(f64::INFINITY); 3],
            b_minus: [zero; 3],
            b_plus: [zero; 3],
            held: LaneTerms::default(),
            force: [zero; 3],
            anti_windup: zero,
            saturated: [zero; 3],
            inputs: LaneInputs::default(),
            updated: [false; LANES],
            lag,
        }
    }
}

impl<L: RemusLoop> PlantLanes for RemusLanes<'_, '_, L> {
    type Record = CommandRecord<3>;
    const COMMAND: usize = 3;
    const APPLIED: usize = 3;
    const DISTURBANCE: usize = 3;
    const CHANGE_CHANNELS: &'static [usize] = L::CHANGE_CHANNELS;

    fn loops(&self) -> usize {
        match &self.commands {
            Commands::Base { residuals, .. } => self.loops.len().min(residuals.len()),
            Commands::Constant(_) => self.loops.len(),
        }
    }

    fn gather(&mut self, k: usize, st: &mut StepLanes, sinus: &mut SinusoidLanes) -> Result<Source, Diverged> {
        match &self.commands {
            Commands::Constant(cmds) => {
                let cmd = cmds[k]?;
                let p = self.loops[k].plant_mut();
                let band = L::BAND_CHANNELS
                    .iter()
                    .filter(|&&i| p.dead_zone().in_band(&cmd, i))
                    .count() as u32;
                // With a lag, what is applied follows at every physics step (`command`).
                st.set_command(k, &cmd, &p.applied(&cmd), band);
            }
            Commands::Base { residuals, .. } => {
                let lp = &mut self.loops[k];
                self.held.gather_lane(k, &lp.held_terms());
                self.force.gather_lane(k, &lp.residual_force(&residuals[k]));
                if let Some(b) = lp.base() {
                    self.anti_windup.0[k] = if b.anti_windup() { 1.0 } else { 0.0 };
                    let s = b.saturated();
                    for i in 0..3 {
                        self.saturated[i].0[k] = if s[i] { 1.0 } else { 0.0 };
                    }
                }
            }
        }
        let (last_command, last_applied) = self.loops[k].baselines();
        st.set_baselines(
            k,
            last_command.as_ref().map(|c| &c[..]),
            last_applied.as_ref().map(|a| &a[..]),
        );
        let p = self.loops[k].plant_mut();
        self.x.gather_lane(k, &p.state);
        (self.trig.0 .0[k], self.trig.1 .0[k]) = p.pitch_trig;
        if let (Some(lanes), Some(l)) = (self.lag.as_mut(), p.lag.as_ref()) {
            lanes.gain.gather_lane(k, &l.gain);
            lanes.max_step.gather_lane(k, &l.max_step);
            lanes.output.gather_lane(k, &l.output);
        }
        let limits = p.saturation().limits();
        for i in 0..3 {
            if let Some(l) = limits {
                self.limit[i].0[k] = l[i];
            }
            self.b_minus[i].0[k] = p.dead_zone().b_minus[i];
            self.b_plus[i].0[k] = p.dead_zone().b_plus[i];
        }
        Ok(match p.disturbance.sinusoid() {
            Some(d) => {
                sinus.set(k, &d);
                Source::Sinusoid
            }
            None if p.disturbance.kind() != DisturbanceKind::None => Source::Drawn,
            None => Source::Quiet,
        })
    }

    #[inline(always)]
    fn command<S: Simd>(&mut self, simd: S, st: &mut StepLanes, live: &[bool; LANES]) -> [bool; LANES] {
        let mut bad = [false; LANES];
        // Only the lag needs the live lanes (it advances in those alone).
        let mut live_mask = F64x::splat(0.0);
        if self.lag.is_some() {
            for k in 0..LANES {
                live_mask.0[k] = if live[k] { 1.0 } else { 0.0 };
            }
        }
        let Commands::Base { base, residuals } = &mut self.commands else {
            if self.lag.is_some() {
                for ch in 0..V::<S>::CHUNKS {
                    self.actuate(simd, ch, st, &live_mask);
                }
            }
            return bad;
        };
        // The bases' update where due, then the command through the actuators.
        let n = residuals.len().min(self.loops.len()).min(LANES);
        self.inputs.due_mut().clear();
        for k in 0..n {
            if !live[k] {
                continue;
            }
            if let Some(target) = self.loops[k].base_target(&residuals[k]) {
                if let Some(b) = self.loops[k].base() {
                    self.inputs.set_due(k, b, &target);
                }
            }
        }
        if self.inputs.due().any() {
            // The base's anti-windup reads the saturation flags of the last step.
            let mut frozen = [F64x::splat(0.0); 3];
            for ch in 0..V::<S>::CHUNKS {
                let aw = V::load(simd, &self.anti_windup, ch);
                for i in 0..3 {
                    (aw * V::load(simd, &self.saturated[i], ch)).store(&mut frozen[i], ch);
                }
            }
            self.inputs.set_lanes(&self.x, &frozen);
            let terms = base.update_in(simd, &self.inputs);
            for ch in 0..V::<S>::CHUNKS {
                self.held
                    .take_where(&terms, V::load(simd, self.inputs.due().mask(), ch), ch);
            }
            for k in 0..n {
                self.updated[k] |= self.inputs.due().is_due(k);
            }
        }
        for ch in 0..V::<S>::CHUNKS {
            self.actuate(simd, ch, st, &live_mask);
        }
        for k in 0..n {
            // A non-finite command ends the episode as diverged (`held_command`).
            bad[k] = (0..3).any(|i| !st.command[i].0[k].is_finite());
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
    fn integrate<S: Simd>(&mut self, simd: S, st: &StepLanes, dist: &Channels, live: &[bool; LANES]) -> [bool; LANES] {
        let (mut s0, mut c0) = self.trig;
        for k in 0..self.loops.len().min(LANES) {
            if live[k] && self.loops[k].plant_mut().steps.is_multiple_of(TRIG_REANCHOR_STEPS) {
                (s0.0[k], c0.0[k]) = self.x[2].0[k].sin_cos();
            }
        }
        let mut total = [F64x::splat(0.0); 3];
        for chunk in 0..V::<S>::CHUNKS {
            for i in 0..3 {
                (V::load(simd, &st.applied[i], chunk) + V::load(simd, &dist[i], chunk)).store(&mut total[i], chunk);
            }
        }
        self.next = rk4_lanes(simd, &self.x, &total, s0, c0, self.c);
        self.c.diverged(&self.next.0)
    }

    #[inline(always)]
    fn commit<S: Simd>(&mut self, simd: S, chunk: usize, ok: V<S>, st: &StepLanes) {
        for i in 0..6 {
            let v = V::load(simd, &self.next.0[i], chunk);
            pick(simd, chunk, ok, &mut self.x[i], v);
        }
        let (sin, cos) = (
            V::load(simd, &self.next.1 .0, chunk),
            V::load(simd, &self.next.1 .1, chunk),
        );
        pick(simd, chunk, ok, &mut self.trig.0, sin);
        pick(simd, chunk, ok, &mut self.trig.1, cos);
        if matches!(self.commands, Commands::Base { .. }) {
            for i in 0..3 {
                // `Saturation::saturated` (never without limits: the limit is infinite).
                let command = V::load(simd, &st.command[i], chunk);
                let flag = saturated(command, V::load(simd, &self.limit[i], chunk));
                pick(simd, chunk, ok, &mut self.saturated[i], flag);
            }
        }
    }

    fn completed(&mut self, k: usize) {
        self.loops[k].plant_mut().steps += 1;
    }

    fn record(&mut self, k: usize, st: &StepLanes) -> CommandRecord<3> {
        let (command, applied) = (lane_of(&st.last_command, k), lane_of(&st.last_applied, k));
        self.loops[k].set_baselines(command, applied);
        CommandRecord {
            command,
            tau_applied: applied,
            disturbance: lane_of(&st.last_dist, k),
            command_change: st.last_command_change.0[k],
            applied_change: st.last_applied_change.0[k],
            channels_in_band: st.last_band.0[k] as u32,
        }
    }

    fn scatter(&mut self, k: usize, carrier: Option<((f64, f64), u64)>) {
        let lp = &mut self.loops[k];
        let p = lp.plant_mut();
        self.x.scatter_lane(k, &mut p.state);
        p.pitch_trig = (self.trig.0 .0[k], self.trig.1 .0[k]);
        if let Some((carrier, samples)) = carrier {
            p.disturbance.set_sinusoid_carrier(carrier, samples);
        }
        if let (Some(lanes), Some(l)) = (self.lag.as_ref(), p.lag.as_mut()) {
            lanes.output.scatter_lane(k, &mut l.output);
        }
        if let Commands::Base { base, .. } = &self.commands {
            if self.updated[k] {
                let mut terms = ControlTerms::default();
                self.held.scatter_lane(k, &mut terms);
                lp.hold_terms(terms);
            }
            if let Some(b) = lp.base_mut() {
                base.write_back(k, b);
                let mut s = [false; 3];
                for i in 0..3 {
                    s[i] = self.saturated[i].0[k] != 0.0;
                }
                b.set_saturated(s);
            }
        }
    }
}

impl<L: RemusLoop> RemusLanes<'_, '_, L> {
    /// The command of register `chunk` (held base terms plus the residual force, or
    /// the constant command), the lag's output where there is one (`ActuatorLag::step`,
    /// advanced in the live lanes whose command is finite, as the scalar path does
    /// only for those), what the actuators apply (`Saturation::apply`, then
    /// `DeadZone::apply`) and the command's channels in the dead band (`DeadZone::in_band`).
    #[inline(always)]
    fn actuate<S: Simd>(&mut self, simd: S, chunk: usize, st: &mut StepLanes, live: &F64x) {
        let zero = V::splat(simd, 0.0);
        let base = matches!(self.commands, Commands::Base { .. });
        let mut command = [zero; 3];
        for i in 0..3 {
            command[i] = if base {
                V::load(simd, &self.held.total[i], chunk) + V::load(simd, &self.force[i], chunk)
            } else {
                V::load(simd, &st.command[i], chunk)
            };
        }
        let input = match self.lag.as_mut() {
            Some(lag) => lag.advance(simd, chunk, &command, live),
            None => command,
        };
        let mut band = zero;
        for i in 0..3 {
            let t = saturate(input[i], V::load(simd, &self.limit[i], chunk));
            let (bm, bp) = (
                V::load(simd, &self.b_minus[i], chunk),
                V::load(simd, &self.b_plus[i], chunk),
            );
            let applied = dead_zone(t, bm, bp);
            if L::BAND_CHANNELS.contains(&i) {
                band = band + in_band(command[i], bm, bp);
            }
            command[i].store(&mut st.command[i], chunk);
            applied.store(&mut st.applied[i], chunk);
        }
        band.store(&mut st.band, chunk);
    }
}

impl LagLanes {
    /// The lag's output of register `chunk` after this physics step under `command`,
    /// advanced in the `live` lanes whose command is finite in every channel (the
    /// scalar path steps the lag only for those).
    #[inline(always)]
    fn advance<S: Simd>(&mut self, simd: S, chunk: usize, command: &[V<S>; 3], live: &F64x) -> [V<S>; 3] {
        let (zero, one, inf) = (V::splat(simd, 0.0), V::splat(simd, 1.0), V::splat(simd, f64::INFINITY));
        let mut advance = V::load(simd, live, chunk);
        for c in command {
            // |x| < inf: finite (NaN compares false).
            advance = advance * c.abs().lt(inf).select(one, zero);
        }
        let mut out = [zero; 3];
        for i in 0..3 {
            let y = V::load(simd, &self.output[i], chunk);
            let (gain, max_step) = (
                V::load(simd, &self.gain[i], chunk),
                V::load(simd, &self.max_step[i], chunk),
            );
            out[i] = advance.select_zero(y, lag_step(y, command[i], gain, max_step));
            out[i].store(&mut self.output[i], chunk);
        }
        out
    }
}
