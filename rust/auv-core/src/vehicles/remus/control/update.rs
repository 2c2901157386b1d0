//! One update of Paper A's controllers, written once for one env
//! ([`PaperAController::compute`](super::PaperAController::compute)) and for a lane
//! group ([`PaperALanes`](super::lanes::PaperALanes)): the trajectory compensator
//! shifts the depth reference, computed torque tracks it, the dead-zone compensator
//! adds its estimate of the dead band, and the oracle inverts the true dead zone.

// Channel, set and lane indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use super::computed_torque::{error_norm, kinematics_of, law, tracking, CtModel, Reference};
use super::dead_zone_compensator::{DeadZoneCompensator, DeadZoneInputs};
use super::trajectory_compensator::{FilterOutput, TrajectoryCompensator};
use crate::sim::lane_exp::LaneExp;
use crate::sim::real::{Lanes, Real};

crate::lane_struct! {
    /// A controller's command and each of its terms.
    #[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
    pub regs struct ControlTerms<T = f64> {
        /// The command sent to the actuators [N, N, N m].
        pub total: [T; 3],
        /// The computed-torque part.
        pub computed_torque: [T; 3],
        /// Trajectory-compensator output y_f [m] (0 without AFTC).
        pub y_f: T,
        /// Dead-zone compensation tau_f [N, N, N m] (0 without DZC).
        pub tau_f: [T; 3],
        /// Dead-zone estimates b^- (0 without DZC).
        pub b_minus_hat: [T; 3],
        /// Dead-zone estimates b^+ (0 without DZC).
        pub b_plus_hat: [T; 3],
    }
}

crate::lane_struct! {
    /// What an update reads of a controller besides its compensators and gains.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub regs struct LawConstants<T> {
        /// The controller's model.
        pub model: CtModel<T>,
        /// theta_d [rad].
        pub pitch_ref: T,
        /// The controller period [s].
        pub dt: T,
        /// The oracle's true (b-, b+) per channel (zeros for the others).
        pub inverse: [[T; 3]; 2],
    }
}

crate::lane_struct! {
    /// One update's measurements, target and gains.
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub regs struct UpdateInputs<T> {
        /// [x, z, theta, u, w, q].
        pub state: [T; 6],
        /// x_d, x_d', z_d, z_d', z_d''.
        pub target: [T; 5],
        pub kp: [T; 3],
        pub kv: [T; 3],
        /// Channels whose adaptive law holds still (1.0; anti-windup).
        pub frozen: [T; 3],
    }
}

/// What one update changes: the compensators present, and whether the oracle's
/// inverse is added.
pub struct Parts<'a, T> {
    /// The trajectory compensator.
    pub aftc: Option<&'a mut TrajectoryCompensator<T>>,
    /// The dead-zone compensator.
    pub dzc: Option<&'a mut DeadZoneCompensator<T>>,
    /// Whether this is the oracle.
    pub oracle: bool,
}

/// The terms of one update of `parts` for inputs `x`; the compensators' states advance
/// in the lanes of `due` only. `memberships` holds the trajectory compensator's sets.
#[inline(always)]
pub fn update<L: Lanes>(
    cx: L,
    k: &LawConstants<L::R>,
    parts: Parts<'_, L::Store>,
    x: &UpdateInputs<L::R>,
    due: <L::R as Real>::Mask,
    memberships: [&mut [L::R]; 2],
    exp: LaneExp,
) -> ControlTerms<L::R> {
    let zero = cx.splat(0.0);
    let st = &x.state;
    let trig = st[2].sin_cos();
    let [tx, tx_dot, tz, tz_dot, tz_ddot] = x.target;
    let fr = &x.frozen;
    let filter = match parts.aftc {
        Some(t) => {
            let z_dot = -st[3] * trig.0 + st[4] * trig.1;
            // The depth shift acts through every channel, so any saturation freezes it.
            let frozen = (fr[0] + fr[1] + fr[2]).gt(zero);
            t.step(cx, [tz - st[1], tz_dot - z_dot], k.dt, frozen, due, memberships, exp)
        }
        None => FilterOutput {
            y: zero,
            y_dot: zero,
            y_ddot: zero,
        },
    };
    let r = Reference {
        eta: [tx, tz - filter.y, k.pitch_ref],
        eta_dot: [tx_dot, tz_dot - filter.y_dot, zero],
        eta_ddot: [zero, tz_ddot - filter.y_ddot, zero],
    };
    let (e, e_dot) = tracking(st, trig, &r);
    let tau_ct = law(&k.model, (&x.kp, &x.kv), st, trig, &r, (&e, &e_dot));
    let mut terms = ControlTerms {
        total: tau_ct,
        computed_torque: tau_ct,
        y_f: filter.y,
        tau_f: [zero; 3],
        b_minus_hat: [zero; 3],
        b_plus_hat: [zero; 3],
    };
    if let Some(d) = parts.dzc {
        // J M^-1, which maps a force error into eta'' (unused channelwise).
        let mut jm = [zero; 9];
        if !d.channelwise {
            let (j, mi) = (kinematics_of(trig), &k.model.mass_inv);
            for a in 0..3 {
                for b in 0..3 {
                    jm[3 * a + b] = j[3 * a] * mi[b] + j[3 * a + 1] * mi[3 + b] + j[3 * a + 2] * mi[6 + b];
                }
            }
        }
        let inputs = DeadZoneInputs {
            tau_c: tau_ct,
            e,
            e_dot,
            error_norm: error_norm(&e, &e_dot),
            jm,
        };
        let frozen = [fr[0].gt(zero), fr[1].gt(zero), fr[2].gt(zero)];
        terms.tau_f = d.step(cx, &inputs, k.dt, frozen, due, exp);
        for i in 0..3 {
            terms.total[i] = terms.total[i] + terms.tau_f[i];
            terms.b_minus_hat[i] = cx.load(&d.b_minus[i]);
            terms.b_plus_hat[i] = cx.load(&d.b_plus[i]);
        }
    }
    if parts.oracle {
        // applied = command - clip(command, b-, b+), so this command applies `total` exactly.
        for i in 0..3 {
            let t = terms.total[i];
            let shift = L::R::select(
                t.gt(zero),
                k.inverse[1][i],
                L::R::select(t.lt(zero), k.inverse[0][i], zero),
            );
            terms.tau_f[i] = shift;
            terms.total[i] = t + shift;
        }
    }
    terms
}
