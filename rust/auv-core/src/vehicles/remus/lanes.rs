//! The REMUS physics of up to [`LANES`] episodes at once (structure of arrays): the
//! RK4 step with the carried pitch trigonometry, the derivative and the divergence
//! test of [`ActuatedPlant`], written lane-wise in the same operations and order as
//! the scalar code, so every lane is bit for bit the plant stepped alone. What
//! differs per physics step between episodes and is cheap (the base controller, the
//! saturation, the dead zone, the disturbance draw, the records) stays per episode;
//! [`substeps_lanes`] interleaves the two.

// Lane and channel indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use super::plant::{ActuatedPlant, Substep, TRIG_REANCHOR_STEPS};
use pulp::Simd;

use crate::processes::disturbance::DisturbanceKind;
use crate::sim::simd::{F64x, Kernel, LaneOp, LANES, V};
use crate::sim::{CommandRecord, Diverged, SubstepTally};

/// A REMUS closed loop as the lane driver runs it: one physics step is `begin`
/// (the command), the plant's `actuate`, the RK4 step, then `end` (the record).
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
    let coefficients = Coefficients::gather(loops[..n].iter_mut().map(|l| &*l.plant_mut()));
    let mut commands = [None; LANES];
    for k in 0..n {
        match loops[k].constant_command(&residuals[k]) {
            Some(c) => commands[k] = Some(c),
            None => break,
        }
    }
    if commands[..n].iter().all(Option::is_some) {
        let commands = commands.map(|c| c.unwrap_or(Err(Diverged)));
        kernel.run(OpenLoop {
            loops: &mut loops[..n],
            commands,
            substeps,
            tallies: &mut tallies[..n],
            c: &coefficients,
        });
        return;
    }
    let mut live = [false; LANES];
    live[..n].fill(true);
    let mut commands = [[0.0; 3]; LANES];
    let mut subs = [Substep::default(); LANES];
    for _ in 0..substeps {
        let mut forces = [[0.0; 3]; LANES];
        for k in 0..n {
            if !live[k] {
                continue;
            }
            match loops[k].begin(&residuals[k]) {
                Ok(command) => {
                    let (sub, force) = loops[k].plant_mut().actuate(&command);
                    (commands[k], subs[k], forces[k]) = (command, sub, force);
                }
                Err(Diverged) => {
                    live[k] = false;
                    tallies[k].diverged = true;
                }
            }
        }
        let mut plants: [Option<&mut ActuatedPlant>; LANES] = Default::default();
        for (slot, (lp, &on)) in plants.iter_mut().zip(loops.iter_mut().zip(&live)) {
            if on {
                *slot = Some(lp.plant_mut());
            }
        }
        let diverged = advance(kernel, &mut plants, &forces, &coefficients);
        for k in 0..n {
            if !live[k] {
                continue;
            }
            if diverged[k] {
                live[k] = false;
                tallies[k].diverged = true;
            } else {
                let rec = loops[k].end(commands[k], subs[k]);
                tallies[k].add(rec);
            }
        }
        if !live.contains(&true) {
            break;
        }
    }
}

/// The model coefficients of each lane's plant, and its step and divergence limit.
struct Coefficients {
    x_uu: F64x,
    z_ww: F64x,
    z_qq: F64x,
    z_uw: F64x,
    z_uq: F64x,
    m_ww: F64x,
    m_qq: F64x,
    m_uw: F64x,
    m_uq: F64x,
    i11: F64x,
    i22: F64x,
    i23: F64x,
    i32: F64x,
    i33: F64x,
    cor_wq: F64x,
    cor_qq: F64x,
    cor_uq: F64x,
    dt: F64x,
    limit: F64x,
}

