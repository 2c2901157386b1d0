"""Golden traces: every shipped suite case and paper scenario, under every classical
controller and an open-loop action sequence, hashes to the values recorded before the
env-skeleton refactor. Any change of dynamics, reward, observation or an existing info
field (bit for bit) fails here; new info keys are not hashed.

Re-record only for an intended, versioned behaviour change:
``AUV_GYM_RECORD_GOLDEN=1 python -m pytest tests/test_golden.py``.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from auv_gym.baselines import CONTROLLERS
from auv_gym.suite import load_suite

FIXTURE = Path(__file__).parent / "golden" / "traces.json"
RECORD = os.environ.get("AUV_GYM_RECORD_GOLDEN") == "1"
SUITES = ("depth-val-v1", "depth-test-v1", "rov-test-v1")
PAPER_SCENARIOS = {"AUVDepth-v0": ("paper",), "ROVPositioning-v0": ("case1", "case2")}
# Long ROV cases are cut here: the hash still covers minutes of simulated time.
MAX_STEPS = 1200


def policies(env_id: str) -> list[tuple[str, dict[str, Any]]]:
    """(label, make kwargs): each classical controller with a zero residual, the AUV's
    reference residual, and the bare plant under a seeded open-loop action sequence."""
    out = [(name, {"base_controller": name}) for name in CONTROLLERS[env_id]]
    if env_id == "AUVDepth-v0":
        out.append(("ct-aftc-dzc/reference", {"base_controller": "ct-aftc-dzc", "action_mode": "reference"}))
    else:
        out.append(("thrusters", {"action_mode": "thrusters"}))
    return out + [("open-loop", {})]


def trace_hash(env: gym.Env, seed: int, open_loop: bool, keys: list[str] | None) -> tuple[str, list[str]]:
    """SHA-256 of the observations, rewards, flags and the numeric info fields `keys`."""
    digest = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    keys = keys or sorted(k for k, v in info.items() if k != "termination")
    rng = np.random.default_rng(seed)

    def feed(obs: np.ndarray, info: dict[str, Any], *extra: float) -> None:
        digest.update(np.ascontiguousarray(obs, dtype=np.float32).tobytes())
        digest.update(np.asarray(extra, dtype=np.float64).tobytes())
        for key in keys:
            digest.update(np.asarray(info[key], dtype=np.float64).tobytes())
        digest.update(str(info["termination"]).encode())

    feed(obs, info)
    for _ in range(MAX_STEPS):
        if open_loop:
            action = rng.uniform(-0.5, 0.5, env.action_space.shape).astype(np.float32)
        else:
            action = np.zeros(env.action_space.shape, dtype=np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        feed(obs, info, reward, terminated, truncated)
        if terminated or truncated:
            break
    return digest.hexdigest(), keys


def cases() -> list[tuple[str, str, str, int, dict[str, Any]]]:
    """(id, env_id, scenario, seed, config) of every suite case and paper scenario."""
    out = []
    for name in SUITES:
        suite = load_suite(name)
        out += [(f"{name}/{c.id}", suite.env_id, c.scenario, c.seed, c.config) for c in suite.cases]
    for env_id, scenarios in PAPER_SCENARIOS.items():
        out += [(f"{env_id}/{s}", env_id, s, 0, {}) for s in scenarios]
    return out


def compute(entry: tuple, keys: dict[str, list[str]] | None) -> tuple[dict[str, str], dict[str, list[str]]]:
    """Hashes of the case under every policy, and the info keys each hash covers."""
    case_id, env_id, scenario, seed, config = entry
    hashes, used = {}, {}
    for label, kwargs in policies(env_id):
        env = gym.make(env_id, scenario=scenario, **{**config, **kwargs})
        hashes[label], used[label] = trace_hash(env, seed, label == "open-loop", keys[label] if keys else None)
    return hashes, used


@pytest.fixture(scope="module")
def golden() -> dict[str, Any]:
    if RECORD:
        data: dict[str, Any] = {"keys": {}, "hash": {}}
        for case in cases():
            data["hash"][case[0]], data["keys"][case[1]] = compute(case, None)
        FIXTURE.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    return json.loads(FIXTURE.read_text())


@pytest.mark.parametrize("entry", cases(), ids=lambda e: e[0])
def test_trace_matches_the_recorded_hash(entry, golden):
    recorded = golden["hash"].get(entry[0])
    assert recorded is not None, f"{entry[0]} has no recorded trace; record with AUV_GYM_RECORD_GOLDEN=1"
    got, _ = compute(entry, golden["keys"][entry[1]])
    for label, want in recorded.items():
        assert got[label] == want, f"{entry[0]} under {label}: the trajectory changed"
