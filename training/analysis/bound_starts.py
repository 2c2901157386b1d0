"""Action sequences replayed through the env, and the MPC bases' episodes as starts of
the hindsight bound's refinement.

An MPC base (``base_controller="mpc"`` or a tuned MPC preset) is a causal controller, so
the bound, which knows the future, must end no higher on any case. The planner alone
does not promise that (its refinement is local), so the bound refines from each MPC's
own episode too: the actions the MPC env applies at a zero agent action (its planned
residual), replayed as a residual on the MPC's base alone (the same preset with
``mpc=None``), which earns the same rewards bit for bit (checked: a replay that differs
is an error).
"""

from __future__ import annotations

import dataclasses
import json
import time
from typing import Any

import numpy as np

from auv_gym.suite import Case
from training.evaluation.policies import Policy
from training.evaluation.rollout import Trace, run_case


class ReplayPolicy(Policy):
    """A planned action sequence, replayed step by step (float32, as planned)."""

    def __init__(self, actions: np.ndarray, env_kwargs: dict[str, Any]) -> None:
        super().__init__(label="bound", env_kwargs=env_kwargs, oracle=True)
        self.actions = np.asarray(actions, np.float32)
        self.step = 0

    def start(self) -> None:
        self.step = 0

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.step >= len(self.actions):
            raise RuntimeError(f"the replay ran past the {len(self.actions)} planned steps")
        a = self.actions[self.step]
        self.step += 1
        return a


@dataclasses.dataclass(frozen=True)
class MpcStart:
    """One MPC base's episode of a case, as a residual on its own base."""

    preset: str
    base_kwargs: dict[str, Any]
    """The env keywords of the MPC's base alone, on which ``actions`` replay."""
    actions: np.ndarray
    """(steps, action_dim) float64, each exact in float32."""
    trace: Trace
    seconds: float
    """The MPC episode's wall time [s]."""

    @property
    def total(self) -> float:
        """The episode's return, summed in step order (as the planner sums it)."""
        return float(sum(self.trace.rewards.tolist()))


def base_of(preset: str) -> dict[str, Any]:
    """The env keywords of MPC preset ``preset``'s base controller alone."""
    return {"base_controller": preset, "mpc": None}


def mpc_start(case: Case, env_id: str, preset: str) -> MpcStart:
    """The MPC base ``preset``'s episode of ``case`` at a zero agent action, replayed on
    its base alone (:func:`base_of`)."""
    env = case.make_env(env_id, base_controller=preset)
    env.reset(seed=case.seed)
    core = env.unwrapped._core
    n = env.action_space.shape[0]
    zero = np.zeros(n, np.float32)
    actions: list[list[float]] = []
    rewards: list[float] = []
    t0 = time.perf_counter()
    while True:
        _, reward, terminated, truncated, _ = env.step(zero)
        # The applied action (agent action plus planned residual, clipped) is the one the
        # step saved as the next observation's previous action.
        actions.append(json.loads(core.get_state())["episode"]["prev_action"][:n])
        rewards.append(reward)
        if terminated or truncated:
            break
    seconds = time.perf_counter() - t0
    env.close()
    kwargs = base_of(preset)
    trace = run_case(ReplayPolicy(np.array(actions), kwargs), case, env_id)
    if not np.array_equal(trace.rewards, rewards):
        raise RuntimeError(f"case seed {case.seed}: {preset}'s actions replayed on its base earn "
                           f"{trace.rewards.sum()!r}, not its {float(np.sum(rewards))!r}")
    return MpcStart(preset, kwargs, np.array(actions, np.float64), trace, seconds)


def config_of(case: Case, env_id: str, kwargs: dict[str, Any]) -> dict[str, Any]:
    """The resolved configuration of ``case``'s env under ``kwargs``, less its MPC: two
    envs with equal ones replay the same residual actions alike."""
    env = case.make_env(env_id, **kwargs)
    env.reset(seed=case.seed)
    cfg = json.loads(env.unwrapped._core.get_state())["cfg"]
    env.close()
    cfg.pop("mpc", None)
    return cfg