impl Coefficients {
    /// Lanes past the plants given copy a harmless plant (their results are dropped).
    fn gather<'a>(plants: impl Iterator<Item = &'a ActuatedPlant>) -> Self {
        let mut rows = [[0.0; 19]; LANES];
        let mut n = 0;
        for (row, p) in rows.iter_mut().zip(plants) {
            let (c, k) = (p.model.params(), &p.model.fast);
            *row = [
                c.x_uu,
                c.z_ww,
                c.z_qq,
                c.z_uw,
                c.z_uq,
                c.m_ww,
                c.m_qq,
                c.m_uw,
                c.m_uq,
                k.i11,
                k.i22,
                k.i23,
                k.i32,
                k.i33,
                k.cor_wq,
                k.cor_qq,
                k.cor_uq,
                p.dt,
                p.divergence_limit,
            ];
            n += 1;
        }
        for l in n..LANES {
            rows[l] = rows[0];
        }
        let col = |j: usize| F64x::from_fn(|l| rows[l][j]);
        Self {
            x_uu: col(0),
            z_ww: col(1),
            z_qq: col(2),
            z_uw: col(3),
            z_uq: col(4),
            m_ww: col(5),
            m_qq: col(6),
            m_uw: col(7),
            m_uq: col(8),
            i11: col(9),
            i22: col(10),
            i23: col(11),
            i32: col(12),
            i33: col(13),
            cor_wq: col(14),
            cor_qq: col(15),
            cor_uq: col(16),
            dt: col(17),
            limit: col(18),
        }
    }
}

/// The RK4 step of every present plant under its force; returns which diverged (a
/// diverged plant keeps its state, as `ActuatedPlant::substep` does).
fn advance(
    kernel: &Kernel,
    plants: &mut [Option<&mut ActuatedPlant>; LANES],
    forces: &[[f64; 3]; LANES],
    c: &Coefficients,
) -> [bool; LANES] {
    let mut x = [[0.0; LANES]; 6];
    let (mut sin0, mut cos0) = ([0.0; LANES], [1.0; LANES]);
    for (l, p) in plants.iter().enumerate() {
        if let Some(p) = p {
            for (i, xi) in x.iter_mut().enumerate() {
                xi[l] = p.state[i];
            }
            (sin0[l], cos0[l]) = p.step_trig();
        }
    }
    let x = x.map(F64x);
    let force = std::array::from_fn(|i| F64x::from_fn(|l| forces[l][i]));
    let (next, trig, bad) = kernel.run(Rk4 {
        x,
        force,
        sin0: F64x(sin0),
        cos0: F64x(cos0),
        c,
    });
    for (l, p) in plants.iter_mut().enumerate() {
        if let Some(p) = p {
            if !bad[l] {
                p.state = std::array::from_fn(|i| next[i].0[l]);
                p.pitch_trig = (trig.0 .0[l], trig.1 .0[l]);
                p.steps += 1;
            }
        }
    }
    bad
}

/// `integrate::rk4_step` of `RemusModel::derivative_with_trig` with the angle-added
/// trig of `ActuatedPlant::advance`, lane by lane; also the next step's trig and the
/// divergence test.
struct Rk4<'a> {
    x: [F64x; 6],
    force: [F64x; 3],
    sin0: F64x,
    cos0: F64x,
    c: &'a Coefficients,
}

impl LaneOp for Rk4<'_> {
    type Output = ([F64x; 6], (F64x, F64x), [bool; LANES]);

    #[inline(always)]
    fn run<S: Simd>(self, simd: S) -> Self::Output {
        let Rk4 {
            x,
            force,
            sin0,
            cos0,
            c,
        } = self;
        let (next, trig) = rk4_lanes(simd, &x, &force, sin0, cos0, c);
        (next, trig, diverged(&next, c))
    }
}

