//! One update of Paper B's SMC and AFSMC (B.4), written once for one env
//! ([`RovController::compute`](super::RovController::compute)) and for a lane group
//! ([`RovLanes`](super::control_lanes::RovLanes)): per inertial DOF, the sliding
//! variable, the equivalent (model) term from the inertial-frame design model, the
//! adaptive TSK compensator (AFSMC) and the switching term with its gain.

// Channel, set and lane indices address several arrays at once here.
#![allow(clippy::needless_range_loop)]

use super::fuzzy::AdaptiveTsk;
use super::model::{inertial_form, rotate_z, wrap_angle, RovCoefficients};
use crate::sim::real::{Lanes, Real};

crate::lane_struct! {
    /// A controller's command and each of its terms, inertial frame (x, y, z, psi).
    #[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
    pub regs struct RovControlTerms<T = f64> {
        /// tau_bar = model + fuzzy + switching [N, N, N, N m].
        pub total: [T; 4],
        /// Equivalent (model) part k_hat + h_hat + m_hat (x''_d - lambda x~').
        pub model: [T; 4],
        /// Fuzzy compensation d_hat(s) (0 for the SMC).
        pub fuzzy: [T; 4],
        /// Switching part -K sat(s / phi).
        pub switching: [T; 4],
        /// Gain K of Eq. 11.
        pub gain: [T; 4],
        /// Sliding variable s = x~' + lambda x~ [m/s, m/s, m/s, rad/s].
        pub s: [T; 4],
    }
}

crate::lane_struct! {
    /// What an update reads of a controller besides its TSK compensators and the
    /// scheduled gains.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub regs struct SlidingConstants<T> {
        /// The design model (m_hat, h_hat, k_hat switch).
        pub model: RovCoefficients<T>,
        pub g: [T; 4],
        pub phi: [T; 4],
        pub eta: [T; 4],
        pub p_gain: T,
        pub p_offset: [T; 4],
        /// Whether the yaw error is wrapped (1.0).
        pub wrap_yaw: T,
        /// The controller period [s].
        pub dt: T,
    }
}

crate::lane_struct! {
    /// One update's measurements, reference point and scheduled gains.
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    pub regs struct SlidingInputs<T> {
        pub state: [T; 8],
        pub pose: [T; 4],
        pub velocity: [T; 4],
        pub acceleration: [T; 4],
        pub lambda: [T; 4],
        /// Factor on each switching gain.
        pub switching: [T; 4],
        /// Channels whose adaptive law holds still (1.0; anti-windup).
        pub frozen: [T; 4],
    }
}

/// The terms of one update for inputs `x`; the TSK compensators (AFSMC) advance in
/// the lanes of `due` only, with `psi` holding one channel's memberships.
#[inline(always)]
pub fn update<L: Lanes>(
    cx: L,
    c: &SlidingConstants<L::R>,
    mut tsk: Option<&mut [AdaptiveTsk<L::Store>; 4]>,
    x: &SlidingInputs<L::R>,
    due: <L::R as Real>::Mask,
    psi: &mut [L::R],
) -> RovControlTerms<L::R> {
    let (zero, one) = (cx.splat(0.0), cx.splat(1.0));
    let st = &x.state;
    let v = [st[4], st[5], st[6], st[7]];
    let trig = st[3].sin_cos();
    let x_dot = rotate_z(trig, &v);
    let (mass, coriolis, damping) = inertial_form(&c.model, trig, &v);
    let mut t = RovControlTerms {
        total: [zero; 4],
        model: [zero; 4],
        fuzzy: [zero; 4],
        switching: [zero; 4],
        gain: [zero; 4],
        s: [zero; 4],
    };
    for i in 0..4 {
        let mut e = st[i] - x.pose[i];
        if i == 3 && c.wrap_yaw.any_abs_above(0.5) {
            e = L::R::select(c.wrap_yaw.gt(zero), e.map_lanes(wrap_angle), e);
        }
        let e_dot = x_dot[i] - x.velocity[i];
        let lambda = x.lambda[i];
        let s = e_dot + lambda * e;
        let a = x.acceleration[i] - lambda * e_dot;
        let (k_hat, h_hat, m_hat) = (coriolis[i], damping[i], mass[i]);
        let d_hat = match tsk.as_mut() {
            Some(f) => f[i].step_in(cx, s, c.dt, x.frozen[i].gt(zero), due, psi),
            None => zero,
        };
        let p = c.p_gain * (k_hat.abs() + h_hat.abs()) + c.p_offset[i];
        let g = c.g[i];
        let gain = (p + c.eta[i] * g * m_hat + d_hat.abs() + m_hat * (g - one) * a.abs()) * x.switching[i];
        t.model[i] = k_hat + h_hat + m_hat * a;
        t.fuzzy[i] = d_hat;
        // -K sat(s / phi): sat(y) = y for |y| <= 1, sgn(y) otherwise (NaN stays NaN).
        t.switching[i] = -gain * (s / c.phi[i]).clamp(-one, one);
        t.gain[i] = gain;
        t.s[i] = s;
        t.total[i] = t.model[i] + t.fuzzy[i] + t.switching[i];
    }
    t
}
