"""Shared fixtures of the Python-surface tests of auv-gym.

Helpers are handed out as fixtures (not imported from this module) so the test
files work with every pytest import mode.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

import auv_gym
from auv_gym.envs.depth import AUVDepthEnv

SCENARIOS = ("paper", "randomized")

# Keys of ``info`` and their documented shapes (None: a Python scalar).
INFO_SHAPES: dict[str, tuple[int, ...] | None] = {
    "time": None,
    "depth": None,
    "depth_ref": None,
    "pitch": None,
    "state": (6,),
    "tau_command": (3,),
    "tau_applied": (3,),
    "disturbance": (3,),
    "termination": None,
    "episode_seed": None,
}

TERMINATION_REASONS = {"depth_error", "pitch", "speed", "pitch_rate", "diverged"}

# An envelope no sensible trajectory of 20 s leaves, so an episode can only truncate.
WIDE_ENVELOPE = {
    "max_depth_error": 1e4,
    "max_pitch": 1e4,
    "max_speed": 1e4,
    "max_pitch_rate": 1e4,
}


@pytest.fixture(params=SCENARIOS)
def scenario(request: pytest.FixtureRequest) -> str:
    """Each scenario in turn."""
    return request.param


@pytest.fixture
def make_env() -> Iterator[Callable[..., AUVDepthEnv]]:
    """Factory ``make_env(scenario="randomized", **config)`` of bare ``AUVDepthEnv``s, closed at teardown."""
    envs: list[AUVDepthEnv] = []

    def _make(scenario: str = "randomized", **config: Any) -> AUVDepthEnv:
        env = AUVDepthEnv(scenario, **config)
        envs.append(env)
        return env

    yield _make
    for env in envs:
        env.close()


@pytest.fixture
def info_shapes() -> dict[str, tuple[int, ...] | None]:
    return dict(INFO_SHAPES)


@pytest.fixture
def termination_reasons() -> set[str]:
    return set(TERMINATION_REASONS)


@pytest.fixture
def wide_envelope() -> dict[str, float]:
    return dict(WIDE_ENVELOPE)


@pytest.fixture
def default_config() -> Callable[[str], dict[str, Any]]:
    """``default_config(scenario)`` of AUVDepth-v0 (a fresh dict per call)."""
    return lambda scenario="randomized": auv_gym.default_config("AUVDepth-v0", scenario)


def _same_info(a: dict[str, Any], b: dict[str, Any]) -> bool:
    if a.keys() != b.keys():
        return False
    for key in a:
        x, y = a[key], b[key]
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if not (isinstance(x, np.ndarray) and isinstance(y, np.ndarray)):
                return False
            if x.dtype != y.dtype or not np.array_equal(x, y):
                return False
        elif type(x) is not type(y) or x != y:
            return False
    return True


def _assert_same_transitions(first: list[tuple], second: list[tuple]) -> None:
    """Bit-identical transitions: reset tuples (obs, info) and step tuples (obs, r, term, trunc, info)."""
    assert len(first) == len(second)
    for i, (a, b) in enumerate(zip(first, second)):
        assert len(a) == len(b), f"transition {i}: {len(a)} vs {len(b)} items"
        assert a[0].dtype == b[0].dtype and np.array_equal(a[0], b[0]), f"transition {i}: observations differ"
        if len(a) == 5:
            assert type(a[1]) is type(b[1]) and a[1] == b[1], f"transition {i}: rewards {a[1]} != {b[1]}"
            assert a[2] is b[2] and a[3] is b[3], f"transition {i}: terminated/truncated differ"
        assert _same_info(a[-1], b[-1]), f"transition {i}: infos differ:\n{a[-1]}\n{b[-1]}"


@pytest.fixture
def assert_same_transitions() -> Callable[[list[tuple], list[tuple]], None]:
    return _assert_same_transitions


def _rollout(
    env: Any,
    seed: int | None,
    n_steps: int,
    action_seed: int = 0,
    action_range: float = 1.0,
) -> list[tuple]:
    """``reset(seed=seed)``, then ``n_steps`` steps of uniform random actions.

    Resets without a seed whenever an episode ends.

    Returns every transition: reset results as ``(obs, info)``, step results as
    the 5-tuple.
    """
    rng = np.random.default_rng(action_seed)
    out: list[tuple] = [env.reset(seed=seed)]
    for _ in range(n_steps):
        action = rng.uniform(-action_range, action_range, 3).astype(np.float32)
        step = env.step(action)
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


@pytest.fixture
def rollout() -> Callable[..., list[tuple]]:
    return _rollout