/// The RK4 step of all lanes, register by register.
#[inline(always)]
fn rk4_lanes<S: Simd>(
    simd: S,
    x: &[F64x; 6],
    force: &[F64x; 3],
    sin0: F64x,
    cos0: F64x,
    c: &Coefficients,
) -> ([F64x; 6], (F64x, F64x)) {
    let mut next = [F64x::splat(0.0); 6];
    let (mut sin, mut cos) = (F64x::splat(0.0), F64x::splat(0.0));
    for chunk in 0..V::<S>::CHUNKS {
        let k = Coeffs {
            x_uu: V::load(simd, &c.x_uu, chunk),
            z_ww: V::load(simd, &c.z_ww, chunk),
            z_qq: V::load(simd, &c.z_qq, chunk),
            z_uw: V::load(simd, &c.z_uw, chunk),
            z_uq: V::load(simd, &c.z_uq, chunk),
            m_ww: V::load(simd, &c.m_ww, chunk),
            m_qq: V::load(simd, &c.m_qq, chunk),
            m_uw: V::load(simd, &c.m_uw, chunk),
            m_uq: V::load(simd, &c.m_uq, chunk),
            i11: V::load(simd, &c.i11, chunk),
            i22: V::load(simd, &c.i22, chunk),
            i23: V::load(simd, &c.i23, chunk),
            i32: V::load(simd, &c.i32, chunk),
            i33: V::load(simd, &c.i33, chunk),
            cor_wq: V::load(simd, &c.cor_wq, chunk),
            cor_qq: V::load(simd, &c.cor_qq, chunk),
            cor_uq: V::load(simd, &c.cor_uq, chunk),
        };
        let xs = [
            V::load(simd, &x[0], chunk),
            V::load(simd, &x[1], chunk),
            V::load(simd, &x[2], chunk),
            V::load(simd, &x[3], chunk),
            V::load(simd, &x[4], chunk),
            V::load(simd, &x[5], chunk),
        ];
        let f = [
            V::load(simd, &force[0], chunk),
            V::load(simd, &force[1], chunk),
            V::load(simd, &force[2], chunk),
        ];
        let (n, (s1, c1)) = rk4(
            &k,
            &xs,
            &f,
            V::load(simd, &sin0, chunk),
            V::load(simd, &cos0, chunk),
            V::load(simd, &c.dt, chunk),
        );
        for (i, v) in n.into_iter().enumerate() {
            v.store(&mut next[i], chunk);
        }
        s1.store(&mut sin, chunk);
        c1.store(&mut cos, chunk);
    }
    (next, (sin, cos))
}

/// `sim::plant::diverged` of each lane of `next`.
#[inline(always)]
fn diverged(next: &[F64x; 6], c: &Coefficients) -> [bool; LANES] {
    let mut bad = [false; LANES];
    for v in next {
        for l in 0..LANES {
            bad[l] |= v.0[l].is_nan() | (v.0[l].abs() > c.limit.0[l]);
        }
    }
    bad
}

/// A whole agent step of loops without a controller, in lanes: the state, the
/// carried trig, a sinusoidal disturbance and the step statistics stay in lanes
/// across the physics steps (a random disturbance is drawn per episode). Written
/// back at the end. Masks are lanes of 1.0 (set) and 0.0.
struct OpenLoop<'a, 'b, L> {
    loops: &'a mut [&'b mut L],
    commands: [Result<[f64; 3], Diverged>; LANES],
    substeps: usize,
    tallies: &'a mut [SubstepTally<CommandRecord<3>>],
    c: &'a Coefficients,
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

/// What the open loop keeps per lane across the physics steps.
struct OpenState {
    x: [F64x; 6],
    sin0: F64x,
    cos0: F64x,
    command: [F64x; 3],
    applied: [F64x; 3],
    /// The record's baselines, and whether there are any (mask).
    last_command: [F64x; 3],
    last_applied: [F64x; 3],
    has_last: F64x,
    /// Step statistics and the last completed step's record.
    dist_sum: [F64x; 3],
    tv: F64x,
    applied_tv: F64x,
    last_dist: [F64x; 3],
    last_cc: F64x,
    last_ac: F64x,
    /// The sinusoid's carrier (sin, cos of w t at the next sample).
    carrier: (F64x, F64x),
}

impl<L: RemusLoop> LaneOp for OpenLoop<'_, '_, L> {
    type Output = ();

