//! A whole agent step in lanes, for every vehicle: the loop over the physics steps,
//! the live lanes and their divergence, the disturbance (each episode's own process
//! draws it, or a sinusoid advances in lanes) and the step statistics, all kept in
//! lanes and written back at the end, as [`SubstepTally::add`] sums them. The vehicle
//! ([`PlantLanes`]) brings its state, its command and actuators and its RK4 step.
//! Masks are lanes of 1.0 (set) and 0.0.

// Lane and channel indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use pulp::Simd;

use super::real::{gather, LaneStore};
use super::simd::{F64x, LaneOp, LANES, V};
use super::{Diverged, SubstepTally};
use crate::processes::disturbance::{advance_carrier, sinusoid, SinusoidState};

/// The widest channel vector (the ROV's eight thrusters); a vehicle uses the first few.
pub const CHANNELS: usize = 8;
/// One value per channel and lane.
pub type Channels = [F64x; CHANNELS];

/// Where a lane's disturbance comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// No disturbance.
    Quiet,
    /// The episode's own process, one sample per physics step ([`PlantLanes::draw`]).
    Drawn,
    /// A sinusoid advanced in lanes ([`SinusoidLanes`]).
    Sinusoid,
}

/// What a vehicle's lanes do in an agent step; [`AgentLanes`] does the rest.
pub trait PlantLanes {
    /// The record of a physics step.
    type Record;
    /// Channels of the command, of the applied output whose change the record sums,
    /// and of the disturbance (each at most [`CHANNELS`]).
    const COMMAND: usize;
    /// See [`PlantLanes::COMMAND`].
    const APPLIED: usize;
    /// See [`PlantLanes::COMMAND`].
    const DISTURBANCE: usize;
    /// Channels summed in the record's command change, in order.
    const CHANGE_CHANNELS: &'static [usize];

    /// Loops stepped (at most [`LANES`]).
    fn loops(&self) -> usize;
    /// Lane `k` into lanes: its state, its actuators, the record's baselines
    /// ([`StepLanes::set_baselines`]), a constant command ([`StepLanes::set_command`])
    /// and a sinusoid ([`SinusoidLanes::set`]). `Err`: a non-finite constant command,
    /// which ends the episode as diverged before its first step.
    fn gather(&mut self, k: usize, st: &mut StepLanes, sinus: &mut SinusoidLanes) -> Result<Source, Diverged>;
    /// This physics step's command of the live lanes in `st` (nothing for a constant
    /// command); returns the lanes whose command is not finite.
    fn command<S: Simd>(&mut self, simd: S, st: &mut StepLanes, live: &[bool; LANES]) -> [bool; LANES];
    /// Lane `k`'s disturbance sample for this physics step, into `dist`.
    fn draw(&mut self, k: usize, dist: &mut Channels);
    /// Lane `k`'s simulated time [s].
    fn time(&mut self, k: usize) -> f64;
    /// The RK4 step of the live lanes under what `st` applies and `dist`, kept
    /// pending; returns which diverged.
    fn integrate<S: Simd>(&mut self, simd: S, st: &StepLanes, dist: &Channels, live: &[bool; LANES]) -> [bool; LANES];
    /// The lanes of register `chunk` where `ok` is set take the pending step.
    fn commit<S: Simd>(&mut self, simd: S, chunk: usize, ok: V<S>, st: &StepLanes);
    /// Lane `k` completed a physics step.
    fn completed(&mut self, k: usize);
    /// Lane `k`'s last completed step's record from `st`, with its loop's baselines set.
    fn record(&mut self, k: usize, st: &StepLanes) -> Self::Record;
    /// Lane `k`'s state and processes back to its loop (a sinusoid's carrier and samples).
    fn scatter(&mut self, k: usize, carrier: Option<((f64, f64), u64)>);
}

/// One agent step of up to [`LANES`] loops.
pub struct AgentLanes<'a, P: PlantLanes> {
    /// The vehicle's lanes.
    pub plant: P,
    /// Physics steps per agent step.
    pub substeps: usize,
    /// Each loop's statistics.
    pub tallies: &'a mut [SubstepTally<P::Record>],
}

