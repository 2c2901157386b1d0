//! A whole agent step in lanes: the state, the carried trig, a sinusoidal
//! disturbance and the step statistics stay in lanes across the physics steps and
//! are written back at the end (a random disturbance is drawn by each episode's own
//! process at every physics step). The
//! command is either the same at every physics step (no controller) or the Paper A
//! base's, updated in lanes when due, plus the residual's force, through the
//! saturation and the dead zone in lanes (`processes::actuators`, generic). Masks are
//! lanes of 1.0 (set) and 0.0.

// Lane and channel indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use pulp::Simd;

use super::super::control::lanes::{LaneInputs, LaneTerms, PaperALanes};
use super::super::control::ControlTerms;
use super::super::plant::TRIG_REANCHOR_STEPS;
use super::rk4::{diverged, rk4_lanes, Coefficients};
use super::RemusLoop;
use crate::processes::actuators::{dead_zone, in_band, saturate, saturated};
use crate::processes::disturbance::{advance_carrier, sinusoid, DisturbanceKind};
use crate::sim::lane_group::LaneGroup;
use crate::sim::real::{LaneStore, RegStore};
use crate::sim::simd::{F64x, LaneOp, LANES, V};
use crate::sim::{CommandRecord, Diverged, SubstepTally};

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

/// One agent step of up to [`LANES`] loops.
pub(super) struct AgentStep<'a, 'b, L: RemusLoop> {
    pub(super) loops: &'a mut [&'b mut L],
    pub(super) commands: Commands<'a, L::Residual>,
    pub(super) substeps: usize,
    pub(super) tallies: &'a mut [SubstepTally<CommandRecord<3>>],
    pub(super) c: &'a Coefficients,
}

/// The lanes' sinusoid parameters (`Disturbance::sample`'s sinusoid branch).
struct SinusoidLanes {
    amplitude: [F64x; 3],
    phase_sin: [F64x; 3],
    phase_cos: [F64x; 3],
    step_sin: F64x,
    step_cos: F64x,
    frequency: [f64; LANES],
}

/// The actuators of each lane: symmetric limits (infinite when disabled) and the dead zone.
struct ActuatorLanes {
    limit: [F64x; 3],
    b_minus: [F64x; 3],
    b_plus: [F64x; 3],
}

/// What the agent step keeps per lane across the physics steps.
struct LaneState {
    x: [F64x; 6],
    sin0: F64x,
    cos0: F64x,
    /// This physics step's command, what the actuators apply, and its channels in
    /// the dead band (a count).
    command: [F64x; 3],
    applied: [F64x; 3],
    band: F64x,
    /// The record's baselines (the last completed step's command and applied
    /// force), and whether there are any (mask).
    last_command: [F64x; 3],
    last_applied: [F64x; 3],
    has_last: F64x,
    /// Step statistics and the rest of the last completed step's record.
    dist_sum: [F64x; 3],
    tv: F64x,
    applied_tv: F64x,
    band_sum: F64x,
    last_dist: [F64x; 3],
    last_cc: F64x,
    last_ac: F64x,
    last_band: F64x,
    /// Channels at their limit at the last completed step (mask per channel).
    saturated: [F64x; 3],
    /// The sinusoid's carrier (sin, cos of w t at the next sample).
    carrier: (F64x, F64x),
}

impl<L: RemusLoop> LaneOp for AgentStep<'_, '_, L> {
    type Output = ();