    #[inline(always)]
    fn run<S: Simd>(self, simd: S) {
        let OpenLoop {
            loops,
            commands,
            substeps,
            tallies,
            c,
        } = self;
        let n = loops.len().min(tallies.len()).min(LANES);
        let zero = F64x::splat(0.0);
        let mut st = OpenState {
            x: [zero; 6],
            sin0: zero,
            cos0: F64x::splat(1.0),
            command: [zero; 3],
            applied: [zero; 3],
            last_command: [zero; 3],
            last_applied: [zero; 3],
            has_last: zero,
            dist_sum: [zero; 3],
            tv: zero,
            applied_tv: zero,
            last_dist: [zero; 3],
            last_cc: zero,
            last_ac: zero,
            carrier: (zero, F64x::splat(1.0)),
        };
        let mut sinus = SinusoidLanes {
            amplitude: [zero; 3],
            phase_sin: [zero; 3],
            phase_cos: [zero; 3],
            step_sin: zero,
            step_cos: F64x::splat(1.0),
            frequency: [0.0; LANES],
        };
        // Lanes whose disturbance is drawn per episode (uniform, Gauss-Markov) and a
        // mask of them; lanes with a sinusoid.
        let mut drawn = [false; LANES];
        let mut drawn_mask = zero;
        let mut sinusoid = [false; LANES];
        let mut live = [false; LANES];
        let mut samples = [0u64; LANES];
        let mut in_band = [0u32; LANES];
        for k in 0..n {
            let Ok(cmd) = commands[k] else {
                tallies[k].diverged = true;
                continue;
            };
            let (last_command, last_applied) = loops[k].baselines();
            let p = loops[k].plant_mut();
            let app = p.applied(&cmd);
            for i in 0..6 {
                st.x[i].0[k] = p.state[i];
            }
            (st.sin0.0[k], st.cos0.0[k]) = p.pitch_trig;
            for i in 0..3 {
                (st.command[i].0[k], st.applied[i].0[k]) = (cmd[i], app[i]);
            }
            if let (Some(lc), Some(la)) = (last_command, last_applied) {
                st.has_last.0[k] = 1.0;
                for i in 0..3 {
                    (st.last_command[i].0[k], st.last_applied[i].0[k]) = (lc[i], la[i]);
                }
            }
            in_band[k] = L::BAND_CHANNELS
                .iter()
                .filter(|&&i| p.dead_zone().in_band(&cmd, i))
                .count() as u32;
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
        }
        let mut done = [0u32; LANES];
        for _ in 0..substeps {
            if !live.contains(&true) {
                break;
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
                let (s, cc) = (V::load(simd, &st.carrier.0, chunk), V::load(simd, &st.carrier.1, chunk));
                let live_v = V::load(simd, &live_mask, chunk);
                for i in 0..3 {
                    // amplitude * (sin(w t) cos(phi) + cos(w t) sin(phi)); drawn lanes as drawn.
                    let sinusoid = V::load(simd, &sinus.amplitude[i], chunk)
                        * (s * V::load(simd, &sinus.phase_cos[i], chunk)
                            + cc * V::load(simd, &sinus.phase_sin[i], chunk));
                    // Drawn lanes take their draw, the others the sinusoid (0 for no disturbance).
                    V::load(simd, &drawn_mask, chunk)
                        .select_zero(sinusoid, V::load(simd, &drawn_dist[i], chunk))
                        .store(&mut dist[i], chunk);
                }
                let (sh, ch) = (
                    V::load(simd, &sinus.step_sin, chunk),
                    V::load(simd, &sinus.step_cos, chunk),
                );
                live_v.select_zero(s, s * ch + cc * sh).store(&mut st.carrier.0, chunk);
                live_v.select_zero(cc, cc * ch - s * sh).store(&mut st.carrier.1, chunk);
            }
            let mut force = [zero; 3];
            for chunk in 0..V::<S>::CHUNKS {
                for i in 0..3 {
                    (V::load(simd, &st.applied[i], chunk) + V::load(simd, &dist[i], chunk)).store(&mut force[i], chunk);
                }
            }
            let (next, (sin1, cos1)) = rk4_lanes(simd, &st.x, &force, s0, c0, c);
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
                );
            }
        }
        for k in 0..n {
            if commands[k].is_err() {
                continue;
            }
            let p = loops[k].plant_mut();
            p.state = std::array::from_fn(|i| st.x[i].0[k]);
            p.pitch_trig = (st.sin0.0[k], st.cos0.0[k]);
            if sinusoid[k] {
                p.disturbance
                    .set_sinusoid_carrier((st.carrier.0 .0[k], st.carrier.1 .0[k]), samples[k]);
            }
            let t = &mut tallies[k];
            for i in 0..3 {
                t.dist_sum[i] = st.dist_sum[i].0[k];
            }
            (t.tv, t.applied_tv) = (st.tv.0[k], st.applied_tv.0[k]);
            t.done = done[k];
            t.in_band = in_band[k] * done[k];
            if done[k] > 0 {
                let lane = |v: &[F64x; 3]| std::array::from_fn(|i| v[i].0[k]);
                let (command, applied) = (lane(&st.command), lane(&st.applied));
                loops[k].set_baselines(command, applied);
                t.last = Some(CommandRecord {
                    command,
                    tau_applied: applied,
                    disturbance: lane(&st.last_dist),
                    command_change: st.last_cc.0[k],
                    applied_change: st.last_ac.0[k],
                    channels_in_band: in_band[k],
                });
            }
        }
    }
}

