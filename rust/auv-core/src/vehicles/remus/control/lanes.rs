//! Paper A's controllers for up to [`LANES`] episodes at once (structure of
//! arrays): [`PaperAController::compute`] with its trajectory compensator, fuzzy
//! basis, computed torque, dead-zone compensator and the oracle's inverse, written
//! lane-wise in the same operations and order as the scalar code (nalgebra's
//! products included: `(A x)_i = (A_i0 x_0 + A_i1 x_1) + A_i2 x_2`). `exp` is the
//! lane port of libm's ([`LaneExp`]) or libm's itself lane by lane, and `sin_cos`
//! is libm's ([`V::sin_cos`]), so every lane is bit for bit the controller updated alone. The adaptive and filter states live here for a whole
//! agent step: [`PaperALanes::gather`] copies them in, [`PaperALanes::write_back`]
//! returns them.

// Lane, channel and rule indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use super::paper_a::{BaseController, ControlTerms, DepthTarget, PaperAController};
use crate::sim::lane_exp::LaneExp;
use crate::sim::real::Real;
use crate::sim::simd::{F64x, Kernel, LaneOp, Mask, LANES, V};
use crate::vehicles::remus::RemusState;

/// What makes two controllers steppable together: the same terms, the same grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Shape {
    kind: BaseController,
    /// Sets per input of the trajectory compensator's grid.
    grid: Option<(usize, usize)>,
    /// The dead-zone compensator, with its `channelwise` option.
    dzc: Option<bool>,
    oracle: bool,
}

/// At most [`MAX_SETS`] sets per input of the trajectory compensator's grid (what
/// the configuration allows), with one parameter and one basis value per rule: the
/// lane kernel's fixed-size buffers, and finite, ascending centres. A controller
/// restored from a hand-edited state may break this; it then updates alone.
fn fits(c: &PaperAController) -> bool {
    c.aftc.as_ref().is_none_or(|a| {
        let (n1, n2) = (a.grid.centers[0].len(), a.grid.centers[1].len());
        // The lane clamp assumes what the configuration checks: finite, ascending centres.
        let ascending = |c: &[f64]| c.iter().all(|v| v.is_finite()) && c.windows(2).all(|w| w[0] < w[1]);
        n1 <= MAX_SETS
            && n2 <= MAX_SETS
            && a.theta.len() == n1 * n2
            && a.xi.len() == n1 * n2
            && a.grid.centers.iter().all(|c| ascending(c))
    })
}

/// The most sets per input the lane kernel holds (the configuration's limit).
const MAX_SETS: usize = 15;

impl Shape {
    fn of(c: &PaperAController) -> Self {
        Self {
            kind: c.kind,
            grid: c
                .aftc
                .as_ref()
                .map(|a| (a.grid.centers[0].len(), a.grid.centers[1].len())),
            dzc: c.dzc.as_ref().map(|d| d.channelwise),
            oracle: c.inverse.is_some(),
        }
    }
}

/// The trajectory compensator's constants and states, per lane.
#[derive(Debug, Clone)]
struct Trajectory {
    centers: [Vec<F64x>; 2],
    lo: [F64x; 2],
    hi: [F64x; 2],
    sigma: [F64x; 2],
    gamma: F64x,
    kp: F64x,
    kv: F64x,
    pb: [F64x; 2],
    theta: Vec<F64x>,
    xi: Vec<F64x>,
    y: F64x,
    y_dot: F64x,
}

/// The dead-zone compensator's constants and estimates, per lane.
#[derive(Debug, Clone)]
struct DeadZone {
    gamma: F64x,
    kappa: F64x,
    sigma: F64x,
    pb: [[F64x; 2]; 3],
    b_plus: [F64x; 3],
    b_minus: [F64x; 3],
}

/// Up to [`LANES`] controllers of one shape, gathered.
#[derive(Debug, Clone)]
pub struct PaperALanes {
    members: [bool; LANES],
    shape: Shape,
    dt: F64x,
    pitch_ref: F64x,
    /// M and M^-1 of each controller's model, row-major.
    mass: [F64x; 9],
    mass_inv: [F64x; 9],
    /// x_uu, z_ww, z_qq, z_uw, z_uq, m_ww, m_qq, m_uw, m_uq of each model.
    damping: [F64x; 9],
    trajectory: Option<Trajectory>,
    dead_zone: Option<DeadZone>,
    /// The oracle's true (b-, b+) per channel.
    inverse: [[F64x; 3]; 2],
    /// How `exp` is evaluated (libm's bits either way).
    exp: LaneExp,
}

