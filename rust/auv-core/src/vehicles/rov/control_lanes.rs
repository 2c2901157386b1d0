//! Paper B's SMC and AFSMC for up to [`LANES`] episodes at once (structure of
//! arrays): [`RovController::compute`] with the inertial-frame model
//! ([`InertialForm::of`](super::model::InertialForm::of)) and the adaptive TSK
//! compensator ([`AdaptiveTsk::step`](super::fuzzy::AdaptiveTsk::step)), written
//! lane-wise in the same operations and order as the scalar code, so every lane is
//! bit for bit the controller updated alone. The yaw's `sin_cos` and the yaw-error
//! wrap are libm's, lane by lane. The TSK parameters and memberships live here for
//! a whole agent step: [`RovLanes::gather`] copies them in, [`RovLanes::write_back`]
//! returns them.

// Lane, channel and rule indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use super::control::{RovBaseController, RovControlTerms, RovController};
use super::fuzzy::{check_centers, MAX_SETS};
use super::model::{wrap_angle, RovState};
use crate::processes::pose_reference::RovRefPoint;
use crate::sim::real::Real;
use crate::sim::simd::{F64x, Kernel, LaneOp, LANES, V};

/// What makes two controllers steppable together: the same kind and TSK size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Shape {
    kind: RovBaseController,
    /// Sets of each channel's TSK compensator (AFSMC).
    sets: Option<usize>,
}

impl Shape {
    /// `None` for a controller the lane buffers cannot hold (a hand-edited state).
    fn of(c: &RovController) -> Option<Self> {
        let sets = match &c.fuzzy {
            None => None,
            Some(f) => {
                // The lane memberships assume what the configuration checks: 2 to
                // MAX_SETS finite, strictly ascending centres.
                let n = f[0].centers.len();
                let fits = f.iter().all(|t| {
                    t.centers.len() == n
                        && t.d_hat.len() == n
                        && t.psi.len() == n
                        && check_centers("centers", &t.centers).is_ok()
                });
                if !(fits && (2..=MAX_SETS).contains(&n)) {
                    return None;
                }
                Some(n)
            }
        };
        Some(Self { kind: c.kind, sets })
    }
}

/// Each channel's TSK compensator, per lane.
#[derive(Debug, Clone)]
struct Tsk {
    centers: [[F64x; MAX_SETS]; 4],
    gamma: [F64x; 4],
    d_hat: [[F64x; MAX_SETS]; 4],
    psi: [[F64x; MAX_SETS]; 4],
}

/// Up to [`LANES`] controllers of one shape, gathered.
#[derive(Debug, Clone)]
pub struct RovLanes {
    members: [bool; LANES],
    shape: Shape,
    /// The design model: mass, linear and quadratic damping, Coriolis on (1.0).
    mass: [F64x; 4],
    linear: [F64x; 4],
    quadratic: [F64x; 4],
    coriolis: F64x,
    g: [F64x; 4],
    phi: [F64x; 4],
    eta: [F64x; 4],
    p_gain: F64x,
    p_offset: [F64x; 4],
    /// Whether the yaw error is wrapped (1.0).
    wrap_yaw: F64x,
    dt: F64x,
    tsk: Option<Tsk>,
}

/// One update's measurements: lane `l` updates where its due mask is set.
#[derive(Debug, Clone, Default)]
pub struct RovInputs {
    due: [bool; LANES],
    due_mask: F64x,
    state: [F64x; 8],
    pose: [F64x; 4],
    velocity: [F64x; 4],
    acceleration: [F64x; 4],
    lambda: [F64x; 4],
    switching: [F64x; 4],
    /// Channels whose adaptive law holds still (1.0).
    frozen: [F64x; 4],
}

impl RovInputs {
    /// Lane `l` updates `c` for `state` tracking `target`.
    pub fn set(&mut self, l: usize, c: &RovController, state: &RovState, target: &RovRefPoint) {
        let Some(due) = self.due.get_mut(l) else {
            return;
        };
        *due = true;
        self.due_mask.0[l] = 1.0;
        for i in 0..8 {
            self.state[i].0[l] = state[i];
        }
        for i in 0..4 {
            self.pose[i].0[l] = target.pose[i];
            self.velocity[i].0[l] = target.velocity[i];
            self.acceleration[i].0[l] = target.acceleration[i];
            self.lambda[i].0[l] = c.lambda[i];
            self.switching[i].0[l] = c.switching_scale[i];
            self.frozen[i].0[l] = if c.anti_windup && c.saturated[i] { 1.0 } else { 0.0 };
        }
    }

