//! Paper A's controllers for up to [`LANES`] episodes at once: the generic
//! [`update`] (the one env's own code) on a lane group whose constants and adaptive
//! and filter states are gathered once per agent step ([`PaperALanes::gather`]) and
//! returned at its end ([`PaperALanes::write_back`]). `exp` is the lane port of libm's
//! ([`LaneExp`]) or libm's itself lane by lane, and `sin_cos` is libm's, so every lane
//! is bit for bit the controller updated alone.

// Channel, set and lane indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use super::dead_zone_compensator::DeadZoneCompensator;
use super::fuzzy::MAX_SETS;
use super::paper_a::{BaseController, ControlTerms, DepthTarget, PaperAController};
use super::trajectory_compensator::TrajectoryCompensator;
use super::update::{update, LawConstants, Parts, UpdateInputs};
use crate::sim::lane_exp::LaneExp;
use crate::sim::lane_group::{Due, LaneGroup};
use crate::sim::real::{gather, Chunk, LaneStore, Lanes, RegStore};
use crate::sim::simd::{F64x, Kernel, LaneOp, LANES, V};
use crate::vehicles::remus::RemusState;

/// What makes two controllers steppable together: the same terms, the same grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Shape {
    kind: BaseController,
    /// Sets per input of the trajectory compensator's grid, and its rule count.
    grid: Option<(usize, usize, usize)>,
    /// The dead-zone compensator, with its `channelwise` option.
    dzc: Option<bool>,
    oracle: bool,
}

impl Shape {
    fn of(c: &PaperAController) -> Self {
        Self {
            kind: c.kind,
            grid: c.aftc.as_ref().map(|a| {
                let rules = if a.theta.len() == a.xi.len() {
                    a.theta.len()
                } else {
                    usize::MAX
                };
                (a.grid.centers[0].len(), a.grid.centers[1].len(), rules)
            }),
            dzc: c.dzc.as_ref().map(|d| d.channelwise),
            oracle: c.inverse.is_some(),
        }
    }

    /// At most [`MAX_SETS`] sets per input (the kernel's buffers; what the
    /// configuration allows) and one parameter and basis value per rule. A controller
    /// restored from a hand-edited state may break this; it then updates alone.
    fn fits(&self) -> bool {
        self.grid
            .is_none_or(|(n1, n2, rules)| n1 <= MAX_SETS && n2 <= MAX_SETS && rules == n1 * n2)
    }
}

/// Up to [`LANES`] controllers of one shape, gathered.
#[derive(Debug, Clone)]
pub struct PaperALanes {
    members: [bool; LANES],
    shape: Shape,
    law: LawConstants<F64x>,
    aftc: Option<TrajectoryCompensator<F64x>>,
    dzc: Option<DeadZoneCompensator<F64x>>,
    /// How `exp` is evaluated (libm's bits either way).
    exp: LaneExp,
}

/// One update's measurements: lane `l` updates where it is due.
#[derive(Debug, Clone, Default)]
pub struct LaneInputs {
    due: Due,
    x: UpdateInputs<F64x>,
}

impl LaneInputs {
    /// Lane `l` updates `c` for `state` tracking `target`.
    pub fn set(&mut self, l: usize, c: &PaperAController, state: &RemusState, target: &DepthTarget) {
        if l < LANES {
            self.due.set(l);
            self.x.gather_lane(l, &c.inputs(state, target));
        }
    }

    /// Lane `l` updates `c` tracking `target`; its state and frozen channels come
    /// from [`LaneInputs::set_lanes`].
    pub fn set_due(&mut self, l: usize, c: &PaperAController, target: &DepthTarget) {
        if l < LANES {
            self.due.set(l);
            let x = c.inputs(&[0.0; 6], target);
            self.x.target.gather_lane(l, &x.target);
            self.x.kp.gather_lane(l, &x.kp);
            self.x.kv.gather_lane(l, &x.kv);
        }
    }