/// One update's measurements: lane `l` updates where `due[l]` is set.
#[derive(Debug, Clone, Default)]
pub struct LaneInputs {
    due: [bool; LANES],
    /// `due` as lanes of 1.0 and 0.0.
    due_mask: F64x,
    state: [F64x; 6],
    /// x_d, x_d', z_d, z_d', z_d''.
    target: [F64x; 5],
    kp: [F64x; 3],
    kv: [F64x; 3],
    /// Channels whose adaptive law holds still (1.0).
    frozen: [F64x; 3],
}

impl LaneInputs {
    /// Lane `l` updates `c` for `state` tracking `target`.
    pub fn set(&mut self, l: usize, c: &PaperAController, state: &RemusState, target: &DepthTarget) {
        if l >= LANES {
            return;
        }
        self.set_due(l, c, target);
        for i in 0..6 {
            self.state[i].0[l] = state[i];
        }
        for i in 0..3 {
            self.frozen[i].0[l] = if c.anti_windup && c.saturated[i] { 1.0 } else { 0.0 };
        }
    }

    /// Lane `l` updates `c` tracking `target`; its state and frozen channels come
    /// from [`LaneInputs::set_lanes`].
    pub fn set_due(&mut self, l: usize, c: &PaperAController, target: &DepthTarget) {
        let Some(due) = self.due.get_mut(l) else {
            return;
        };
        *due = true;
        self.due_mask.0[l] = 1.0;
        let t = [target.x, target.x_dot, target.z, target.z_dot, target.z_ddot];
        for i in 0..5 {
            self.target[i].0[l] = t[i];
        }
        for i in 0..3 {
            self.kp[i].0[l] = c.kp[i];
            self.kv[i].0[l] = c.kv[i];
        }
    }

    /// Every lane's state, and the channels whose adaptive law holds still (1.0:
    /// anti-windup on and saturated at the previous physics step).
    pub fn set_lanes(&mut self, state: &[F64x; 6], frozen: &[F64x; 3]) {
        (self.state, self.frozen) = (*state, *frozen);
    }

    /// No lane updates (the other inputs stay: lanes that are not due are dropped).
    pub fn clear_due(&mut self) {
        (self.due, self.due_mask) = ([false; LANES], F64x::splat(0.0));
    }

    /// Lanes that update, as 1.0 and 0.0.
    pub fn due_mask(&self) -> &F64x {
        &self.due_mask
    }

    /// Whether lane `l` updates.
    pub fn is_due(&self, l: usize) -> bool {
        self.due.get(l).copied().unwrap_or(false)
    }

    /// Whether any lane updates.
    pub fn any(&self) -> bool {
        self.due.contains(&true)
    }
}

