"""``AUVDepth-v0``: depth tracking of a REMUS 100 AUV in the vertical plane."""

from __future__ import annotations

from auv_gym import _core
from auv_gym.envs._native import NativeSingleEnv


class AUVDepthEnv(NativeSingleEnv):
    r"""Depth tracking of a REMUS 100 AUV with actuator dead zones and disturbances.

    ## Description

    The vertical-plane REMUS model of Paper A (Prestero 2001 coefficients, see
    ``EQUATIONS.md`` A.1-A.3): state :math:`\eta = [x, z, \theta]` (NED, z positive
    down, pitch positive nose-up) and :math:`v = [u, w, q]`,

    .. math:: M \dot v + D(v) v = \tau_{ol} + \tau_d + c(v), \quad \dot\eta = J(\theta) v

    with the full 3x3 mass matrix (rigid body + added mass), quadratic drag with the
    lift and Munk terms in :math:`D(v)`, and the Coriolis terms :math:`c(v)` that
    Paper A's design model drops (``plant.coriolis``). The simulated plant differs
    from the nominal model (``plant``) by per-coefficient multipliers
    (``uncertainty``). The commanded generalized force passes an optional
    saturation and a per-channel asymmetric dead zone
    :math:`\tau_{ol} = \tau - \mathrm{clip}(\tau, b^-, b^+)` before it reaches the
    vehicle. The physics integrates with fixed-step RK4 at ``physics_dt`` (1 ms)
    inside Rust; the agent acts every ``control_dt`` (0.05 s) with a zero-order hold.

    ## Action Space

    ``Box(-1, 1, (3,), float32)`` (without a base controller): normalized generalized forces, scaled by
    ``action.scale`` (default ``[20 N, 200 N, 50 N m]``). Finite values outside
    [-1, 1] are clipped; NaN/inf raise :class:`auv_gym.errors.ActionError`.

    | Num | Action | Unit at +1 |
    |-----|--------|------------|
    | 0 | surge force tau1 | ``action.scale[0]`` N |
    | 1 | heave force tau2 (positive down) | ``action.scale[1]`` N |
    | 2 | pitch moment tau3 (positive nose-up) | ``action.scale[2]`` N m |

    ## Observation Space

    ``Box(-clip, clip, (9 + P,), float32)`` with ``clip = observation.clip`` (5) and
    P look-ahead times in ``observation.preview`` (default 3, so 12 components);
    with a base controller the previous action has the residual's length and three
    base-command components follow. Every component is scaled, then clipped.

    | Num | Observation | Scale |
    |-----|-------------|-------|
    | 0 | depth error :math:`e_z = z_d - z` | ``observation.depth_scale`` (2 m) |
    | 1 | depth-rate error :math:`\dot z_d - \dot z` | ``depth_rate_scale`` (1 m/s) |
    | 2 | pitch :math:`\theta` | ``pitch_scale`` (0.5 rad) |
    | 3 | pitch rate q | ``pitch_rate_scale`` (0.5 rad/s) |
    | 4 | surge error :math:`u - u_d` | ``surge_scale`` (1 m/s) |
    | 5 | heave velocity w | ``heave_scale`` (0.5 m/s) |
    | 6 .. 5+P | reference ahead :math:`z_d(t + h_k) - z` | ``depth_scale`` |
    | 6+P .. 8+P | previous action | 1 |
    | 9+P .. 11+P | base command (with ``base_controller``) | ``action.scale`` |

    ## Rewards

    ``reward.kind="tracking-v1"`` (the default of ``AUVDepth-v1``): minus the benchmark
    objective's increment, so the episode return is exactly :math:`-J` with

    .. math:: J = \mathrm{IAE} + \lambda_{tv} \mathrm{TV} + \lambda_e \int \|\tau_{applied} \oslash L\|^2 dt

    (IAE the rectangle sum of :math:`|z_d - z|` over agent steps, TV the total
    variation of the applied force over every physics step, L the actuator limits,
    :math:`\lambda_{tv}` = ``reward.tracking.tv_weight`` (1e-4 m s/N),
    :math:`\lambda_e` = ``reward.tracking.effort_weight`` (0.1 m)). Every term acts on
    what reaches the plant, never on the agent's action, so a residual is never
    charged for its own size. A terminated episode is charged the time left at
    ``envelope.max_depth_error``, so ending early never pays. Info terms:
    ``reward_tracking``, ``reward_tv``, ``reward_effort``, ``reward_termination``.

    ``reward.kind="tracking-v2"`` (for the ``-v2`` envs to come): J plus the pitch's IAE
    at ``reward.tracking.attitude_weight`` (0.8 m per rad, half the hull length), info
    term ``reward_attitude``; a termination is charged the time left at
    ``max_depth_error + attitude_weight * attitude_limit``, and the benchmark's success
    also asks :math:`|\theta|` <= ``reward.tracking.attitude_limit`` (0.5 rad) throughout.

    ``reward.kind="shaped-v0"`` (the default of ``AUVDepth-v0``, kept to reproduce its
    results): :math:`r = 1 - \sum_i w_i c_i`, each cost in [0, 1], so with the default weights
    (summing to 1) every reward lies in [0, 1] and ending early never pays:

    - :math:`c_{depth} = \min(|z_d - z| / 4\,\mathrm{m}, 1)`, weight 0.4 (a gradient from anywhere)
    - :math:`c_{precision} = 1 - \exp(-((z_d - z) / 0.1\,\mathrm{m})^2)`, weight 0.2 (rewards millimetres)
    - :math:`c_{pitch} = \min(|\theta| / 0.5, 1)`, weight 0.1
    - :math:`c_{surge} = \min(|u - u_d| / 1, 1)`, weight 0.1
    - :math:`c_{effort} = \|a\|^2 / 3`, weight 0.1
    - :math:`c_{rate} = \|a - a_{prev}\|^2 / 12`, weight 0.1

    Weights and scales are in ``reward``. A diverged step gets the minimum,
    :math:`1 - \sum_i w_i`.

    ## Starting State

    ``scenario="paper"``: Paper A's case, :math:`u_0 = 2` m/s, :math:`w_0 = 0.02` m/s,
    :math:`q_0 = 0.04` rad/s, :math:`z_0 = 2` m, :math:`z_d = 0`, the +20 % plant of
    A.3, the narrow dead zone of A.2 and the disturbance
    :math:`\tau_d = [1, 5, 1] \sin(0.5 t)`.

    ``scenario="randomized"`` (default): per episode, the depth offset
    U(-3, 3) m, pitch U(-0.1, 0.1) rad, surge U(1.5, 2.5) m/s, heave and pitch rate
    near zero; a "steps" reference (a new target U(-2, 2) m about ``reference.depth``
    every 5 s, blended over 2 s); every hydrodynamic coefficient times U(0.75, 1.25)
    and mass and inertia times U(0.9, 1.1); each dead-zone break point times
    U(0.5, 2.5); a Gauss-Markov disturbance with amplitude times U(0, 1.5).

    ## Episode End

    - Truncation: after ``episode_time`` (20 s, 400 steps).
    - Termination, with the reason in ``info["termination"]``: ``"depth_error"``
      (:math:`|z_d - z| > 10` m), ``"pitch"`` (:math:`|\theta| > 1.2` rad),
      ``"speed"`` (:math:`\sqrt{u^2 + w^2} > 10` m/s), ``"pitch_rate"``
      (:math:`|q| > 5` rad/s), ``"diverged"`` (a non-finite state or one beyond
      ``envelope.divergence_limit``; the observation then shows the last finite state).
    - Stepping after the end raises :class:`auv_gym.errors.ResetNeededError`.

    ## Arguments

    ``gymnasium.make("AUVDepth-v0", scenario="randomized", **config)``: every key of
    ``auv_gym.default_config("AUVDepth-v0")`` can be overridden, nested dicts merge
    key by key, for example ``plant={"mass": 32.0}`` or
    ``disturbance={"kind": "uniform", "amplitude": [3, 3, 1]}``. Unknown keys raise
    :class:`~auv_gym.errors.UnknownConfigKeyError`, ill-typed values
    :class:`~auv_gym.errors.ConfigTypeError`, invalid values
    :class:`~auv_gym.errors.ConfigError`; each names the key path in ``field``.

    | Key | Default | Meaning |
    |-----|---------|---------|
    | ``physics_dt`` | 0.001 s | RK4 step |
    | ``control_dt`` | 0.05 s | agent step, a whole number of physics steps |
    | ``episode_time`` | 20 s | truncation time |
    | ``plant`` | Prestero / Paper A | nominal coefficients, ``coriolis`` switch |
    | ``uncertainty`` | see scenario | ``scale`` multipliers, ``randomize``, ``hydro_range``, ``rigid_range`` |
    | ``dead_zone`` | b- = [-2.5, -2.5, -1.2], b+ = [2, 2, 1] | break points, ``randomize``, ``scale_range`` |
    | ``saturation`` | off | ``enabled``, ``limit`` |
    | ``actuator_dynamics`` | off | first-order lag ahead of the saturation: ``enabled``, ``time_constant`` [s] per channel (1 s: Fossen's REMUS 100 fins and propeller), ``rate_limited``, ``rate_limit`` [unit/s] |
    | ``sensing`` | off | per-channel noise, drifting bias, delay, sample-and-hold and a low-pass estimate: the base and the agent see the estimate |
    | ``events`` | off | ``payload``: a net-buoyancy change at a random time |
    | ``sea`` | off | ``waves`` (Pierson-Moskowitz or JONSWAP, H_s, T_p, direction), ``origin_depth``, ``hull_length``, ``current`` (ramps or steps) |
    | ``disturbance`` | see scenario | ``kind`` (none, sinusoid, uniform, gauss_markov), ``amplitude``, ``frequency``, ``phase``, ``time_constant``, randomization ranges |
    | ``reference`` | see scenario | ``profile`` (constant, steps, sine), ``depth``, step and sine parameters, ``surge_speed`` |
    | ``initial`` | see scenario | initial state and its ranges |
    | ``action``, ``observation``, ``reward``, ``envelope`` | as above | scaling, shaping, limits (``observation.clip`` in (0, 1e6]) |
    | ``base_controller``, ``action_mode``, ``residual``, ``controller`` | none, force | see below |

    ## Base controller and residual RL

    ``base_controller`` runs one of Paper A's controllers inside the physics loop,
    at ``controller.period`` (1 ms, zero-order hold), on the nominal model while the
    plant keeps its own parameters: ``"ct"`` (Example 1, computed torque),
    ``"ct-aftc"`` (Example 2, + adaptive fuzzy trajectory compensator), ``"ct-dzc"``
    (Example 3, + adaptive fuzzy dead-zone compensator), ``"ct-aftc-dzc"`` (Example
    4, both). Its adaptive states reset with the episode. The action then becomes a
    residual, chosen by ``action_mode`` (the ROV's key of the same name; without a base
    controller the action is the three forces whatever the mode):

    - ``action_mode="force"`` (default): ``Box(-1, 1, (3,))``, the command is
      :math:`\tau_{base} + a \cdot` ``residual.force_scale`` (default
      [10 N, 50 N, 10 N m]) at every physics step;
    - ``action_mode="reference"``: ``Box(-1, 1, (1,))``, the base tracks
      :math:`z_d + a \cdot` ``residual.reference_scale`` (1 m) instead of :math:`z_d`;
    - ``action_mode="gains"``: ``Box(-1, 1, (6,))``, gain scheduling: the base's
      computed-torque gains become :math:`k_{p,i} g^{a_i}` and :math:`k_{v,i} g^{a_{3+i}}`
      (surge, heave, pitch) with :math:`g` = ``residual.gain_range`` (4, so factors in
      [0.25, 4]); :math:`a = 0` is the base itself, bit for bit. The compensators keep
      the P matrix and filter of the configured gains.

    A zero residual reproduces the controller alone bit for bit. The observation
    gains three components, the base command divided by ``action.scale`` (clipped),
    and ``info`` gains ``base_command``, ``base_computed_torque``, ``base_y_f``,
    ``base_tau_f``, ``base_b_minus_hat`` and ``base_b_plus_hat``. Effort and rate
    costs apply to the residual.

    ``action_mode`` was called ``residual_mode`` before; the former name still works
    and raises a ``DeprecationWarning`` naming both (pickles, saved states, suites and
    ``auv_gym.migrate_config`` move it silently). ``default_config`` has
    ``action_mode``.

    ## Info

    With ``info="lean"`` (a ``make`` keyword; ``"full"`` is the default) only
    ``termination`` and ``episode_seed`` are given, for training (README, "Lean info").
    The full info:

    The same keys after ``reset`` and ``step`` (float64): ``time`` [s], ``depth``
    [m], ``depth_ref`` [m], ``pitch`` [rad], ``state`` (x, z, theta, u, w, q; the true
    state), with ``sensing`` on ``measured_state`` (6, what the base controller and the
    agent see),
    ``tau_command`` (3, what the actuators were asked for), ``tau_applied`` (3,
    after saturation and dead zone), ``disturbance`` (3, mean over the step),
    ``command_tv`` (the step's share of the command's total variation,
    :math:`\sum \|\tau_k - \tau_{k-1}\|_1` over its physics steps), ``applied_tv``
    (the same for the applied force),
    ``dead_band_fraction`` (share of physics steps and channels with the command
    inside the dead band), the weighted reward terms ``reward_depth``,
    ``reward_precision``, ``reward_pitch``, ``reward_surge``, ``reward_effort`` and
    ``reward_rate`` (each :math:`-w_i c_i`, so ``reward = 1 + sum(info["reward_*"])``),
    ``termination`` (None or the reason) and ``episode_seed``.

    ## Reset options

    ``options={"config": {...}}`` overrides the configuration for one episode, e.g.
    a pinned start ``{"initial": {"randomize": False, "depth_offset": 1.5}}`` or a
    fixed reference ``{"reference": {"profile": "constant", "depth": 3.0}}``;
    ``options={"case": case}`` replays one benchmark case bit for bit.
    The next plain reset returns to the env's own configuration; see
    :meth:`auv_gym.envs._native.NativeSingleEnv.reset` for exactly what is kept and rejected.

    ## Rendering

    ``render_mode="rgb_array"`` or ``"human"`` (see
    :meth:`~auv_gym.envs._native.NativeSingleEnv.render`).
    The AUV frame is a side view: the vehicle at its depth and pitch, the depth
    reference behind (history) and ahead (the observation's preview points), the
    commanded and applied force arrows per channel, and the dead band.

    ## Seeding

    ``reset(seed=s)`` determines the whole episode: a 63-bit seed drawn from
    ``self.np_random`` restarts the Rust seed sequence, and each episode draws its
    plant, dead zone, disturbance, reference and initial state from separate ChaCha8
    streams of its episode seed. Later resets without a seed continue the sequence.

    ## Benchmark scenario

    ``scenario="benchmark"`` (the default of ``AUVDepth-v1``) is ``randomized`` with one
    set of actuator limits for every command, classical, learned or base plus residual:
    saturation at :math:`L` = [100 N, 1000 N, 200 N m] before the dead zone. The agent's
    full action range maps onto the limits (``action.scale`` = L), and a residual has the
    same authority (``residual.force_scale`` = L: base plus residual may reach any command
    within the limits; the saturation clips the sum). Under these limits Paper A's
    controllers with the paper gains succeed on every validation case and saturate in
    large depth transients (heave about 1 % of the time). The adaptive laws freeze on a
    saturated channel (``controller.anti_windup``, conditional integration).

    Besides the four examples, ``base_controller`` takes ``"<example>-tuned"`` (gains
    tuned on ``depth-val-v2`` under the limits by ``python -m training.tune_classical``,
    compiled in with their provenance; ``controller`` keys still override them) and
    ``"oracle"``: computed torque on the episode's true plant (coefficients, Coriolis
    terms) with the exact inverse of its true dead zone, which shows the headroom of
    perfect model knowledge and is never a baseline. ``controller.kp`` and ``kv`` take one
    number or one per DOF [surge, heave, pitch].

    ## Realistic scenario

    ``scenario="realistic"`` (the default of ``AUVDepth-v2``) is ``benchmark`` with every
    process on at its defaults: a 1 s lag on each generalized force
    (``actuator_dynamics``), noisy, biased, delayed and held measurements
    (``sensing``), a payload change (``events.payload``), waves and a current (``sea``);
    the ``tracking-v2`` objective (pitch charged and bounded at 0.5 rad) and a start
    within 0.3 m of the reference, so that the score measures tracking under the
    conditions, not a saturated approach. The v3 suites (``depth-val-v3``,
    ``depth-test-v3``) pin each condition alone and all together; the large-offset
    start is ``depth-test-v3-transient``.

    ## Version History

    - v1: the fair benchmark: the ``benchmark`` scenario (shared actuator limits,
      anti-windup, full-authority residual) and the ``tracking-v1`` reward by default;
      ``applied_tv`` in info; suites ``depth-val-v2`` / ``depth-test-v2``.
    - v0: initial release (``randomized``, unlimited actuators, ``shaped-v0``).
    """

    _core_class = _core.DepthEnv
    _renderer = "auv_gym.render.auv:AUVRenderer"
