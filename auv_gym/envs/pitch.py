"""``AUVPitch-v0``: pitch tracking of the REMUS 100 with the pitch moment alone."""

from __future__ import annotations

from auv_gym import _core
from auv_gym.envs._native import NativeSingleEnv


class AUVPitchEnv(NativeSingleEnv):
    r"""Pitch tracking of a REMUS 100 AUV with the pitch moment alone.

    ## Description

    The vertical-plane REMUS plant of ``AUVDepth-v0`` (full 3x3 mass matrix,
    quadratic drag with lift and Munk terms, Coriolis terms, per-coefficient
    uncertainty, the asymmetric dead zone, optional saturation and a disturbance),
    with no surge or heave command (``surge_force``, default 0 N, is held constant):
    the agent commands the pitch moment :math:`\tau_3` and tracks a sinusoidal
    pitch reference :math:`\theta_d(t) = \theta_0 + A \sin(2\pi t / T + \varphi)`.
    It exists as the smallest task written against the env skeleton only (one Rust
    task module, one class file, one registry line); it has no paper and no base
    controller.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the pitch moment :math:`\tau_3` in units of
    ``action_scale`` (50 N m). Finite values outside [-1, 1] are clipped; NaN/inf raise
    :class:`auv_gym.errors.ActionError`.

    ## Observation Space

    ``Box(-clip, clip, (6,), float32)``, ``clip = observation.clip`` (5, in (0, 1e6]
    as in every env, so the float32 bounds stay finite):

    | Num | Observation | Scale |
    |-----|-------------|-------|
    | 0 | pitch error :math:`\theta_d - \theta` | ``observation.pitch_scale`` (0.5 rad) |
    | 1 | pitch-rate error :math:`\dot\theta_d - q` | ``pitch_rate_scale`` (0.5 rad/s) |
    | 2 | pitch :math:`\theta` | ``pitch_scale`` |
    | 3 | pitch rate q | ``pitch_rate_scale`` |
    | 4 | surge deviation :math:`u - u_0` | ``surge_scale`` (1 m/s) |
    | 5 | previous action | 1 |

    ## Rewards

    :math:`r = 1 - \sum_i w_i c_i` with each cost in [0, 1] (weights in ``reward``):
    :math:`c_{pitch} = \min(|\theta_d - \theta| / 0.3, 1)` (0.6),
    :math:`c_{rate} = \min(|\dot\theta_d - q| / 0.5, 1)` (0.2), the effort
    :math:`a^2` (0.1) and the action change :math:`(a - a_{prev})^2 / 4` (0.1).
    Each weighted term is in ``info`` as ``reward_<term>`` (:math:`-w_i c_i`), so
    ``reward = 1 + sum(info["reward_*"])``. A diverged step gets the minimum.

    ## Starting State

    ``scenario="randomized"`` (default): pitch U(-0.2, 0.2) rad, surge 2 m/s, the
    reference amplitude U(0, 0.2) rad and phase U(0, 2 pi), hydrodynamic coefficients
    times U(0.75, 1.25), mass and inertia times U(0.9, 1.1), dead-zone break points
    times U(0.5, 2.5), a Gauss-Markov disturbance with amplitude times U(0, 1.5).
    ``scenario="nominal"``: the nominal plant and dead zone, no draws.

    ## Episode End

    - Truncation: after ``episode_time`` (10 s, 200 steps).
    - Termination (``info["termination"]``): ``"pitch_error"``
      (:math:`|\theta_d - \theta| > 1` rad), ``"pitch_rate"`` (:math:`|q| > 3` rad/s),
      ``"diverged"``. Stepping after the end raises
      :class:`auv_gym.errors.ResetNeededError`.

    ## Arguments

    ``gymnasium.make("AUVPitch-v0", scenario="randomized", **config)``: every key of
    ``auv_gym.default_config("AUVPitch-v0")`` (``plant``, ``uncertainty``,
    ``dead_zone``, ``saturation``, ``actuator_dynamics``, ``sensing``, ``events`` and
    ``sea`` (all off; as in ``AUVDepth-v0``),
    ``disturbance``, ``surge_force``, ``action_scale``,
    ``reference``, ``initial``, ``observation``, ``reward``, ``envelope`` and the
    timing keys), with unknown keys rejected by key path as in ``AUVDepth-v0``.

    ## Reset options

    ``reset(options={"config": {...}})`` and ``reset(options={"case": case})``: see
    :meth:`auv_gym.envs._native.NativeSingleEnv.reset`.

    ## Rendering

    ``render_mode="rgb_array"`` (or ``"human"`` with a display): the hull at its pitch
    over a dashed outline at the reference pitch, the last 10 s of pitch and
    reference, and the force channels against the dead band.

    ## Info

    With ``info="lean"`` (a ``make`` keyword; ``"full"`` is the default) only
    ``termination`` and ``episode_seed`` are given, for training (README, "Lean info").
    The full info:

    ``time``, ``pitch``, ``pitch_ref`` [rad], ``state`` (x, z, theta, u, w, q),
    ``tau_command``, ``tau_applied``, ``disturbance`` (3 each), ``command_tv``,
    ``dead_band_fraction``, ``reward_pitch``, ``reward_pitch_rate``,
    ``reward_effort``, ``reward_rate``, ``termination`` and ``episode_seed``.

    ## Version History

    - v0: initial release.
    """

    _core_class = _core.PitchEnv
    _renderer = "auv_gym.render.pitch:PitchRenderer"