impl PaperALanes {
    /// The controllers of the first lane's shape; `None` without any controller.
    /// Lanes of another shape (or none) are not members: they update alone.
    pub fn gather(controllers: &[Option<&PaperAController>; LANES]) -> Option<Self> {
        let first = controllers.iter().flatten().next()?;
        let shape = Shape::of(first);
        let members: [bool; LANES] =
            std::array::from_fn(|l| controllers[l].is_some_and(|c| Shape::of(c) == shape && fits(c)));
        if !members.contains(&true) {
            return None;
        }
        // Lanes that are not members compute on the first member's values (dropped).
        let at = |l: usize| -> &PaperAController {
            match controllers[l] {
                Some(c) if members[l] => c,
                _ => first,
            }
        };
        let lanes = |f: &dyn Fn(&PaperAController) -> f64| F64x::from_fn(|l| f(at(l)));
        let mass = std::array::from_fn(|k| lanes(&|c| c.model.mass_matrix()[(k / 3, k % 3)]));
        let mass_inv = std::array::from_fn(|k| lanes(&|c| c.model.mass_inverse()[(k / 3, k % 3)]));
        let damping = std::array::from_fn(|k| {
            lanes(&|c| {
                let p = c.model.params();
                [p.x_uu, p.z_ww, p.z_qq, p.z_uw, p.z_uq, p.m_ww, p.m_qq, p.m_uw, p.m_uq][k]
            })
        });
        let trajectory = shape.grid.map(|(n1, n2)| {
            let a = |l: usize| at(l).aftc.as_ref();
            let get = |f: &dyn Fn(&super::trajectory_compensator::TrajectoryCompensator) -> f64| {
                F64x::from_fn(|l| a(l).map_or(0.0, f))
            };
            let centers = [n1, n2].map(|n| (0..n).collect::<Vec<_>>());
            Trajectory {
                centers: [0, 1].map(|k| centers[k].iter().map(|&i| get(&|t| t.grid.centers[k][i])).collect()),
                lo: [0, 1].map(|k| get(&|t| t.grid.centers[k].first().copied().unwrap_or(0.0))),
                hi: [0, 1].map(|k| get(&|t| t.grid.centers[k].last().copied().unwrap_or(0.0))),
                sigma: [0, 1].map(|k| get(&|t| t.grid.sigma[k])),
                gamma: get(&|t| t.gamma),
                kp: get(&|t| t.kp),
                kv: get(&|t| t.kv),
                pb: [0, 1].map(|k| get(&|t| t.pb[k])),
                theta: (0..n1 * n2).map(|i| get(&|t| t.theta[i])).collect(),
                xi: (0..n1 * n2).map(|i| get(&|t| t.xi[i])).collect(),
                y: get(&|t| t.y),
                y_dot: get(&|t| t.y_dot),
            }
        });
        let dead_zone = shape.dzc.map(|_| {
            let get = |f: &dyn Fn(&super::dead_zone_compensator::DeadZoneCompensator) -> f64| {
                F64x::from_fn(|l| at(l).dzc.as_ref().map_or(0.0, f))
            };
            DeadZone {
                gamma: get(&|d| d.gamma),
                kappa: get(&|d| d.kappa),
                sigma: get(&|d| d.sigma_dz),
                pb: std::array::from_fn(|j| [get(&|d| d.pb[j][0]), get(&|d| d.pb[j][1])]),
                b_plus: std::array::from_fn(|i| get(&|d| d.b_plus[i])),
                b_minus: std::array::from_fn(|i| get(&|d| d.b_minus[i])),
            }
        });
        let inverse = [0, 1].map(|side| {
            std::array::from_fn(|i| {
                lanes(&|c| {
                    c.inverse
                        .map_or(0.0, |(minus, plus)| if side == 0 { minus[i] } else { plus[i] })
                })
            })
        });
        Some(Self {
            members,
            shape,
            dt: lanes(&|c| c.dt),
            pitch_ref: lanes(&|c| c.pitch_ref),
            mass,
            mass_inv,
            damping,
            trajectory,
            dead_zone,
            inverse,
            exp: LaneExp::detect(),
        })
    }

    /// Whether lane `l` is stepped here.
    pub fn is_member(&self, l: usize) -> bool {
        self.members.get(l).copied().unwrap_or(false)
    }

    /// One update of every due lane: each one's terms (those of other lanes are
    /// meaningless), and its adaptive and filter states advanced.
    pub fn update(&mut self, kernel: &Kernel, inputs: &LaneInputs) -> [ControlTerms; LANES] {
        let out = kernel.run(Update { c: self, x: inputs });
        std::array::from_fn(|l| out.terms(l))
    }

    /// [`PaperALanes::update`] inside a lane kernel, with its terms in lanes.
    #[inline(always)]
    pub fn update_in<S: pulp::Simd>(&mut self, simd: S, inputs: &LaneInputs) -> LaneTerms {
        Update { c: self, x: inputs }.run(simd)
    }

    /// Returns lane `l`'s adaptive and filter states to its controller `c`.
    pub fn write_back(&self, l: usize, c: &mut PaperAController) {
        if !self.is_member(l) {
            return;
        }
        if let (Some(t), Some(a)) = (&self.trajectory, c.aftc.as_mut()) {
            for (dst, src) in a.theta.iter_mut().zip(&t.theta) {
                *dst = src.0[l];
            }
            for (dst, src) in a.xi.iter_mut().zip(&t.xi) {
                *dst = src.0[l];
            }
            (a.y, a.y_dot) = (t.y.0[l], t.y_dot.0[l]);
        }
        if let (Some(d), Some(z)) = (&self.dead_zone, c.dzc.as_mut()) {
            for i in 0..3 {
                (z.b_plus[i], z.b_minus[i]) = (d.b_plus[i].0[l], d.b_minus[i].0[l]);
            }
        }
    }
}

