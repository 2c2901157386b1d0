//! The ROV physics of up to [`LANES`] episodes at once (structure of arrays): the
//! RK4 step of [`RovModel::derivative`](super::model::RovModel::derivative) and the
//! divergence test, written lane-wise in the same operations and order as the
//! scalar code (the yaw's `sin_cos` is libm's, lane by lane), so every lane is bit
//! for bit the plant stepped alone. The Paper B bases of the group update together
//! in lanes too ([`RovLanes`]). The thrusters, allocation, disturbance draw and
//! records stay per episode: [`substeps_lanes`] interleaves them.

// Lane and state indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use pulp::Simd;

use super::control::{RovControlTerms, RovController};
use super::control_lanes::{RovInputs, RovLanes};
use super::plant::{PlantStep, RovPlant};
use super::RovState;
use crate::processes::pose_reference::RovRefPoint;
use crate::sim::simd::{axpy, F64x, Kernel, LaneOp, LANES, V};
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
    let mut base = {
        let mut controllers: [Option<&RovController>; LANES] = [None; LANES];
        for k in 0..n {
            controllers[k] = loops[k].base();
        }
        RovLanes::gather(&controllers)
    };
    let mut inputs = RovInputs::default();
    for _ in 0..substeps {
        let mut in_lanes = [false; LANES];
        if let Some(b) = base.as_mut() {
            inputs.clear_due();
            for k in 0..n {
                if !(live[k] && b.is_member(k)) {
                    continue;
                }
                in_lanes[k] = true;
                if let Some(target) = loops[k].base_target(&residuals[k]) {
                    let state = *loops[k].plant_mut().state();
                    if let Some(c) = loops[k].base() {
                        inputs.set(k, c, &state, &target);
                    }
                }
            }
            if inputs.any() {
                let terms = b.update(kernel, &inputs);
                for k in 0..n {
                    if inputs.is_due(k) {
                        loops[k].hold_terms(terms[k]);
                    }
                }
            }
        }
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
        for k in 0..n {
            if let Some(c) = loops[k].base_mut() {
                b.write_back(k, c);
            }
        }
    }
}

/// Each lane's model coefficients and physics step.
struct Coefficients {
    mass: [F64x; 4],
    linear: [F64x; 4],
    quadratic: [F64x; 4],
    /// m1 and m2 of the Coriolis terms, and whether they are on (1.0) or off (0.0).
    coriolis: F64x,
    dt: F64x,
}

impl Coefficients {
    /// Lanes past the plants given copy the first plant (their results are dropped).
    fn gather<'a>(plants: impl Iterator<Item = &'a RovPlant>) -> Self {
        let mut rows = [[0.0; 14]; LANES];
        let mut n = 0;
        for (row, p) in rows.iter_mut().zip(plants) {
            let c = p.model().params();
            row[..4].copy_from_slice(&c.mass);
            row[4..8].copy_from_slice(&c.linear_damping);
            row[8..12].copy_from_slice(&c.quadratic_damping);
            row[12] = f64::from(u8::from(c.coriolis));
            row[13] = p.dt();
            n += 1;
        }
        for l in n.max(1)..LANES {
            rows[l] = rows[0];
        }
        let col = |j: usize| F64x::from_fn(|l| rows[l][j]);
        Self {
            mass: std::array::from_fn(&col),
            linear: std::array::from_fn(|i| col(4 + i)),
            quadratic: std::array::from_fn(|i| col(8 + i)),
            coriolis: col(12),
            dt: col(13),
        }
    }
}

/// `integrate::rk4_step` of `RovModel::derivative`, lane by lane.
struct Rk4<'a> {
    x: [F64x; 8],
    force: [F64x; 4],
    c: &'a Coefficients,
}

/// One register of [`Coefficients`].
struct Coeffs<S: Simd> {
    mass: [V<S>; 4],
    linear: [V<S>; 4],
    quadratic: [V<S>; 4],
    coriolis: V<S>,
}

impl LaneOp for Rk4<'_> {
    type Output = [F64x; 8];

    #[inline(always)]
    fn run<S: Simd>(self, simd: S) -> [F64x; 8] {
        let Rk4 { x, force, c } = self;
        let mut next = [F64x::splat(0.0); 8];
        for ch in 0..V::<S>::CHUNKS {
            let zero = V::splat(simd, 0.0);
            let mut k = Coeffs {
                mass: [zero; 4],
                linear: [zero; 4],
                quadratic: [zero; 4],
                coriolis: V::load(simd, &c.coriolis, ch),
            };
            let mut f = [zero; 4];
            for i in 0..4 {
                k.mass[i] = V::load(simd, &c.mass[i], ch);
                k.linear[i] = V::load(simd, &c.linear[i], ch);
                k.quadratic[i] = V::load(simd, &c.quadratic[i], ch);
                f[i] = V::load(simd, &force[i], ch);
            }
            let mut xs = [zero; 8];
            for i in 0..8 {
                xs[i] = V::load(simd, &x[i], ch);
            }
            let h = V::load(simd, &c.dt, ch);
            let half = 0.5 * h;
            let k1 = derivative(&k, &xs, &f);
            let k2 = derivative(&k, &axpy(&xs, half, &k1), &f);
            let k3 = derivative(&k, &axpy(&xs, half, &k2), &f);
            let k4 = derivative(&k, &axpy(&xs, h, &k3), &f);
            let sixth = h / 6.0;
            for i in 0..8 {
                let out = xs[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                out.store(&mut next[i], ch);
            }
        }
        next
    }
}

/// `RovModel::derivative`: x' = J(psi) v, M v' = force - k(v) - h(v).
#[inline(always)]
fn derivative<S: Simd>(c: &Coeffs<S>, s: &[V<S>; 8], force: &[V<S>; 4]) -> [V<S>; 8] {
    let v = [s[4], s[5], s[6], s[7]];
    let (sn, cs) = s[3].sin_cos();
    let zero = V::splat(s[0].0, 0.0);
    let [m1, m2, _, _] = c.mass;
    let on = c.coriolis.gt(zero);
    let k = [
        on.select((-m2) * v[1] * v[3], zero),
        on.select(m1 * v[0] * v[3], zero),
        zero,
        on.select((m2 - m1) * v[0] * v[1], zero),
    ];
    let mut a = [zero; 4];
    for i in 0..4 {
        let h = c.linear[i] * v[i] + c.quadratic[i] * v[i] * v[i].abs();
        a[i] = (force[i] - k[i] - h) / c.mass[i];
    }
    [
        cs * v[0] - sn * v[1],
        sn * v[0] + cs * v[1],
        v[2],
        v[3],
        a[0],
        a[1],
        a[2],
        a[3],
    ]
}