/// The command and what the actuators apply at this physics step, and the step
/// statistics, per lane.
#[derive(Debug, Clone, Default)]
pub struct StepLanes {
    /// The command entering the actuators.
    pub command: Channels,
    /// What the actuators apply.
    pub applied: Channels,
    /// Channels of the command in the dead band (a count).
    pub band: F64x,
    /// The record's baselines (the last completed step's command and applied
    /// output), and whether there are any (mask).
    pub last_command: Channels,
    /// See [`StepLanes::last_command`].
    pub last_applied: Channels,
    has_last: F64x,
    dist_sum: Channels,
    tv: F64x,
    applied_tv: F64x,
    band_sum: F64x,
    /// The rest of the last completed step's record.
    pub last_dist: Channels,
    /// See [`StepLanes::last_dist`].
    pub last_command_change: F64x,
    /// See [`StepLanes::last_dist`].
    pub last_applied_change: F64x,
    /// See [`StepLanes::last_dist`].
    pub last_band: F64x,
}

impl StepLanes {
    /// Lane `k`'s command, what it applies and its channels in the band, the same at
    /// every physics step.
    pub fn set_command(&mut self, k: usize, command: &[f64], applied: &[f64], band: u32) {
        set_lane(&mut self.command, k, command);
        set_lane(&mut self.applied, k, applied);
        self.band.0[k] = f64::from(band);
    }

    /// Lane `k`'s record baselines (`None` at the start of an episode).
    pub fn set_baselines(&mut self, k: usize, command: Option<&[f64]>, applied: Option<&[f64]>) {
        if let (Some(c), Some(a)) = (command, applied) {
            self.has_last.0[k] = 1.0;
            set_lane(&mut self.last_command, k, c);
            set_lane(&mut self.last_applied, k, a);
        }
    }

    /// The lanes of register `chunk` where `ok` is set add this physics step's record
    /// (as the scalar loop's record and [`SubstepTally::add`]).
    #[inline(always)]
    fn commit<S: Simd, P: PlantLanes>(&mut self, simd: S, chunk: usize, ok: V<S>, dist: &Channels) {
        // No closures here: one that is not inlined would be compiled without the
        // dispatched instruction set, and every intrinsic in it would become a call.
        let has_last = V::load(simd, &self.has_last, chunk);
        let (zero, one) = (V::splat(simd, 0.0), V::splat(simd, 1.0));
        let mut cc = V::splat(simd, -0.0);
        for &i in P::CHANGE_CHANNELS {
            cc = cc + (V::load(simd, &self.command[i], chunk) - V::load(simd, &self.last_command[i], chunk)).abs();
        }
        let mut ac = V::splat(simd, -0.0);
        for i in 0..P::APPLIED {
            ac = ac + (V::load(simd, &self.applied[i], chunk) - V::load(simd, &self.last_applied[i], chunk)).abs();
        }
        // `map_or(0.0, ..)`: no change at the first step of an episode.
        let (cc, ac) = (has_last.select_zero(zero, cc), has_last.select_zero(zero, ac));
        for i in 0..P::DISTURBANCE {
            let d = V::load(simd, &dist[i], chunk);
            let sum = V::load(simd, &self.dist_sum[i], chunk) + d;
            pick(simd, chunk, ok, &mut self.dist_sum[i], sum);
            pick(simd, chunk, ok, &mut self.last_dist[i], d);
        }
        for i in 0..P::COMMAND {
            let c = V::load(simd, &self.command[i], chunk);
            pick(simd, chunk, ok, &mut self.last_command[i], c);
        }
        for i in 0..P::APPLIED {
            let a = V::load(simd, &self.applied[i], chunk);
            pick(simd, chunk, ok, &mut self.last_applied[i], a);
        }
        let (tv, applied_tv) = (
            V::load(simd, &self.tv, chunk) + cc,
            V::load(simd, &self.applied_tv, chunk) + ac,
        );
        pick(simd, chunk, ok, &mut self.tv, tv);
        pick(simd, chunk, ok, &mut self.applied_tv, applied_tv);
        pick(simd, chunk, ok, &mut self.last_command_change, cc);
        pick(simd, chunk, ok, &mut self.last_applied_change, ac);
        let band = V::load(simd, &self.band, chunk);
        let band_sum = V::load(simd, &self.band_sum, chunk) + band;
        pick(simd, chunk, ok, &mut self.band_sum, band_sum);
        pick(simd, chunk, ok, &mut self.last_band, band);
        pick(simd, chunk, ok, &mut self.has_last, one);
    }