    /// Whether lane `l` updates.
    pub fn is_due(&self, l: usize) -> bool {
        self.due.get(l).copied().unwrap_or(false)
    }

    /// Whether any lane updates.
    pub fn any(&self) -> bool {
        self.due.contains(&true)
    }

    /// No lane updates (the other inputs stay: lanes that are not due are dropped).
    pub fn clear_due(&mut self) {
        (self.due, self.due_mask) = ([false; LANES], F64x::splat(0.0));
    }
}

/// The terms of one update, per lane.
struct LaneTerms {
    total: [F64x; 4],
    model: [F64x; 4],
    fuzzy: [F64x; 4],
    switching: [F64x; 4],
    gain: [F64x; 4],
    s: [F64x; 4],
}

impl RovLanes {
    /// The controllers of the first lane's shape; `None` without any controller.
    /// Lanes of another shape (or none) are not members: they update alone.
    pub fn gather(controllers: &[Option<&RovController>; LANES]) -> Option<Self> {
        let (first, shape) = controllers
            .iter()
            .flatten()
            .find_map(|c| Shape::of(c).map(|s| (*c, s)))?;
        let members: [bool; LANES] =
            std::array::from_fn(|l| controllers[l].is_some_and(|c| Shape::of(c) == Some(shape)));
        // Lanes that are not members compute on the first member's values (dropped).
        let at = |l: usize| -> &RovController {
            match controllers[l] {
                Some(c) if members[l] => c,
                _ => first,
            }
        };
        let lanes = |f: &dyn Fn(&RovController) -> f64| F64x::from_fn(|l| f(at(l)));
        let per_dof =
            |f: &dyn Fn(&RovController, usize) -> f64| -> [F64x; 4] { std::array::from_fn(|i| lanes(&|c| f(c, i))) };
        let tsk = shape.sets.map(|n| {
            let get = |f: &dyn Fn(&super::fuzzy::AdaptiveTsk) -> &[f64], i: usize, j: usize| {
                F64x::from_fn(|l| {
                    at(l)
                        .fuzzy
                        .as_ref()
                        .and_then(|t| f(&t[i]).get(j).copied())
                        .unwrap_or(0.0)
                })
            };
            let table = |f: &dyn Fn(&super::fuzzy::AdaptiveTsk) -> &[f64]| -> [[F64x; MAX_SETS]; 4] {
                std::array::from_fn(|i| std::array::from_fn(|j| if j < n { get(f, i, j) } else { F64x::splat(0.0) }))
            };
            Tsk {
                centers: table(&|t| &t.centers),
                gamma: per_dof(&|c, i| c.fuzzy.as_ref().map_or(0.0, |t| t[i].gamma)),
                d_hat: table(&|t| &t.d_hat),
                psi: table(&|t| &t.psi),
            }
        });
        Some(Self {
            members,
            shape,
            mass: per_dof(&|c, i| c.est.mass[i]),
            linear: per_dof(&|c, i| c.est.linear_damping[i]),
            quadratic: per_dof(&|c, i| c.est.quadratic_damping[i]),
            coriolis: lanes(&|c| f64::from(u8::from(c.est.coriolis))),
            g: per_dof(&|c, i| c.g[i]),
            phi: per_dof(&|c, i| c.phi[i]),
            eta: per_dof(&|c, i| c.eta[i]),
            p_gain: lanes(&|c| c.p_gain),
            p_offset: per_dof(&|c, i| c.p_offset[i]),
            wrap_yaw: lanes(&|c| f64::from(u8::from(c.wrap_yaw))),
            dt: lanes(&|c| c.dt),
            tsk,
        })
    }

    /// Whether lane `l` is stepped here.
    pub fn is_member(&self, l: usize) -> bool {
        self.members.get(l).copied().unwrap_or(false)
    }

    /// One update of every due lane: each one's terms (those of other lanes are
    /// meaningless), and its TSK parameters advanced.
    pub fn update(&mut self, kernel: &Kernel, inputs: &RovInputs) -> [RovControlTerms; LANES] {
        let t = kernel.run(Update { c: self, x: inputs });
        let lane = |v: &[F64x; 4], l: usize| std::array::from_fn(|i| v[i].0[l]);
        std::array::from_fn(|l| RovControlTerms {
            total: lane(&t.total, l),
            model: lane(&t.model, l),
            fuzzy: lane(&t.fuzzy, l),
            switching: lane(&t.switching, l),
            gain: lane(&t.gain, l),
            s: lane(&t.s, l),
        })
    }