    #[inline(always)]
    fn run<S: Simd>(self, simd: S) {
        let AgentStep {
            loops,
            mut commands,
            substeps,
            tallies,
            c,
        } = self;
        let mut n = loops.len().min(tallies.len()).min(LANES);
        if let Commands::Base { residuals, .. } = &commands {
            n = n.min(residuals.len());
        }
        let zero = F64x::splat(0.0);
        let one = F64x::splat(1.0);
        let mut st = LaneState {
            x: [zero; 6],
            sin0: zero,
            cos0: one,
            command: [zero; 3],
            applied: [zero; 3],
            band: zero,
            last_command: [zero; 3],
            last_applied: [zero; 3],
            has_last: zero,
            dist_sum: [zero; 3],
            tv: zero,
            applied_tv: zero,
            band_sum: zero,
            last_dist: [zero; 3],
            last_cc: zero,
            last_ac: zero,
            last_band: zero,
            saturated: [zero; 3],
            carrier: (zero, one),
        };
        let mut sinus = SinusoidLanes {
            amplitude: [zero; 3],
            phase_sin: [zero; 3],
            phase_cos: [zero; 3],
            step_sin: zero,
            step_cos: one,
            frequency: [0.0; LANES],
        };
        let mut act = ActuatorLanes {
            limit: [F64x::splat(f64::INFINITY); 3],
            b_minus: [zero; 3],
            b_plus: [zero; 3],
        };
        // With a base: the held terms, the residuals' forces, the anti-windup mask,
        // and which lanes' held terms changed.
        let mut held = LaneTerms::default();
        let mut force = [zero; 3];
        let mut anti_windup = zero;
        let mut updated = [false; LANES];
        // Lanes whose disturbance each episode's process draws (uniform, Gauss-Markov)
        // and a mask of them; lanes with a sinusoid.
        let mut drawn = [false; LANES];
        let mut drawn_mask = zero;
        let mut sinusoid = [false; LANES];
        let mut live = [false; LANES];
        let mut started = [false; LANES];
        let mut samples = [0u64; LANES];
        for k in 0..n {
            if let Commands::Constant(cmds) = &commands {
                let Ok(cmd) = cmds[k] else {
                    tallies[k].diverged = true;
                    continue;
                };
                let p = loops[k].plant_mut();
                let app = p.applied(&cmd);
                for i in 0..3 {
                    (st.command[i].0[k], st.applied[i].0[k]) = (cmd[i], app[i]);
                }
                st.band.0[k] = L::BAND_CHANNELS
                    .iter()
                    .filter(|&&i| p.dead_zone().in_band(&cmd, i))
                    .count() as f64;
            }
            if let Commands::Base { residuals, .. } = &commands {
                held.gather_lane(k, &loops[k].held_terms());
                let f = loops[k].residual_force(&residuals[k]);
                if let Some(b) = loops[k].base() {
                    anti_windup.0[k] = if b.anti_windup() { 1.0 } else { 0.0 };
                    let s = b.saturated();
                    for i in 0..3 {
                        st.saturated[i].0[k] = if s[i] { 1.0 } else { 0.0 };
                    }
                }
                for i in 0..3 {
                    force[i].0[k] = f[i];
                }
            }
            let (last_command, last_applied) = loops[k].baselines();
            let p = loops[k].plant_mut();
            for i in 0..6 {
                st.x[i].0[k] = p.state[i];
            }
            (st.sin0.0[k], st.cos0.0[k]) = p.pitch_trig;
            let limits = p.saturation().limits();
            for i in 0..3 {
                if let Some(l) = limits {
                    act.limit[i].0[k] = l[i];
                }
                act.b_minus[i].0[k] = p.dead_zone().b_minus[i];
                act.b_plus[i].0[k] = p.dead_zone().b_plus[i];
            }
            if let (Some(lc), Some(la)) = (last_command, last_applied) {
                st.has_last.0[k] = 1.0;
                for i in 0..3 {
                    (st.last_command[i].0[k], st.last_applied[i].0[k]) = (lc[i], la[i]);
                }
            }
            match p.disturbance.sinusoid() {
                Some(d) => {
                    for i in 0..3 {
                        sinus.amplitude[i].0[k] = d.amplitude[i];
                        (sinus.phase_sin[i].0[k], sinus.phase_cos[i].0[k]) = d.phase_trig[i];
                    }
                    (sinus.step_sin.0[k], sinus.step_cos.0[k]) = d.step_trig;
                    (st.carrier.0 .0[k], st.carrier.1 .0[k]) = d.carrier;
                    sinus.frequency[k] = d.frequency;
                    samples[k] = d.samples;
                    sinusoid[k] = true;
                }
                None => {
                    drawn[k] = p.disturbance.kind() != DisturbanceKind::None;
                    drawn_mask.0[k] = if drawn[k] { 1.0 } else { 0.0 };
                }
            }
            live[k] = true;
            started[k] = true;
        }
        // The base's anti-windup reads the saturation flags of the last step.
        let base = matches!(commands, Commands::Base { .. });
        let mut inputs = LaneInputs::default();
        let mut done = [0u32; LANES];
        for _ in 0..substeps {
            if !live.contains(&true) {
                break;
            }
            if let Commands::Base { base, residuals } = &mut commands {
                // The bases' update where due, then the command through the actuators.
                inputs.due_mut().clear();
                for k in 0..n {
                    if !live[k] {
                        continue;
                    }
                    if let Some(target) = loops[k].base_target(&residuals[k]) {
                        if let Some(b) = loops[k].base() {
                            inputs.set_due(k, b, &target);
                        }
                    }
                }
                if inputs.due().any() {
                    let mut frozen = [zero; 3];
                    for ch in 0..V::<S>::CHUNKS {
                        let aw = V::load(simd, &anti_windup, ch);
                        for i in 0..3 {
                            (aw * V::load(simd, &st.saturated[i], ch)).store(&mut frozen[i], ch);
                        }
                    }
                    inputs.set_lanes(&st.x, &frozen);
                    let terms = base.update_in(simd, &inputs);
                    for ch in 0..V::<S>::CHUNKS {
                        held.take_where(&terms, V::load(simd, inputs.due().mask(), ch), ch);
                    }
                    for k in 0..n {
                        updated[k] |= inputs.due().is_due(k);
                    }
                }
                for ch in 0..V::<S>::CHUNKS {
                    actuate(simd, ch, &mut st, &act, &held.total, &force, L::BAND_CHANNELS);
                }
                for k in 0..n {
                    // A non-finite command ends the episode as diverged (`held_command`).
                    if live[k] && (0..3).any(|i| !st.command[i].0[k].is_finite()) {
                        live[k] = false;
                        tallies[k].diverged = true;
                    }
                }
            }
            let mut live_mask = zero;
            let mut drawn_dist = [zero; 3];
            let (mut s0, mut c0) = (st.sin0, st.cos0);
            for k in 0..n {
                if !live[k] {
                    continue;
                }
                live_mask.0[k] = 1.0;
                let p = loops[k].plant_mut();
                if drawn[k] {
                    let d = p.sample_disturbance();
                    for i in 0..3 {
                        drawn_dist[i].0[k] = d[i];
                    }
                } else if sinusoid[k] && samples[k].is_multiple_of(1024) {
                    // The exact carrier every 1024 samples (as `Disturbance::sample`).
                    let t = p.time();
                    (st.carrier.0 .0[k], st.carrier.1 .0[k]) = (sinus.frequency[k] * t).sin_cos();
                }
                if p.steps.is_multiple_of(TRIG_REANCHOR_STEPS) {
                    (s0.0[k], c0.0[k]) = st.x[2].0[k].sin_cos();
                }
            }
            let mut dist = [zero; 3];
            for chunk in 0..V::<S>::CHUNKS {
                disturb(
                    simd,
                    chunk,
                    &mut st,
                    &sinus,
                    &live_mask,
                    &drawn_mask,
                    &drawn_dist,
                    &mut dist,
                );
            }
            let mut total = [zero; 3];
            for chunk in 0..V::<S>::CHUNKS {
                for i in 0..3 {
                    (V::load(simd, &st.applied[i], chunk) + V::load(simd, &dist[i], chunk)).store(&mut total[i], chunk);
                }
            }
            let (next, (sin1, cos1)) = rk4_lanes(simd, &st.x, &total, s0, c0, c);
            let bad = diverged(&next, c);
            let mut ok = zero;
            for k in 0..n {
                if !live[k] {
                    continue;
                }
                samples[k] += u64::from(sinusoid[k]);
                if bad[k] {
                    live[k] = false;
                    tallies[k].diverged = true;
                } else {
                    ok.0[k] = 1.0;
                    done[k] += 1;
                    loops[k].plant_mut().steps += 1;
                }
            }
            for chunk in 0..V::<S>::CHUNKS {
                commit(
                    simd,
                    chunk,
                    &mut st,
                    &ok,
                    &next,
                    (&sin1, &cos1),
                    &dist,
                    L::CHANGE_CHANNELS,
                    base.then_some(&act),
                );
            }
        }
        for k in 0..n {
            if !started[k] {
                continue;
            }
            let p = loops[k].plant_mut();
            p.state = std::array::from_fn(|i| st.x[i].0[k]);
            p.pitch_trig = (st.sin0.0[k], st.cos0.0[k]);
            if sinusoid[k] {
                p.disturbance
                    .set_sinusoid_carrier((st.carrier.0 .0[k], st.carrier.1 .0[k]), samples[k]);
            }
            if let Commands::Base { base, .. } = &commands {
                if updated[k] {
                    let mut terms = ControlTerms::default();
                    held.scatter_lane(k, &mut terms);
                    loops[k].hold_terms(terms);
                }
                if let Some(b) = loops[k].base_mut() {
                    base.write_back(k, b);
                    b.set_saturated(std::array::from_fn(|i| st.saturated[i].0[k] != 0.0));
                }
            }
            let t = &mut tallies[k];
            for i in 0..3 {
                t.dist_sum[i] = st.dist_sum[i].0[k];
            }
            (t.tv, t.applied_tv) = (st.tv.0[k], st.applied_tv.0[k]);
            t.done = done[k];
            t.in_band = st.band_sum.0[k] as u32;
            if done[k] > 0 {
                let lane = |v: &[F64x; 3]| std::array::from_fn(|i| v[i].0[k]);
                let (command, applied) = (lane(&st.last_command), lane(&st.last_applied));
                loops[k].set_baselines(command, applied);
                t.last = Some(CommandRecord {
                    command,
                    tau_applied: applied,
                    disturbance: lane(&st.last_dist),
                    command_change: st.last_cc.0[k],
                    applied_change: st.last_ac.0[k],
                    channels_in_band: st.last_band.0[k] as u32,
                });
            }
        }
    }
}