    /// Lane `k`'s statistics into `t` (`done` physics steps completed).
    fn tally<R>(&self, k: usize, done: u32, t: &mut SubstepTally<R>, channels: usize) {
        for i in 0..channels.min(t.dist_sum.len()) {
            t.dist_sum[i] = self.dist_sum[i].0[k];
        }
        (t.tv, t.applied_tv) = (self.tv.0[k], self.applied_tv.0[k]);
        t.done = done;
        t.in_band = self.band_sum.0[k] as u32;
    }
}

/// Lane `k` of the first `N` channels of `v`.
pub fn lane_of<const N: usize>(v: &Channels, k: usize) -> [f64; N] {
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = v[i].0[k];
    }
    out
}

/// Lane `k` of the first `values.len()` channels of `v` set to `values`.
pub fn set_lane(v: &mut Channels, k: usize, values: &[f64]) {
    for (c, &x) in v.iter_mut().zip(values) {
        c.0[k] = x;
    }
}

/// The lanes' sinusoid parameters (`Disturbance::sample`'s sinusoid branch) and carriers.
#[derive(Debug, Clone, Default)]
pub struct SinusoidLanes {
    amplitude: Channels,
    phase_sin: Channels,
    phase_cos: Channels,
    step_sin: F64x,
    step_cos: F64x,
    /// sin, cos of w t at the next sample.
    carrier: (F64x, F64x),
    frequency: [f64; LANES],
    samples: [u64; LANES],
}

impl SinusoidLanes {
    /// Lane `k` runs sinusoid `s`.
    pub fn set<const N: usize>(&mut self, k: usize, s: &SinusoidState<N>) {
        for i in 0..N.min(CHANNELS) {
            self.amplitude[i].0[k] = s.amplitude[i];
            (self.phase_sin[i].0[k], self.phase_cos[i].0[k]) = s.phase_trig[i];
        }
        (self.step_sin.0[k], self.step_cos.0[k]) = s.step_trig;
        (self.carrier.0 .0[k], self.carrier.1 .0[k]) = s.carrier;
        self.frequency[k] = s.frequency;
        self.samples[k] = s.samples;
    }

    /// The disturbance of register `chunk` held over this physics step (drawn lanes
    /// take their draw), and the carrier advanced in the live lanes.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn disturb<S: Simd>(
        &mut self,
        simd: S,
        chunk: usize,
        channels: usize,
        live: &F64x,
        drawn: &F64x,
        draws: &Channels,
        dist: &mut Channels,
    ) {
        let (s, c) = (
            V::load(simd, &self.carrier.0, chunk),
            V::load(simd, &self.carrier.1, chunk),
        );
        for i in 0..channels {
            let phase = (
                V::load(simd, &self.phase_sin[i], chunk),
                V::load(simd, &self.phase_cos[i], chunk),
            );
            let wave = sinusoid(V::load(simd, &self.amplitude[i], chunk), (s, c), phase);
            // Quiet lanes have amplitude 0, so their wave is 0.
            V::load(simd, drawn, chunk)
                .select_zero(wave, V::load(simd, &draws[i], chunk))
                .store(&mut dist[i], chunk);
        }
        let step = (
            V::load(simd, &self.step_sin, chunk),
            V::load(simd, &self.step_cos, chunk),
        );
        let (s1, c1) = advance_carrier((s, c), step);
        let live = V::load(simd, live, chunk);
        live.select_zero(s, s1).store(&mut self.carrier.0, chunk);
        live.select_zero(c, c1).store(&mut self.carrier.1, chunk);
    }
}

