"""``ROVPositioning-v0``: dynamic positioning of Paper B's 4-DOF, 8-thruster ROV."""

from __future__ import annotations

from auv_gym import _core
from auv_gym.envs._native import NativeSingleEnv


class ROVPositioningEnv(NativeSingleEnv):
    r"""Dynamic positioning of a 4-DOF ROV with eight dead-zone thrusters.

    ## Description

    Paper B's TUHH ROV (``EQUATIONS.md`` Part B): pose :math:`x = [x, y, z, \psi]`
    (NED, yaw about z) and body velocities :math:`v = [v_x, v_y, v_z, \omega_z]`,

    .. math:: M \dot v + k(v) + h(v) + d = \tau = B T, \quad \dot x = J(\psi) v

    with M = diag{80, 80, 100, 8}, quadratic damping h(v) = [125, 175, 250, 12.5]
    :math:`\cdot v|v|`, the Coriolis term k(v), and eight thrusters (four vectored
    horizontal, four vertical; B of EQUATIONS.md B.1). Each thruster has its own
    Bessa dead zone on the command :math:`u = \Omega|\Omega|` (Eq. 3: slopes
    :math:`m_l, m_r`, break points :math:`\delta_l \le 0 \le \delta_r`). The
    disturbance d is U(-3, 3) per component, drawn at every 1 ms physics step
    (body frame). The plant integrates with RK4 at ``physics_dt`` (1 ms) in Rust; the
    agent acts every ``control_dt`` (0.05 s); a base controller runs at
    ``controller.period`` (2 ms, 500 Hz, zero-order hold) as in the paper.

    ## Action Space

    ``action_mode="force"`` (default): ``Box(-1, 1, (4,))``, body-frame generalized
    forces times ``action.force_scale`` ([40, 40, 40 N, 10 N m]), allocated to the
    thrusters by the pseudo-inverse :math:`T = B^T (B B^T)^{-1} \tau` and converted to
    commands with the estimated slopes (0.9). ``action_mode="thrusters"``:
    ``Box(-1, 1, (8,))``, the eight commands times ``action.thruster_scale`` (20).
    Finite values outside [-1, 1] are clipped.

    ## Observation Space

    ``Box(-5, 5, (n,), float32)``, all in the body frame, scaled and clipped: the pose
    error (4), the velocity error (4), the body velocity (4), the pose error at each
    look-ahead time of ``observation.preview`` (4 each; default 1 s and 3 s), the
    previous action, and, with a base controller, its command in action units. That
    is 24 components in force mode without a base, 28 with one.

    ## Rewards

    :math:`r = 1 - \sum_i w_i c_i` with each cost in [0, 1]: position error
    (weight 0.6, saturating at 2 m), yaw error (0.1, 0.5 rad), velocity (0.1,
    0.5 m/s), effort :math:`|a|^2/n` (0.1) and rate :math:`|a - a_{prev}|^2/4n` (0.1).

    ## Starting State and scenarios

    - ``"case1"``: Paper B's regulation from rest at the origin to
      [2.5, 2, 0, pi/2], 60 s.
    - ``"case2"``: the five waypoints of Paper B over 150 s with yaw held at 0
      (quintic rest-to-rest blends over 30 s segments; ``reference.blend="steps"``
      for step set-points), 180 s.
    - ``"randomized"`` (default): a random 3-waypoint path, plant +-25 %, random
      dead zones and disturbance, random initial state, 30 s.

    ## Episode End

    Truncation at ``episode_time``; termination (reason in ``info["termination"]``)
    when the position error exceeds 10 m (``"position_error"``), the speed 3 m/s
    (``"speed"``), the yaw rate 3 rad/s (``"yaw_rate"``), or the state diverges
    (``"diverged"``).

    ## Base controller and residual RL

    ``base_controller="smc"`` (boundary-layer sliding mode, Slotine) or ``"afsmc"``
    (Paper B's adaptive fuzzy sliding mode, 7 TSK rules): the action becomes a
    residual on the base, by ``action_mode``:

    - ``"force"`` (default): ``Box(-1, 1, (4,))``, added to the base force before
      allocation (times ``residual.force_scale``, [10, 10, 10, 2.5]);
    - ``"thrusters"``: ``Box(-1, 1, (8,))``, added to the base's thruster commands
      after allocation (times ``residual.thruster_scale``, 5);
    - ``"gains"``: ``Box(-1, 1, (8,))``, gain scheduling: the base's sliding-surface
      slopes :math:`\lambda_i` (x, y, z, psi) and then its switching gains
      :math:`K_i` are multiplied by :math:`g^{a}` with :math:`g` =
      ``residual.gain_range`` (4: factors in [0.25, 4]), set every agent step and
      held; the observation carries the base force (4). Requires a base controller.

    A zero residual (in gains mode a = 0, factors of exactly 1) reproduces the
    controller alone bit for bit (``auv_gym.baselines.simulate_rov``).

    ## Arguments

    Every key of ``auv_gym.default_config("ROVPositioning-v0", scenario)``, nested
    dicts merged key by key (``plant``, ``uncertainty``, ``thrusters``,
    ``actuator_dynamics`` (off: a first-order lag of each thruster command, 0.05 s, and
    an optional rate limit, ahead of the limit and the dead zones), ``sensing`` (off),
    ``events`` (off: ``payload``, ``thruster_fault``), ``sea`` (off: ``current``), ``disturbance``, ``reference``, ``initial``, ``action``, ``residual``,
    ``observation``, ``reward``, ``envelope``, ``controller``, ``physics_dt``,
    ``control_dt``, ``episode_time``, ``action_mode`` (also the AUV's key),
    ``base_controller``). Unknown keys, wrong types and invalid values raise the errors
    of ``auv_gym.errors`` naming the key path; ``observation.clip`` lies in (0, 1e6].

    ## Info

    With ``info="lean"`` (a ``make`` keyword; ``"full"`` is the default) only
    ``termination`` and ``episode_seed`` are given, for training (README, "Lean info").
    The full info:

    ``time``, ``pose`` (4), ``pose_ref`` (4), ``state`` (8, the true state), with
    ``sensing`` on ``measured_state`` (8, what the base controller and the agent see),
    ``tau_command`` (4),
    ``thrust_command`` (8, u), ``thrust_applied`` (8, after the dead zones),
    ``disturbance`` (4, mean over the step), ``command_tv`` (total variation of the
    thruster commands over the step's physics steps), ``applied_tv`` (of the applied
    thrust), ``dead_band_fraction``, the
    weighted reward terms ``reward_position``, ``reward_yaw``, ``reward_velocity``,
    ``reward_effort`` and ``reward_rate`` (each :math:`-w_i c_i`, so
    ``reward = 1 + sum(info["reward_*"])``), ``termination``, ``episode_seed``; with a base controller ``base_command``,
    ``base_model``, ``base_fuzzy``, ``base_switching``, ``base_gain``, ``base_s``.

    ## Reset options

    ``options={"config": {...}}`` overrides the configuration for one episode, e.g.
    a pinned start ``{"initial": {"randomize": False, "pose": [1.0, 0.0, 0.5, 0.0]}}``; ``options={"case": case}`` replays one benchmark case bit for bit.
    The next plain reset returns to the env's own configuration; see
    :meth:`auv_gym.envs._native.NativeSingleEnv.reset` for exactly what is kept and rejected.

    ## Rendering

    ``render_mode="rgb_array"`` or ``"human"`` (see
    :meth:`~auv_gym.envs._native.NativeSingleEnv.render`).
    The ROV frame is a top view with a depth strip: the eight thrusters with their
    commands, marked where a command sits inside its dead zone.

    ## Benchmark scenario and reward

    ``scenario="benchmark"`` (the default of ``ROVPositioning-v1``) is ``randomized``
    with every thruster command limited to 30 (``thrusters.saturate``,
    ``command_limit``) for every command path; the agent's full range maps onto it
    (``action.thruster_scale`` = 30, ``action.force_scale`` = [70, 70, 100, 35], about
    the largest body force the limited thrusters deliver), and a residual has the same
    authority. AFSMC's fuzzy adaptation freezes on a DOF while a thruster acting on it
    saturates (``controller.anti_windup``). The default reward there is
    ``reward.kind="tracking-v1"``: minus the increment of
    :math:`J = \mathrm{IAE}_{pos} + \mathrm{IAE}_{yaw} + \lambda_{tv} \mathrm{TV} +
    \lambda_e \int \|T_{applied} / 30\|^2 dt` (position error norm plus yaw error at
    1 m per rad; TV of the applied thrust), terminations charged the time left at
    ``envelope.max_position_error`` + pi. ``base_controller`` also takes
    ``"smc-tuned"`` / ``"afsmc-tuned"`` (lambda, eta, phi tuned on ``rov-val-v2``) and
    ``"oracle"``: computed torque on the episode's true plant (its drawn masses and
    damping; an event that changes them later is not known), written as the SMC with
    the true coefficients as its design model and no model spread, its thruster
    commands through the exact inverse of each thruster's true dead zone. It shows the
    headroom of perfect model knowledge and is never a baseline.

    ## Realistic scenario

    ``scenario="realistic"`` (the default of ``ROVPositioning-v2``) is ``benchmark``
    with every process on at its defaults: a 0.05 s lag per thruster
    (``actuator_dynamics``), noisy, biased, delayed and held measurements
    (``sensing``), a payload change and a thruster fault (``events``) and a current
    (``sea.current``); the ``tracking-v2`` objective and a start within 0.2 m and 0.1
    rad of the path's origin. The v3 suites (``rov-val-v3``, ``rov-test-v3``) pin each
    condition alone and all together; the large-offset start is
    ``rov-test-v3-transient``.

    ## Version History

    - v1: the fair benchmark (``benchmark`` scenario, ``tracking-v1`` reward, anti-windup,
      ``applied_tv``); suites ``rov-val-v2`` / ``rov-test-v2``.
    - v0: initial release.
    """

    _core_class = _core.RovEnv
    _renderer = "auv_gym.render.rov:ROVRenderer"