/// The terms of one update, per lane ([`ControlTerms`] of each).
#[derive(Debug, Clone, Copy, Default)]
pub struct LaneTerms {
    /// The command.
    pub total: [F64x; 3],
    computed_torque: [F64x; 3],
    y_f: F64x,
    tau_f: [F64x; 3],
    b_minus: [F64x; 3],
    b_plus: [F64x; 3],
}

impl LaneTerms {
    /// `terms` in lane `l`.
    pub fn set(&mut self, l: usize, terms: &ControlTerms) {
        if l >= LANES {
            return;
        }
        for i in 0..3 {
            self.total[i].0[l] = terms.total[i];
            self.computed_torque[i].0[l] = terms.computed_torque[i];
            self.tau_f[i].0[l] = terms.tau_f[i];
            self.b_minus[i].0[l] = terms.b_minus_hat[i];
            self.b_plus[i].0[l] = terms.b_plus_hat[i];
        }
        self.y_f.0[l] = terms.y_f;
    }

    /// Lane `l`'s terms.
    pub fn terms(&self, l: usize) -> ControlTerms {
        let l = l.min(LANES - 1);
        ControlTerms {
            total: std::array::from_fn(|i| self.total[i].0[l]),
            computed_torque: std::array::from_fn(|i| self.computed_torque[i].0[l]),
            y_f: self.y_f.0[l],
            tau_f: std::array::from_fn(|i| self.tau_f[i].0[l]),
            b_minus_hat: std::array::from_fn(|i| self.b_minus[i].0[l]),
            b_plus_hat: std::array::from_fn(|i| self.b_plus[i].0[l]),
        }
    }

    /// Takes `new`'s terms in the lanes of register `chunk` where `due` is set (1.0).
    #[inline(always)]
    pub fn take_where<S: pulp::Simd>(&mut self, simd: S, chunk: usize, due: &F64x, new: &LaneTerms) {
        // No closures in lane code: one not inlined loses the dispatched instruction set.
        let due = V::load(simd, due, chunk);
        for i in 0..3 {
            take(simd, chunk, due, &mut self.total[i], &new.total[i]);
            take(simd, chunk, due, &mut self.computed_torque[i], &new.computed_torque[i]);
            take(simd, chunk, due, &mut self.tau_f[i], &new.tau_f[i]);
            take(simd, chunk, due, &mut self.b_minus[i], &new.b_minus[i]);
            take(simd, chunk, due, &mut self.b_plus[i], &new.b_plus[i]);
        }
        take(simd, chunk, due, &mut self.y_f, &new.y_f);
    }
}

/// `keep` takes `new` in the lanes of register `chunk` where `due` is not zero.
#[inline(always)]
fn take<S: pulp::Simd>(simd: S, chunk: usize, due: V<S>, keep: &mut F64x, new: &F64x) {
    due.select_zero(V::load(simd, keep, chunk), V::load(simd, new, chunk))
        .store(keep, chunk);
}

struct Update<'a> {
    c: &'a mut PaperALanes,
    x: &'a LaneInputs,
}