impl<P: PlantLanes> LaneOp for AgentLanes<'_, P> {
    type Output = ();

    #[inline(always)]
    fn run<S: Simd>(self, simd: S) {
        let AgentLanes {
            mut plant,
            substeps,
            tallies,
        } = self;
        let n = plant.loops().min(tallies.len()).min(LANES);
        let zero = F64x::splat(0.0);
        let mut st = StepLanes::default();
        let mut sinus = SinusoidLanes {
            step_cos: F64x::splat(1.0),
            carrier: (zero, F64x::splat(1.0)),
            ..SinusoidLanes::default()
        };
        let mut source = [Source::Quiet; LANES];
        let mut drawn = zero;
        let mut live = [false; LANES];
        for k in 0..n {
            match plant.gather(k, &mut st, &mut sinus) {
                Ok(s) => {
                    (source[k], live[k]) = (s, true);
                    drawn.0[k] = if s == Source::Drawn { 1.0 } else { 0.0 };
                }
                Err(Diverged) => tallies[k].diverged = true,
            }
        }
        let started = live;
        let mut done = [0u32; LANES];
        // Every physics step writes the drawn lanes of `draws` and the channels of `dist`.
        let (mut draws, mut dist) = ([zero; CHANNELS], [zero; CHANNELS]);
        for _ in 0..substeps {
            if !live.contains(&true) {
                break;
            }
            let bad = plant.command(simd, &mut st, &live);
            for k in 0..n {
                if live[k] && bad[k] {
                    live[k] = false;
                    tallies[k].diverged = true;
                }
            }
            let mut live_mask = zero;
            for k in 0..n {
                if !live[k] {
                    continue;
                }
                live_mask.0[k] = 1.0;
                match source[k] {
                    Source::Drawn => plant.draw(k, &mut draws),
                    // The exact carrier every 1024 samples (as `Disturbance::sample`).
                    Source::Sinusoid if sinus.samples[k].is_multiple_of(1024) => {
                        let t = plant.time(k);
                        (sinus.carrier.0 .0[k], sinus.carrier.1 .0[k]) = (sinus.frequency[k] * t).sin_cos();
                    }
                    _ => {}
                }
            }
            for chunk in 0..V::<S>::CHUNKS {
                sinus.disturb(simd, chunk, P::DISTURBANCE, &live_mask, &drawn, &draws, &mut dist);
            }
            let bad = plant.integrate(simd, &st, &dist, &live);
            let mut ok = zero;
            for k in 0..n {
                if !live[k] {
                    continue;
                }
                sinus.samples[k] += u64::from(source[k] == Source::Sinusoid);
                if bad[k] {
                    live[k] = false;
                    tallies[k].diverged = true;
                } else {
                    ok.0[k] = 1.0;
                    done[k] += 1;
                    plant.completed(k);
                }
            }
            for chunk in 0..V::<S>::CHUNKS {
                let ok = V::load(simd, &ok, chunk);
                st.commit::<S, P>(simd, chunk, ok, &dist);
                plant.commit(simd, chunk, ok, &st);
            }
        }
        for k in 0..n {
            if !started[k] {
                continue;
            }
            let carrier = (source[k] == Source::Sinusoid)
                .then(|| ((sinus.carrier.0 .0[k], sinus.carrier.1 .0[k]), sinus.samples[k]));
            plant.scatter(k, carrier);
            st.tally(k, done[k], &mut tallies[k], P::DISTURBANCE);
            if done[k] > 0 {
                tallies[k].last = Some(plant.record(k, &st));
            }
        }
    }
}

/// Each lane's model coefficients `M`, physics step and divergence limit, gathered
/// once per agent step.
pub struct PlantCoefficients<M> {
    /// The model's coefficients.
    pub model: M,
    /// The physics step [s].
    pub dt: F64x,
    /// The bound on |state| beyond which the plant diverged.
    pub limit: F64x,
}

impl<M: LaneStore> PlantCoefficients<M>
where
    M::Lane: Default + Copy,
{
    /// Lanes past the plants given, (coefficients, step, limit) each, copy the first
    /// plant (their results are dropped).
    pub fn gather(plants: impl Iterator<Item = (M::Lane, f64, f64)>) -> Self {
        let mut models = [M::Lane::default(); LANES];
        let (mut dt, mut limit) = (F64x::splat(0.0), F64x::splat(0.0));
        let mut n = 0;
        for (l, (m, d, lim)) in (0..LANES).zip(plants) {
            (models[l], dt.0[l], limit.0[l]) = (m, d, lim);
            n = l + 1;
        }
        for l in n.max(1)..LANES {
            (dt.0[l], limit.0[l]) = (dt.0[0], limit.0[0]);
        }
        let model = match gather(&models[..n]) {
            Some((m, _)) => m,
            None => M::splat_lane(&M::Lane::default()),
        };
        Self { model, dt, limit }
    }

    /// `sim::plant::diverged` of each lane of `next`.
    #[inline(always)]
    pub fn diverged(&self, next: &[F64x]) -> [bool; LANES] {
        let mut bad = [false; LANES];
        for v in next {
            for l in 0..LANES {
                bad[l] |= v.0[l].is_nan() | (v.0[l].abs() > self.limit.0[l]);
            }
        }
        bad
    }
}

/// `keep` takes `new` in the lanes of register `chunk` where `ok` is set.
#[inline(always)]
pub fn pick<S: Simd>(simd: S, chunk: usize, ok: V<S>, keep: &mut F64x, new: V<S>) {
    ok.select_zero(V::load(simd, keep, chunk), new).store(keep, chunk);
}