    /// Returns lane `l`'s TSK parameters and memberships to its controller `c`.
    pub fn write_back(&self, l: usize, c: &mut RovController) {
        if !self.is_member(l) || l >= LANES {
            return;
        }
        if let (Some(t), Some(f)) = (&self.tsk, c.fuzzy.as_mut()) {
            for i in 0..4 {
                for (j, d) in f[i].d_hat.iter_mut().enumerate().take(MAX_SETS) {
                    *d = t.d_hat[i][j].0[l];
                }
                for (j, p) in f[i].psi.iter_mut().enumerate().take(MAX_SETS) {
                    *p = t.psi[i][j].0[l];
                }
            }
        }
    }
}

struct Update<'a> {
    c: &'a mut RovLanes,
    x: &'a RovInputs,
}

impl LaneOp for Update<'_> {
    type Output = LaneTerms;

    #[inline(always)]
    fn run<S: pulp::Simd>(self, simd: S) -> LaneTerms {
        let (c, x) = (self.c, self.x);
        let zeros = [F64x::splat(0.0); 4];
        let mut out = LaneTerms {
            total: zeros,
            model: zeros,
            fuzzy: zeros,
            switching: zeros,
            gain: zeros,
            s: zeros,
        };
        let sets = c.shape.sets.unwrap_or(0).min(MAX_SETS);
        for ch in 0..V::<S>::CHUNKS {
            macro_rules! ld {
                ($v:expr) => {
                    V::load(simd, &$v, ch)
                };
            }
            let (zero, one) = (V::splat(simd, 0.0), V::splat(simd, 1.0));
            let due = ld!(x.due_mask).gt(zero);
            let mut st = [zero; 8];
            for i in 0..8 {
                st[i] = ld!(x.state[i]);
            }
            let psi = st[3];
            let v = [st[4], st[5], st[6], st[7]];
            let (s, co) = psi.sin_cos();
            // body_to_inertial(psi, v)
            let x_dot = [co * v[0] - s * v[1], s * v[0] + co * v[1], v[2], v[3]];
            // InertialForm::of(est, psi, v)
            let m: [V<S>; 4] = [ld!(c.mass[0]), ld!(c.mass[1]), ld!(c.mass[2]), ld!(c.mass[3])];
            let r = v[3];
            let jdot_t_xd = [
                r * ((-s) * x_dot[0] + co * x_dot[1]),
                r * ((-co) * x_dot[0] - s * x_dot[1]),
                zero,
                zero,
            ];
            let on = ld!(c.coriolis).gt(zero);
            let k = [
                on.select((-m[1]) * v[1] * v[3], zero),
                on.select(m[0] * v[0] * v[3], zero),
                zero,
                on.select((m[1] - m[0]) * v[0] * v[1], zero),
            ];
            let mut inner = [zero; 4];
            let mut damp = [zero; 4];
            for i in 0..4 {
                inner[i] = k[i] + m[i] * jdot_t_xd[i];
                damp[i] = ld!(c.linear[i]) * v[i] + ld!(c.quadratic[i]) * v[i] * v[i].abs();
            }
            let mass = [m[0] * co * co + m[1] * s * s, m[0] * s * s + m[1] * co * co, m[2], m[3]];
            let coriolis = [
                co * inner[0] - s * inner[1],
                s * inner[0] + co * inner[1],
                inner[2],
                inner[3],
            ];
            let damping = [co * damp[0] - s * damp[1], s * damp[0] + co * damp[1], damp[2], damp[3]];
            let dt = ld!(c.dt);
            for i in 0..4 {
                let mut e = st[i] - ld!(x.pose[i]);
                if i == 3 {
                    e = ld!(c.wrap_yaw).gt(zero).select(e.map_lanes(wrap_angle), e);
                }
                let e_dot = x_dot[i] - ld!(x.velocity[i]);
                let lambda = ld!(x.lambda[i]);
                let s_i = e_dot + lambda * e;
                let a = ld!(x.acceleration[i]) - lambda * e_dot;
                let (k_hat, h_hat, m_hat) = (coriolis[i], damping[i], mass[i]);
                let d_hat = match c.tsk.as_mut() {
                    Some(t) => tsk_step(simd, ch, t, i, sets, s_i, dt, ld!(x.frozen[i]), due),
                    None => zero,
                };
                let p = ld!(c.p_gain) * (k_hat.abs() + h_hat.abs()) + ld!(c.p_offset[i]);
                let g = ld!(c.g[i]);
                let gain =
                    (p + ld!(c.eta[i]) * g * m_hat + d_hat.abs() + m_hat * (g - one) * a.abs()) * ld!(x.switching[i]);
                let model = k_hat + h_hat + m_hat * a;
                let switching = (-gain) * (s_i / ld!(c.phi[i])).clamp(-one, one);
                (model + d_hat + switching).store(&mut out.total[i], ch);
                model.store(&mut out.model[i], ch);
                d_hat.store(&mut out.fuzzy[i], ch);
                switching.store(&mut out.switching[i], ch);
                gain.store(&mut out.gain[i], ch);
                s_i.store(&mut out.s[i], ch);
            }
        }
        out
    }
}