impl LaneOp for Update<'_> {
    type Output = LaneTerms;

    #[inline(always)]
    fn run<S: pulp::Simd>(self, simd: S) -> LaneTerms {
        let (c, x) = (self.c, self.x);
        let zeros = F64x::splat(0.0);
        let mut out = LaneTerms {
            total: [zeros; 3],
            computed_torque: [zeros; 3],
            y_f: zeros,
            tau_f: [zeros; 3],
            b_minus: [zeros; 3],
            b_plus: [zeros; 3],
        };
        let (due, state, target) = (&x.due_mask, &x.state, &x.target);
        let (kp, kv, frozen) = (&x.kp, &x.kv, &x.frozen);
        for ch in 0..V::<S>::CHUNKS {
            macro_rules! ld {
                ($v:expr) => {
                    V::load(simd, &$v, ch)
                };
            }
            let (zero, one) = (V::splat(simd, 0.0), V::splat(simd, 1.0));
            let updates: Mask<S> = ld!(*due).gt(zero);
            let st: [V<S>; 6] = [
                ld!(state[0]),
                ld!(state[1]),
                ld!(state[2]),
                ld!(state[3]),
                ld!(state[4]),
                ld!(state[5]),
            ];
            let (s, co) = st[2].sin_cos();
            let (u, w, q) = (st[3], st[4], st[5]);
            let (tx, tx_dot, tz, tz_dot, tz_ddot) = (
                ld!(target[0]),
                ld!(target[1]),
                ld!(target[2]),
                ld!(target[3]),
                ld!(target[4]),
            );
            let fr: [V<S>; 3] = [ld!(frozen[0]), ld!(frozen[1]), ld!(frozen[2])];
            let dt = ld!(c.dt);

            // Trajectory compensator (trajectory_compensator.rs, fuzzy.rs).
            let (mut fy, mut fy_dot, mut fy_ddot) = (zero, zero, zero);
            if let Some(t) = c.trajectory.as_mut() {
                let z_dot = (-u) * s + w * co;
                let (e1, e1_dot) = (tz - st[1], tz_dot - z_dot);
                let n2 = t.centers[1].len().max(1);
                let v = [
                    e1.clamp(ld!(t.lo[0]), ld!(t.hi[0])),
                    e1_dot.clamp(ld!(t.lo[1]), ld!(t.hi[1])),
                ];
                // At most MAX_SETS sets per input (`fits`).
                let mut m = [[zero; MAX_SETS]; 2];
                // Sums start at -0.0, as `Iterator::sum` on f64 does.
                let mut sums = [V::splat(simd, -0.0); 2];
                for k in 0..2 {
                    let sigma = ld!(t.sigma[k]);
                    let sets = t.centers[k].len().min(MAX_SETS);
                    for i in 0..sets {
                        let d = (v[k] - ld!(t.centers[k][i])) / sigma;
                        m[k][i] = -(d * d);
                    }
                    V::exp_each(&mut m[k][..sets], c.exp);
                    for i in 0..sets {
                        sums[k] = sums[k] + m[k][i];
                    }
                }
                let total = sums[0] * sums[1];
                let (y, y_dot) = (ld!(t.y), ld!(t.y_dot));
                let frozen_any = (fr[0] + fr[1] + fr[2]).gt(zero);
                let adapt_gain = ld!(t.gamma);
                let s_err = ld!(t.pb[0]) * e1 + ld!(t.pb[1]) * e1_dot;
                let step = dt * adapt_gain * s_err;
                let mut u_f = V::splat(simd, -0.0);
                for l in 0..t.theta.len().min(t.xi.len()) {
                    let x_l = m[0][l / n2] * m[1][l % n2] / total;
                    let th = ld!(t.theta[l]);
                    u_f = u_f + th * x_l;
                    let adapted = frozen_any.select(th, th - step * x_l);
                    updates.select(adapted, th).store(&mut t.theta[l], ch);
                    updates.select(x_l, ld!(t.xi[l])).store(&mut t.xi[l], ch);
                }
                let y_ddot = u_f - ld!(t.kv) * y_dot - ld!(t.kp) * y;
                updates.select(y + dt * y_dot, y).store(&mut t.y, ch);
                updates.select(y_dot + dt * y_ddot, y_dot).store(&mut t.y_dot, ch);
                (fy, fy_dot, fy_ddot) = (y, y_dot, y_ddot);
            }

            // The reference the computed torque tracks (paper_a.rs) and its errors.
            let eta_r = [tx, tz - fy, ld!(c.pitch_ref)];
            let eta_r_dot = [tx_dot, tz_dot - fy_dot, zero];
            let eta_r_ddot = [zero, tz_ddot - fy_ddot, zero];
            // J(theta) row-major: [c, s, 0; -s, c, 0; 0, 0, 1].
            let j = [co, s, zero, -s, co, zero, zero, zero, one];
            let nu = [u, w, q];
            let mut e = [zero; 3];
            let mut e_dot = [zero; 3];
            for i in 0..3 {
                let eta_dot = j[3 * i] * nu[0] + j[3 * i + 1] * nu[1] + j[3 * i + 2] * nu[2];
                e[i] = eta_r[i] - st[i];
                e_dot[i] = eta_r_dot[i] - eta_dot;
            }

            // Computed torque (computed_torque.rs): M J^-1 (...) + D(v) v. The scalar law
            // has no Coriolis term (model_coriolis does not reach it); if it gains one,
            // it must be mirrored here.
            let jr = [
                (-s) * q,
                co * q,
                zero * q,
                (-co) * q,
                (-s) * q,
                zero * q,
                zero * q,
                zero * q,
                zero * q,
            ];
            let mut accel = [zero; 3];
            for i in 0..3 {
                let jr_nu = jr[3 * i] * u + jr[3 * i + 1] * w + jr[3 * i + 2] * q;
                accel[i] = eta_r_ddot[i] + ld!(kv[i]) * e_dot[i] + ld!(kp[i]) * e[i] - jr_nu;
            }
            let mut body = [zero; 3];
            for i in 0..3 {
                // J^T: column i of J.
                body[i] = j[i] * accel[0] + j[3 + i] * accel[1] + j[6 + i] * accel[2];
            }
            let mut dmp = [zero; 9];
            for k in 0..9 {
                dmp[k] = ld!(c.damping[k]);
            }
            let (au, aw, aq) = (u.abs(), w.abs(), q.abs());
            let damping = [
                (-dmp[0]) * au * u,
                (-dmp[1]) * aw * w - dmp[2] * aq * q - dmp[3] * u * w - dmp[4] * u * q,
                (-dmp[5]) * aw * w - dmp[6] * aq * q - dmp[7] * u * w - dmp[8] * u * q,
            ];
            let mut tau_ct = [zero; 3];
            for i in 0..3 {
                let m_row = [ld!(c.mass[3 * i]), ld!(c.mass[3 * i + 1]), ld!(c.mass[3 * i + 2])];
                tau_ct[i] = m_row[0] * body[0] + m_row[1] * body[1] + m_row[2] * body[2] + damping[i];
            }

            let mut total = tau_ct;
            let mut tau_f = [zero; 3];
            let (mut b_minus, mut b_plus) = ([zero; 3], [zero; 3]);
            // Dead-zone compensator (dead_zone_compensator.rs).
            if let Some(d) = c.dead_zone.as_mut() {
                let mut r = [zero; 3];
                for jj in 0..3 {
                    r[jj] = ld!(d.pb[jj][0]) * e[jj] + ld!(d.pb[jj][1]) * e_dot[jj];
                }
                let sigma = if c.shape.dzc == Some(true) {
                    r
                } else {
                    // jm = J M^-1; sigma = jm^T r.
                    let mut jm = [zero; 9];
                    for a in 0..3 {
                        for b in 0..3 {
                            jm[3 * a + b] = j[3 * a] * ld!(c.mass_inv[b])
                                + j[3 * a + 1] * ld!(c.mass_inv[3 + b])
                                + j[3 * a + 2] * ld!(c.mass_inv[6 + b]);
                        }
                    }
                    let mut out = [zero; 3];
                    for i in 0..3 {
                        out[i] = jm[i] * r[0] + jm[3 + i] * r[1] + jm[6 + i] * r[2];
                    }
                    out
                };
                let norm_e = zero + (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
                let norm_e_dot = zero + (e_dot[0] * e_dot[0] + e_dot[1] * e_dot[1] + e_dot[2] * e_dot[2]);
                let error_norm = (norm_e + norm_e_dot).sqrt();
                let (width, adapt_gain, kappa) = (ld!(d.sigma), ld!(d.gamma), ld!(d.kappa));
                let mut decay = [zero; 3];
                for i in 0..3 {
                    // (-tau) / width is -(tau / width) exactly: one division serves both sides.
                    let ratio = tau_ct[i] / width;
                    decay[i] = tau_ct[i].gt(zero).select(-ratio, ratio);
                }
                V::exp_each(&mut decay, c.exp);
                for i in 0..3 {
                    let tau = tau_ct[i];
                    let (positive, negative) = (tau.gt(zero), tau.lt(zero));
                    let one_minus = one - decay[i];
                    let xp = positive.select(one_minus, zero);
                    let xm = negative.select(one_minus, zero);
                    let (bp, bm) = (ld!(d.b_plus[i]), ld!(d.b_minus[i]));
                    tau_f[i] = bp * xp + bm * xm;
                    let leak = kappa * error_norm;
                    let held = fr[i].gt(zero);
                    let bp_new = held.select(bp, bp + dt * adapt_gain * (sigma[i] * xp - leak * bp));
                    let bm_new = held.select(bm, bm + dt * adapt_gain * (sigma[i] * xm - leak * bm));
                    b_plus[i] = updates.select(bp_new, bp);
                    b_minus[i] = updates.select(bm_new, bm);
                    b_plus[i].store(&mut d.b_plus[i], ch);
                    b_minus[i].store(&mut d.b_minus[i], ch);
                    total[i] = total[i] + tau_f[i];
                }
            }
            if c.shape.oracle {
                for i in 0..3 {
                    let shift = total[i].gt(zero).select(
                        ld!(c.inverse[1][i]),
                        total[i].lt(zero).select(ld!(c.inverse[0][i]), zero),
                    );
                    tau_f[i] = shift;
                    total[i] = total[i] + shift;
                }
            }
            for i in 0..3 {
                total[i].store(&mut out.total[i], ch);
                tau_ct[i].store(&mut out.computed_torque[i], ch);
                tau_f[i].store(&mut out.tau_f[i], ch);
                b_minus[i].store(&mut out.b_minus[i], ch);
                b_plus[i].store(&mut out.b_plus[i], ch);
            }
            fy.store(&mut out.y_f, ch);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicles::remus::control::PaperAConfig;
    use crate::vehicles::remus::RemusParams;

    fn controller(kind: BaseController, sets: usize) -> PaperAController {
        let mut cfg = PaperAConfig::default();
        let c: Vec<f64> = (0..sets).map(|i| i as f64 - (sets / 2) as f64).collect();
        (cfg.trajectory.centers_e, cfg.trajectory.centers_e_dot) = (c.clone(), c);
        PaperAController::new(kind, &cfg, &RemusParams::default()).unwrap()
    }

    #[test]
    fn members_update_as_the_scalar_controller_and_others_are_left_alone() {
        // Lanes 0-3 and 5: the 5 x 5 grid (members); lane 4: another grid; 6, 7: none.
        let mut lanes: Vec<PaperAController> = (0..6)
            .map(|l| controller(BaseController::CtAftcDzc, if l == 4 { 3 } else { 5 }))
            .collect();
        let mut scalar = lanes.clone();
        let refs: [Option<&PaperAController>; LANES] = std::array::from_fn(|l| lanes.get(l));
        let mut group = PaperALanes::gather(&refs).unwrap();
        assert_eq!(
            (0..LANES).map(|l| group.is_member(l)).collect::<Vec<_>>(),
            [true, true, true, true, false, true, false, false]
        );
        for step in 0..200 {
            let mut inputs = LaneInputs::default();
            let mut expected = [None; LANES];
            for l in [0, 1, 2, 3, 5] {
                // Lane 2 skips every other update (not due); the others differ in state.
                if l == 2 && step % 2 == 1 {
                    continue;
                }
                let t = step as f64 * 1e-3;
                let state = [
                    2.0 * t,
                    0.3 * l as f64 + (t * 3.0).sin(),
                    0.02 * l as f64,
                    2.0,
                    0.1 * (t + l as f64).cos(),
                    -0.05,
                ];
                let target = DepthTarget {
                    x: 2.0 * t,
                    x_dot: 2.0,
                    z: 0.5,
                    z_dot: 0.0,
                    z_ddot: 0.0,
                };
                scalar[l].set_saturated([step % 7 == l, false, step % 5 == 0]);
                lanes[l].set_saturated([step % 7 == l, false, step % 5 == 0]);
                inputs.set(l, &lanes[l], &state, &target);
                expected[l] = Some(scalar[l].compute(&state, &target));
            }
            let terms = group.update(&Kernel::detect(), &inputs);
            for l in 0..LANES {
                if let Some(want) = expected[l] {
                    let bits = |t: &ControlTerms| serde_json::to_string(t).unwrap();
                    assert_eq!(bits(&terms[l]), bits(&want), "lane {l}, step {step}");
                }
            }
        }
        let before = lanes[4].clone();
        for (l, c) in lanes.iter_mut().enumerate() {
            group.write_back(l, c);
        }
        for l in [0, 1, 2, 3, 5] {
            assert_eq!(
                serde_json::to_string(&lanes[l]).unwrap(),
                serde_json::to_string(&scalar[l]).unwrap()
            );
        }
        assert_eq!(
            serde_json::to_string(&lanes[4]).unwrap(),
            serde_json::to_string(&before).unwrap()
        );
    }
}