/// The command of register `chunk` (held base terms plus the residual force), what
/// the actuators apply (`Saturation::apply`, then `DeadZone::apply`) and its channels
/// in the dead band (`DeadZone::in_band`), for finite commands.
#[inline(always)]
fn actuate<S: Simd>(
    simd: S,
    chunk: usize,
    st: &mut LaneState,
    act: &ActuatorLanes,
    held: &[F64x; 3],
    force: &[F64x; 3],
    band_channels: &[usize],
) {
    let mut band = V::splat(simd, 0.0);
    for i in 0..3 {
        let command = V::load(simd, &held[i], chunk) + V::load(simd, &force[i], chunk);
        let t = saturate(command, V::load(simd, &act.limit[i], chunk));
        let (bm, bp) = (
            V::load(simd, &act.b_minus[i], chunk),
            V::load(simd, &act.b_plus[i], chunk),
        );
        let applied = dead_zone(t, bm, bp);
        if band_channels.contains(&i) {
            band = band + in_band(command, bm, bp);
        }
        command.store(&mut st.command[i], chunk);
        applied.store(&mut st.applied[i], chunk);
    }
    band.store(&mut st.band, chunk);
}

/// The disturbance of register `chunk` held over this physics step, and the
/// carrier advanced in the live lanes.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn disturb<S: Simd>(
    simd: S,
    chunk: usize,
    st: &mut LaneState,
    sinus: &SinusoidLanes,
    live_mask: &F64x,
    drawn_mask: &F64x,
    drawn_dist: &[F64x; 3],
    dist: &mut [F64x; 3],
) {
    let (s, cc) = (V::load(simd, &st.carrier.0, chunk), V::load(simd, &st.carrier.1, chunk));
    let live_v = V::load(simd, live_mask, chunk);
    for i in 0..3 {
        let phase = (
            V::load(simd, &sinus.phase_sin[i], chunk),
            V::load(simd, &sinus.phase_cos[i], chunk),
        );
        let wave = sinusoid(V::load(simd, &sinus.amplitude[i], chunk), (s, cc), phase);
        // Drawn lanes take their draw, the others the sinusoid (0 for no disturbance).
        V::load(simd, drawn_mask, chunk)
            .select_zero(wave, V::load(simd, &drawn_dist[i], chunk))
            .store(&mut dist[i], chunk);
    }
    let step = (
        V::load(simd, &sinus.step_sin, chunk),
        V::load(simd, &sinus.step_cos, chunk),
    );
    let (s1, c1) = advance_carrier((s, cc), step);
    live_v.select_zero(s, s1).store(&mut st.carrier.0, chunk);
    live_v.select_zero(cc, c1).store(&mut st.carrier.1, chunk);
}

