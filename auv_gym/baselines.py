"""Paper A's classical controllers as baselines: a standalone closed-loop run and
an SB3-style policy object.

A classical controller runs inside Rust at the physics rate. As a policy it is the
residual env (``base_controller=name``) driven by a zero residual, which
reproduces :func:`simulate_base` bit for bit (tested), so
``stable_baselines3.common.evaluation.evaluate_policy`` and any SB3-style loop
can evaluate it alongside learned agents on exactly the same cases.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from auv_gym import _core
from auv_gym._config import rename_keys, to_json
from auv_gym._seeding import master_seed_of
from auv_gym.errors import ConfigError
from auv_gym.registry import PAPER_A_CONTROLLERS, PAPER_B_CONTROLLERS, SPECS, env_of_controller

PAPER_B_LABELS = {"smc": "SMC (boundary layer)", "afsmc": "AFSMC (adaptive fuzzy SMC)"}

CONTROLLERS = {env_id: spec.controllers for env_id, spec in SPECS.items()}
"""The classical base controllers of each registered env (its MPC bases are ``spec.predictive``)."""

PAPER_A_LABELS = {
    "ct": "Example 1: CT",
    "ct-aftc": "Example 2: CT + AFTC",
    "ct-dzc": "Example 3: CT + DZC",
    "ct-aftc-dzc": "Example 4: CT + AFTC + DZC",
}


def simulate_base(
    name: str, /, scenario: str = "paper", seed: int = 0, duration: float = 20.0, **config: Any
) -> dict[str, np.ndarray]:
    """Run controller ``name`` alone for ``duration`` seconds of the episode that
    ``env.reset(seed=seed)`` starts (the same plant, dead zone, disturbance and reference).

    Returns float64 arrays sampled at every physics step: ``time``, ``x``, ``depth``,
    ``pitch``, ``u``, ``w``, ``q``, ``depth_ref``, ``tau1..3`` (command),
    ``tau_applied1..3``, ``disturbance1..3``, ``tau_ct1..3``, ``y_f``, ``tau_f1..3``,
    ``b_minus_hat1..3``, ``b_plus_hat1..3``, ``command_change`` and
    ``channels_in_band``. ``config`` takes the same keys as ``gymnasium.make``.
    """
    if name not in PAPER_A_CONTROLLERS:
        err = ConfigError(f"unknown controller {name!r}; choose one of {PAPER_A_CONTROLLERS}", field="base_controller")
        raise err
    overrides = dict(rename_keys(config, _core.DepthEnv.renamed_keys, warn=True), base_controller=name)
    physics_dt = float(overrides.get("physics_dt", 0.001))
    steps = int(round(duration / physics_dt))
    if not (np.isfinite(duration) and duration > 0):
        err = ConfigError(f"duration must be finite and > 0, got {duration}", field="duration")
        raise err
    return _core.simulate_base(scenario, to_json(overrides), master_seed_of(int(seed)), steps)


def simulate_rov(
    name: str, /, scenario: str = "case1", seed: int = 0, duration: float | None = None, **config: Any
) -> dict[str, np.ndarray]:
    """Run ROV controller ``name`` (``"smc"`` or ``"afsmc"``) alone, like :func:`simulate_base`.

    ``duration`` defaults to the scenario's episode time. Returns 1 kHz arrays: ``time``,
    the state ``x y z psi vx vy vz wz``, ``<axis>_ref``, ``tau_<axis>`` (requested force),
    ``tau_applied_<axis>``, ``disturbance_<axis>``, ``base_<axis>`` (controller output),
    ``fuzzy_<axis>``, ``switching_<axis>``, ``s_<axis>``, ``u1..8`` (thruster commands),
    ``thrust1..8`` (after the dead zones), ``command_change`` and ``channels_in_band``.
    """
    if name not in PAPER_B_CONTROLLERS:
        err = ConfigError(f"unknown ROV controller {name!r}; choose one of {PAPER_B_CONTROLLERS}", field="base_controller")
        raise err
    overrides = dict(rename_keys(config, _core.RovEnv.renamed_keys, warn=True), base_controller=name)
    if duration is None:
        from auv_gym import default_config

        duration = float(overrides.get("episode_time", default_config("ROVPositioning-v0", scenario)["episode_time"]))
    if not (np.isfinite(duration) and duration > 0):
        err = ConfigError(f"duration must be finite and > 0, got {duration}", field="duration")
        raise err
    steps = int(round(duration / float(overrides.get("physics_dt", 0.001))))
    return _core.simulate_rov(scenario, to_json(overrides), master_seed_of(int(seed)), steps)


class BaseControllerPolicy:
    """A classical controller with stable-baselines3's ``predict`` interface.

    It outputs the zero residual, so it must be used with an env made with
    ``base_controller=controller`` (use :meth:`make_env`). Paper A's controllers
    drive ``AUVDepth-v0`` (``action_dim`` 3 for ``action_mode="force"``, 1 for
    ``"reference"``, 6 for ``"gains"``), Paper B's ``ROVPositioning-v0`` (4 in force
    mode, 8 with thruster commands or gains).
    """

    def __init__(
        self, controller: str, action_dim: int | None = None, env_id: str | None = None, mode: str | None = None
    ) -> None:
        owner = env_of_controller(controller) if env_id is None else SPECS.get(env_id)
        if owner is None or controller not in owner.controllers + owner.predictive:
            known = CONTROLLERS if owner is None else owner.controllers + owner.predictive
            raise ConfigError(f"unknown controller {controller!r}; choose one of {known}", field="base_controller")
        variants = owner.residual_variants
        if mode is None:
            # The first mode of that length (thruster commands before gains on the ROV).
            lengths = {v.length: m for m, v in reversed(variants.items())}
            if action_dim is not None and action_dim not in lengths:
                raise ConfigError(
                    f"{owner.id} has no residual of length {action_dim}; lengths: {sorted(lengths)}",
                    field="action_dim",
                )
            mode = next(iter(variants)) if action_dim is None else lengths[action_dim]
        variant = owner.residual(mode)
        if action_dim is not None and action_dim != variant.length:
            raise ConfigError(f"residual mode {mode!r} has length {variant.length}, not {action_dim}", field="action_dim")
        self.controller = controller
        self.env_id = owner.id
        self.mode = mode
        self.action_dim = variant.length

    def env_kwargs(self) -> dict[str, Any]:
        """The ``gymnasium.make`` keywords the policy's env needs."""
        return {"base_controller": self.controller, **SPECS[self.env_id].residual(self.mode).kwargs}

    def make_env(self, **kwargs: Any) -> gym.Env:
        """``gymnasium.make(self.env_id, **kwargs)`` with this controller as the base."""
        return gym.make(self.env_id, **{**kwargs, **self.env_kwargs()})

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """Zero residual for a single observation (1-D) or a batch (2-D)."""
        obs = np.asarray(observation)
        shape = (obs.shape[0], self.action_dim) if obs.ndim == 2 else (self.action_dim,)
        return np.zeros(shape, dtype=np.float32), state

    def __repr__(self) -> str:
        return f"BaseControllerPolicy({self.controller!r}, mode={self.mode!r}, action_dim={self.action_dim})"