/// The lanes of register `chunk` where `ok` is set take this physics step: the new
/// state and trig, and the step's record added to the statistics (as `end` and
/// `SubstepTally::add` do).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn commit<S: Simd>(
    simd: S,
    chunk: usize,
    st: &mut OpenState,
    ok: &F64x,
    next: &[F64x; 6],
    trig: (&F64x, &F64x),
    dist: &[F64x; 3],
    change_channels: &[usize],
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
    let zero = V::splat(simd, 0.0);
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
    }
    let (tv, applied_tv) = (
        V::load(simd, &st.tv, chunk) + cc,
        V::load(simd, &st.applied_tv, chunk) + ac,
    );
    pick(simd, chunk, ok, &mut st.tv, tv);
    pick(simd, chunk, ok, &mut st.applied_tv, applied_tv);
    pick(simd, chunk, ok, &mut st.last_cc, cc);
    pick(simd, chunk, ok, &mut st.last_ac, ac);
    pick(simd, chunk, ok, &mut st.has_last, V::splat(simd, 1.0));
}

/// `keep` takes `new` in the lanes of register `chunk` where `ok` is set.
#[inline(always)]
fn pick<S: Simd>(simd: S, chunk: usize, ok: V<S>, keep: &mut F64x, new: V<S>) {
    ok.select_zero(V::load(simd, keep, chunk), new).store(keep, chunk);
}

/// One register of [`Coefficients`].
struct Coeffs<S: Simd> {
    x_uu: V<S>,
    z_ww: V<S>,
    z_qq: V<S>,
    z_uw: V<S>,
    z_uq: V<S>,
    m_ww: V<S>,
    m_qq: V<S>,
    m_uw: V<S>,
    m_uq: V<S>,
    i11: V<S>,
    i22: V<S>,
    i23: V<S>,
    i32: V<S>,
    i33: V<S>,
    cor_wq: V<S>,
    cor_qq: V<S>,
    cor_uq: V<S>,
}

#[inline(always)]
#[allow(clippy::type_complexity)]
fn rk4<S: Simd>(
    c: &Coeffs<S>,
    x: &[V<S>; 6],
    force: &[V<S>; 3],
    sin0: V<S>,
    cos0: V<S>,
    h: V<S>,
) -> ([V<S>; 6], (V<S>, V<S>)) {
    let theta0 = x[2];
    // The first stage is at theta0 itself, where the scalar rotate_trig returns the
    // carried pair (d = 0) for every finite pitch; a non-finite pitch diverges either way.
    let k1 = derivative(c, x, force, sin0, cos0);
    let k2 = stage(c, &axpy(x, 0.5 * h, &k1), force, sin0, cos0, theta0);
    let k3 = stage(c, &axpy(x, 0.5 * h, &k2), force, sin0, cos0, theta0);
    let k4 = stage(c, &axpy(x, h, &k3), force, sin0, cos0, theta0);
    let mut next = *x;
    for i in 0..6 {
        next[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    (next, rotate_trig(sin0, cos0, theta0, next[2]))
}

/// One RK4 stage: the derivative at `s` with its trig from the step's start.
#[inline(always)]
fn stage<S: Simd>(c: &Coeffs<S>, s: &[V<S>; 6], force: &[V<S>; 3], sin0: V<S>, cos0: V<S>, theta0: V<S>) -> [V<S>; 6] {
    let (sin, cos) = rotate_trig(sin0, cos0, theta0, s[2]);
    derivative(c, s, force, sin, cos)
}

#[inline(always)]
fn axpy<S: Simd>(x: &[V<S>; 6], a: V<S>, y: &[V<S>; 6]) -> [V<S>; 6] {
    let mut out = *x;
    for i in 0..6 {
        out[i] = x[i] + a * y[i];
    }
    out
}

/// `RemusModel::derivative_with_trig`, lane by lane.
#[inline(always)]
fn derivative<S: Simd>(c: &Coeffs<S>, s: &[V<S>; 6], force: &[V<S>; 3], sin: V<S>, cos: V<S>) -> [V<S>; 6] {
    let (u, w, q) = (s[3], s[4], s[5]);
    let (uu, ww, qq) = (u.abs() * u, w.abs() * w, q.abs() * q);
    let f1 = force[0] + c.x_uu * uu + c.cor_wq * w * q + c.cor_qq * q * q;
    let f2 = force[1] + c.z_ww * ww + c.z_qq * qq + c.z_uw * u * w + c.z_uq * u * q + c.cor_uq * u * q;
    let f3 = force[2] + c.m_ww * ww + c.m_qq * qq + c.m_uw * u * w + c.m_uq * u * q;
    [
        cos * u + sin * w,
        -sin * u + cos * w,
        q,
        c.i11 * f1,
        c.i22 * f2 + c.i23 * f3,
        c.i32 * f2 + c.i33 * f3,
    ]
}

/// `model::rotate_trig`, lane by lane: the series everywhere, then the exact pair
/// where the step is zero and libm where it is large (rare: |q| h / 2 > 1e-3).
#[inline(always)]
fn rotate_trig<S: Simd>(sin0: V<S>, cos0: V<S>, theta0: V<S>, theta: V<S>) -> (V<S>, V<S>) {
    let d = theta - theta0;
    let d2 = d * d;
    let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0));
    let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0));
    let s = d.select_zero(sin0, sin0 * cd + cos0 * sd);
    let c = d.select_zero(cos0, cos0 * cd - sin0 * sd);
    if d.any_abs_above(1e-3) {
        return libm_where_large(d, theta, s, c);
    }
    (s, c)
}