    /// Every lane's state, and the channels whose adaptive law holds still (1.0:
    /// anti-windup on and saturated at the previous physics step).
    pub fn set_lanes(&mut self, state: &[F64x; 6], frozen: &[F64x; 3]) {
        (self.x.state, self.x.frozen) = (*state, *frozen);
    }

    /// The lanes that update (the other inputs stay: lanes that are not due are dropped).
    pub fn due(&self) -> &Due {
        &self.due
    }

    /// The same, to change.
    pub fn due_mut(&mut self) -> &mut Due {
        &mut self.due
    }
}

/// The terms of one update, per lane.
pub type LaneTerms = ControlTerms<F64x>;

impl PaperALanes {
    /// [`LaneGroup::update`] inside a lane kernel, with its terms in lanes.
    #[inline(always)]
    pub fn update_in<S: pulp::Simd>(&mut self, simd: S, inputs: &LaneInputs) -> LaneTerms {
        Update { c: self, x: inputs }.run(simd)
    }
}

impl LaneGroup for PaperALanes {
    type Controller = PaperAController;
    type State = RemusState;
    type Target = DepthTarget;
    type Terms = ControlTerms;
    type Inputs = LaneInputs;

    fn gather(controllers: &[Option<&PaperAController>; LANES]) -> Option<Self> {
        let first = controllers.iter().flatten().next()?;
        let shape = Shape::of(first);
        let members: [bool; LANES] =
            std::array::from_fn(|l| shape.fits() && controllers[l].is_some_and(|c| Shape::of(c) == shape));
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
        let laws: [LawConstants<f64>; LANES] = std::array::from_fn(|l| at(l).constants());
        let (mut aftc, mut dzc) = (
            first.aftc.as_ref().map(LaneStore::splat_lane),
            first.dzc.as_ref().map(LaneStore::splat_lane),
        );
        for l in 0..LANES {
            aftc.gather_lane(l, &at(l).aftc);
            dzc.gather_lane(l, &at(l).dzc);
        }
        Some(Self {
            members,
            shape,
            law: gather(&laws)?.0,
            aftc,
            dzc,
            exp: LaneExp::detect(),
        })
    }
    /// Whether lane `l` is stepped here.
    fn is_member(&self, l: usize) -> bool {
        self.members.get(l).copied().unwrap_or(false)
    }
    fn set(inputs: &mut LaneInputs, l: usize, c: &PaperAController, state: &RemusState, target: &DepthTarget) {
        inputs.set(l, c, state, target);
    }

    fn due(inputs: &mut LaneInputs) -> &mut Due {
        inputs.due_mut()
    }

    /// One update of every due lane: each one's terms (those of other lanes are
    /// meaningless), and its adaptive and filter states advanced.
    fn update(&mut self, kernel: &Kernel, inputs: &LaneInputs) -> [ControlTerms; LANES] {
        let out = kernel.run(Update { c: self, x: inputs });
        std::array::from_fn(|l| {
            let mut terms = ControlTerms::default();
            out.scatter_lane(l, &mut terms);
            terms
        })
    }
    /// Returns lane `l`'s adaptive and filter states to its controller `c`.
    fn write_back(&self, l: usize, c: &mut PaperAController) {
        if self.is_member(l) {
            self.aftc.scatter_lane(l, &mut c.aftc);
            self.dzc.scatter_lane(l, &mut c.dzc);
        }
    }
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
        let mut out = LaneTerms::default();
        for ch in 0..V::<S>::CHUNKS {
            let cx = Chunk(simd, ch);
            let due = cx.load(x.due.mask()).gt(cx.splat(0.0));
            let parts = Parts {
                aftc: c.aftc.as_mut(),
                dzc: c.dzc.as_mut(),
                oracle: c.shape.oracle,
            };
            let zero = cx.splat(0.0);
            let mut m = [[zero; MAX_SETS]; 2];
            let [m1, m2] = &mut m;
            let terms = update(
                cx,
                &c.law.load(simd, ch),
                parts,
                &x.x.load(simd, ch),
                due,
                [m1, m2],
                c.exp,
            );
            out.store(terms, ch);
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