/// `AdaptiveTsk::step` of channel `i` in register `chunk` (its memberships, output
/// and, where due, finite and not frozen, the adaptation), as written in `fuzzy.rs`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn tsk_step<S: pulp::Simd>(
    simd: S,
    chunk: usize,
    t: &mut Tsk,
    i: usize,
    sets: usize,
    s: V<S>,
    dt: V<S>,
    frozen: V<S>,
    due: crate::sim::simd::Mask<S>,
) -> V<S> {
    let (zero, one) = (V::splat(simd, 0.0), V::splat(simd, 1.0));
    let inf = V::splat(simd, f64::INFINITY);
    let n = sets.max(2);
    // No closures in lane code: one not inlined loses the dispatched instruction set.
    let mut c = [zero; MAX_SETS];
    for j in 0..MAX_SETS {
        c[j] = V::load(simd, &t.centers[i][j], chunk);
    }
    let (first, last) = (c[0], c[n - 1]);
    // `memberships`: s <= first: the first set; s >= last: the last; between, the
    // window [c_k, c_k+1) holding s splits 1 between its two sets; NaN: none.
    let finite_or_inf = s.lt(inf).select(one, s.gt(-inf).select(one, zero));
    let below = s.gt(first).select(zero, finite_or_inf);
    let above = s.lt(last).select(zero, finite_or_inf);
    // The window: the last k with c_k <= s (centres ascend), and its ends.
    let (mut window, mut a, mut b) = (zero, c[0], c[1]);
    for k in 1..n - 1 {
        let inside = s.lt(c[k]);
        window = inside.select(window, V::splat(simd, k as f64));
        a = inside.select(a, c[k]);
        b = inside.select(b, c[k + 1]);
    }
    let left = (b - s) / (b - a);
    let interior = s.gt(first).select(s.lt(last).select(one, zero), zero);
    let mut out = V::splat(simd, -0.0);
    let mut psi = [zero; MAX_SETS];
    for j in 0..n {
        let at = window - V::splat(simd, j as f64);
        let after = window - V::splat(simd, j as f64 - 1.0);
        let split = at.select_zero(left, after.select_zero(one - left, zero));
        let edge = if j == 0 {
            below
        } else if j == n - 1 {
            above
        } else {
            zero
        };
        psi[j] = interior.select_zero(edge, split);
        out = out + V::load(simd, &t.d_hat[i][j], chunk) * psi[j];
    }
    // Adapt where the update is due, s is finite and the channel is not frozen.
    let finite = s.lt(inf).select(s.gt(-inf).select(one, zero), zero);
    let adapt = frozen.gt(zero).select(zero, finite);
    let gamma = V::load(simd, &t.gamma[i], chunk);
    for j in 0..n {
        let d = V::load(simd, &t.d_hat[i][j], chunk);
        let adapted = adapt.select_zero(d, d - gamma * s * psi[j] * dt);
        due.select(adapted, d).store(&mut t.d_hat[i][j], chunk);
        let p = V::load(simd, &t.psi[i][j], chunk);
        due.select(psi[j], p).store(&mut t.psi[i][j], chunk);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicles::rov::{RovControllerConfig, RovParams};

    fn controller(kind: RovBaseController, centers: Vec<f64>) -> RovController {
        let cfg = RovControllerConfig {
            centers,
            ..RovControllerConfig::default()
        };
        RovController::new(kind, &cfg, &RovParams::default()).unwrap()
    }

    /// Lane `l`'s state and target at update `step`: sliding variables from well
    /// inside the fuzzy sets to far beyond them, exactly at a centre, and NaN.
    fn case(l: usize, step: usize) -> (RovState, RovRefPoint) {
        let t = step as f64 * 2e-3;
        let big = [0.0, 0.5, 2.0, 10.0, -40.0, 0.3, -3.0, 1.0][l];
        let mut state = [
            big * (t * 3.0).sin(),
            0.2 * l as f64 - 0.5,
            0.1 * (t + l as f64).cos(),
            4.0 * (t * 2.0 + l as f64).sin(),
            0.3,
            -0.2 * big,
            0.05,
            0.1 * l as f64,
        ];
        if l == 7 {
            // Large depth errors adapt the outer sets; then NaN (the last update too).
            state[2] = if step % 9 == 2 {
                f64::NAN
            } else {
                -5.0 * (t * 3.0).sin().abs()
            };
        }
        let target = RovRefPoint {
            pose: [0.0, 0.0, 0.0, 0.5],
            velocity: [0.0; 4],
            acceleration: [0.01, 0.0, -0.02, 0.0],
        };
        (state, target)
    }

    #[test]
    fn members_update_as_the_scalar_controller_and_others_are_left_alone() {
        // Lanes 0-4 and 6: AFSMC on the paper's 7 sets (members); lane 5: another set
        // count; lane 7: 7 sets with a NaN depth now and then (s = NaN on one channel).
        let paper = RovControllerConfig::default().centers;
        let mut lanes: Vec<RovController> = (0..LANES)
            .map(|l| {
                let centers = if l == 5 { vec![-1.0, 0.0, 1.0] } else { paper.clone() };
                controller(RovBaseController::Afsmc, centers)
            })
            .collect();
        lanes[3].schedule_gains([1.5, 0.5, 1.0, 2.0], [1.0, 0.7, 1.3, 1.0]);
        lanes[6].wrap_yaw = false;
        lanes[4].anti_windup = false;
        let mut scalar = lanes.clone();
        let refs: [Option<&RovController>; LANES] = std::array::from_fn(|l| lanes.get(l));
        let mut group = RovLanes::gather(&refs).unwrap();
        assert_eq!(
            (0..LANES).map(|l| group.is_member(l)).collect::<Vec<_>>(),
            [true, true, true, true, true, false, true, true]
        );
        for step in 0..300 {
            let mut inputs = RovInputs::default();
            let mut expected = [None; LANES];
            for l in [0, 1, 2, 3, 4, 6, 7] {
                // Lane 2 skips every third update (not due).
                if l == 2 && step % 3 == 1 {
                    continue;
                }
                let (state, target) = case(l, step);
                let saturated = [step % 7 == l, false, step % 5 == 0, l == 4];
                scalar[l].set_saturated(saturated);
                lanes[l].set_saturated(saturated);
                inputs.set(l, &lanes[l], &state, &target);
                expected[l] = Some(scalar[l].compute(&state, &target));
            }
            let terms = group.update(&Kernel::detect(), &inputs);
            for l in 0..LANES {
                if let Some(want) = expected[l] {
                    let bits = |t: &RovControlTerms| format!("{:?}", t.total.map(f64::to_bits));
                    assert_eq!(bits(&terms[l]), bits(&want), "lane {l}, step {step}");
                    assert_eq!(format!("{:?}", terms[l]), format!("{want:?}"), "lane {l}, step {step}");
                }
            }
        }
        let before = serde_json::to_string(&lanes[5]).unwrap();
        for (l, c) in lanes.iter_mut().enumerate() {
            group.write_back(l, c);
        }
        for l in [0, 1, 2, 3, 4, 6, 7] {
            assert_eq!(
                serde_json::to_string(&lanes[l]).unwrap(),
                serde_json::to_string(&scalar[l]).unwrap(),
                "lane {l}"
            );
        }
        assert_eq!(
            serde_json::to_string(&lanes[5]).unwrap(),
            before,
            "a non-member is left alone"
        );
    }

    #[test]
    fn the_boundary_layer_smc_has_no_fuzzy_term_in_lanes() {
        let mut lanes: Vec<RovController> = (0..3)
            .map(|_| controller(RovBaseController::Smc, RovControllerConfig::default().centers))
            .collect();
        let mut scalar = lanes.clone();
        let refs: [Option<&RovController>; LANES] = std::array::from_fn(|l| lanes.get(l));
        let mut group = RovLanes::gather(&refs).unwrap();
        for step in 0..50 {
            let mut inputs = RovInputs::default();
            for l in 0..3 {
                let (state, target) = case(l, step);
                inputs.set(l, &lanes[l], &state, &target);
            }
            let terms = group.update(&Kernel::detect(), &inputs);
            for l in 0..3 {
                let (state, target) = case(l, step);
                let want = scalar[l].compute(&state, &target);
                assert_eq!(format!("{:?}", terms[l]), format!("{want:?}"));
                assert_eq!(terms[l].fuzzy, [0.0; 4]);
            }
        }
        for (l, c) in lanes.iter_mut().enumerate() {
            group.write_back(l, c);
        }
    }
}