/// The lanes of `(s, c)` where |d| > 1e-3 replaced by libm's sin and cos of `theta`.
#[inline(never)]
fn libm_where_large<S: Simd>(d: V<S>, theta: V<S>, s: V<S>, c: V<S>) -> (V<S>, V<S>) {
    let simd = d.0;
    let (mut dl, mut tl, mut sl, mut cl) = (F64x::splat(0.0), F64x::splat(0.0), F64x::splat(0.0), F64x::splat(0.0));
    for (v, out) in [(d, &mut dl), (theta, &mut tl), (s, &mut sl), (c, &mut cl)] {
        v.store(out, 0);
    }
    for l in 0..V::<S>::WIDTH {
        if dl.0[l].abs() > 1e-3 {
            (sl.0[l], cl.0[l]) = tl.0[l].sin_cos();
        }
    }
    (V::load(simd, &sl, 0), V::load(simd, &cl, 0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicles::remus::model::rotate_trig as scalar_rotate;

    #[test]
    fn lane_trig_matches_the_scalar_branches_bit_for_bit() {
        let theta0 = F64x::from_fn(|l| 0.3 * l as f64 - 1.0);
        let (s0, c0) = (
            F64x::from_fn(|l| theta0.0[l].sin()),
            F64x::from_fn(|l| theta0.0[l].cos()),
        );
        // d = 0, tiny, series range, the libm range, NaN.
        let d = [0.0, 1e-9, -3e-6, 2e-5, 9e-4, -2e-3, 0.5, f64::NAN];
        let theta = F64x::from_fn(|l| theta0.0[l] + d[l % d.len()] * (1 + l / d.len()) as f64);
        struct Op([F64x; 4]);
        impl LaneOp for Op {
            type Output = (F64x, F64x);
            #[inline(always)]
            fn run<S: Simd>(self, simd: S) -> (F64x, F64x) {
                let mut out = (F64x::splat(0.0), F64x::splat(0.0));
                for k in 0..V::<S>::CHUNKS {
                    let [s0, c0, t0, t] = self.0.map(|v| V::load(simd, &v, k));
                    let (s, c) = rotate_trig(s0, c0, t0, t);
                    s.store(&mut out.0, k);
                    c.store(&mut out.1, k);
                }
                out
            }
        }
        let (s, c) = Kernel::detect().run(Op([s0, c0, theta0, theta]));
        for l in 0..LANES {
            let (se, ce) = scalar_rotate(s0.0[l], c0.0[l], theta0.0[l], theta.0[l]);
            assert_eq!(
                (s.0[l].to_bits(), c.0[l].to_bits()),
                (se.to_bits(), ce.to_bits()),
                "lane {l}"
            );
        }
    }
}
