//! Paper B's SMC and AFSMC for up to [`LANES`] episodes at once: the generic
//! [`update`] (the one env's own code) on a lane group whose constants, TSK
//! parameters and memberships are gathered once per agent step
//! ([`RovLanes::gather`]) and returned at its end ([`RovLanes::write_back`]). The yaw's
//! `sin_cos` and the yaw-error wrap are libm's, lane by lane, so every lane is bit for
//! bit the controller updated alone.

// Channel, set and lane indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use super::control::{RovBaseController, RovControlTerms, RovController};
use super::fuzzy::{AdaptiveTsk, MAX_SETS};
use super::model::RovState;
use super::sliding::{update, SlidingConstants, SlidingInputs};
use crate::processes::pose_reference::RovRefPoint;
use crate::sim::lane_group::{Due, LaneGroup};
use crate::sim::real::{gather, Chunk, LaneStore, Lanes, RegStore};
use crate::sim::simd::{F64x, Kernel, LaneOp, LANES, V};

/// What makes two controllers steppable together: the same kind and TSK size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Shape {
    kind: RovBaseController,
    /// Sets of each channel's TSK compensator (AFSMC).
    sets: Option<usize>,
}

impl Shape {
    /// `None` for a controller the lane buffers cannot hold (a hand-edited state):
    /// every channel's TSK with the same 1 to [`MAX_SETS`] sets, one parameter and
    /// one membership per set.
    fn of(c: &RovController) -> Option<Self> {
        let sets = match &c.fuzzy {
            None => None,
            Some(f) => {
                let n = f[0].centers.len();
                let fits = f
                    .iter()
                    .all(|t| t.centers.len() == n && t.d_hat.len() == n && t.psi.len() == n);
                if !(fits && (1..=MAX_SETS).contains(&n)) {
                    return None;
                }
                Some(n)
            }
        };
        Some(Self { kind: c.kind, sets })
    }
}

/// Up to [`LANES`] controllers of one shape, gathered.
#[derive(Debug, Clone)]
pub struct RovLanes {
    members: [bool; LANES],
    constants: SlidingConstants<F64x>,
    tsk: Option<[AdaptiveTsk<F64x>; 4]>,
}

/// One update's measurements: lane `l` updates where it is due.
#[derive(Debug, Clone, Default)]
pub struct RovInputs {
    due: Due,
    x: SlidingInputs<F64x>,
}

impl RovInputs {
    /// Lane `l` updates `c` for `state` tracking `target`.
    pub fn set(&mut self, l: usize, c: &RovController, state: &RovState, target: &RovRefPoint) {
        if l < LANES {
            self.due.set(l);
            self.x.gather_lane(l, &c.inputs(state, target));
        }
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

impl LaneGroup for RovLanes {
    type Controller = RovController;
    type State = RovState;
    type Target = RovRefPoint;
    type Terms = RovControlTerms;
    type Inputs = RovInputs;

    fn gather(controllers: &[Option<&RovController>; LANES]) -> Option<Self> {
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
        let constants: [SlidingConstants<f64>; LANES] = std::array::from_fn(|l| at(l).constants());
        let mut tsk = first.fuzzy.as_ref().map(LaneStore::splat_lane);
        for l in 0..LANES {
            tsk.gather_lane(l, &at(l).fuzzy);
        }
        Some(Self {
            members,
            constants: gather(&constants)?.0,
            tsk,
        })
    }
    /// Whether lane `l` is stepped here.
    fn is_member(&self, l: usize) -> bool {
        self.members.get(l).copied().unwrap_or(false)
    }
    fn set(inputs: &mut RovInputs, l: usize, c: &RovController, state: &RovState, target: &RovRefPoint) {
        inputs.set(l, c, state, target);
    }

    fn due(inputs: &mut RovInputs) -> &mut Due {
        inputs.due_mut()
    }

    /// One update of every due lane: each one's terms (those of other lanes are
    /// meaningless), and its TSK parameters advanced.
    fn update(&mut self, kernel: &Kernel, inputs: &RovInputs) -> [RovControlTerms; LANES] {
        let out = kernel.run(Update { c: self, x: inputs });
        std::array::from_fn(|l| {
            let mut terms = RovControlTerms::default();
            out.scatter_lane(l, &mut terms);
            terms
        })
    }
    /// Returns lane `l`'s TSK parameters and memberships to its controller `c`.
    fn write_back(&self, l: usize, c: &mut RovController) {
        if self.is_member(l) {
            self.tsk.scatter_lane(l, &mut c.fuzzy);
        }
    }
}

struct Update<'a> {
    c: &'a mut RovLanes,
    x: &'a RovInputs,
}

impl LaneOp for Update<'_> {
    type Output = RovControlTerms<F64x>;

    #[inline(always)]
    fn run<S: pulp::Simd>(self, simd: S) -> RovControlTerms<F64x> {
        self.c.update_in(simd, self.x)
    }
}

impl RovLanes {
    /// One update of every due lane under the dispatched instruction set: the terms
    /// in lanes (those of other lanes are meaningless), and the TSK parameters advanced.
    #[inline(always)]
    pub fn update_in<S: pulp::Simd>(&mut self, simd: S, x: &RovInputs) -> RovControlTerms<F64x> {
        let mut out = RovControlTerms::default();
        for ch in 0..V::<S>::CHUNKS {
            let cx = Chunk(simd, ch);
            let due = cx.load(x.due.mask()).gt(cx.splat(0.0));
            let mut psi = [cx.splat(0.0); MAX_SETS];
            let terms = update(
                cx,
                &self.constants.load(simd, ch),
                self.tsk.as_mut(),
                &x.x.load(simd, ch),
                due,
                &mut psi,
            );
            out.store(terms, ch);
        }
        out
    }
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