/// The lanes of register `chunk` where `ok` is set take this physics step: the new
/// state and trig, and the step's record added to the statistics (as `end` and
/// `SubstepTally::add` do), and with `saturation` the saturation flags of its command.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn commit<S: Simd>(
    simd: S,
    chunk: usize,
    st: &mut LaneState,
    ok: &F64x,
    next: &[F64x; 6],
    trig: (&F64x, &F64x),
    dist: &[F64x; 3],
    change_channels: &[usize],
    saturation: Option<&ActuatorLanes>,
) {
    // No closures here: one that is not inlined would be compiled without the
    // dispatched instruction set, and every intrinsic in it would become a call.
    let ok = V::load(simd, ok, chunk);
    for i in 0..6 {
        let v = V::load(simd, &next[i], chunk);
        pick(simd, chunk, ok, &mut st.x[i], v);
    }
    let (sin, cos) = (V::load(simd, trig.0, chunk), V::load(simd, trig.1, chunk));
    pick(simd, chunk, ok, &mut st.sin0, sin);
    pick(simd, chunk, ok, &mut st.cos0, cos);
    let has_last = V::load(simd, &st.has_last, chunk);
    let (zero, one) = (V::splat(simd, 0.0), V::splat(simd, 1.0));
    let mut cc = V::splat(simd, -0.0);
    for &i in change_channels {
        cc = cc + (V::load(simd, &st.command[i], chunk) - V::load(simd, &st.last_command[i], chunk)).abs();
    }
    let mut ac = V::splat(simd, -0.0);
    for i in 0..3 {
        ac = ac + (V::load(simd, &st.applied[i], chunk) - V::load(simd, &st.last_applied[i], chunk)).abs();
    }
    // `map_or(0.0, ..)`: no change at the first step of an episode.
    let (cc, ac) = (has_last.select_zero(zero, cc), has_last.select_zero(zero, ac));
    for i in 0..3 {
        let d = V::load(simd, &dist[i], chunk);
        let sum = V::load(simd, &st.dist_sum[i], chunk) + d;
        pick(simd, chunk, ok, &mut st.dist_sum[i], sum);
        pick(simd, chunk, ok, &mut st.last_dist[i], d);
        let (command, applied) = (
            V::load(simd, &st.command[i], chunk),
            V::load(simd, &st.applied[i], chunk),
        );
        pick(simd, chunk, ok, &mut st.last_command[i], command);
        pick(simd, chunk, ok, &mut st.last_applied[i], applied);
        if let Some(act) = saturation {
            // `Saturation::saturated` (never without limits: the limit is infinite).
            let flag = saturated(command, V::load(simd, &act.limit[i], chunk));
            pick(simd, chunk, ok, &mut st.saturated[i], flag);
        }
    }
    let (tv, applied_tv) = (
        V::load(simd, &st.tv, chunk) + cc,
        V::load(simd, &st.applied_tv, chunk) + ac,
    );
    pick(simd, chunk, ok, &mut st.tv, tv);
    pick(simd, chunk, ok, &mut st.applied_tv, applied_tv);
    pick(simd, chunk, ok, &mut st.last_cc, cc);
    pick(simd, chunk, ok, &mut st.last_ac, ac);
    let band = V::load(simd, &st.band, chunk);
    let band_sum = V::load(simd, &st.band_sum, chunk) + band;
    pick(simd, chunk, ok, &mut st.band_sum, band_sum);
    pick(simd, chunk, ok, &mut st.last_band, band);
    pick(simd, chunk, ok, &mut st.has_last, one);
}

/// `keep` takes `new` in the lanes of register `chunk` where `ok` is set.
#[inline(always)]
fn pick<S: Simd>(simd: S, chunk: usize, ok: V<S>, keep: &mut F64x, new: V<S>) {
    ok.select_zero(V::load(simd, keep, chunk), new).store(keep, chunk);
}
