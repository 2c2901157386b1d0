"""Shared fixtures of the Python-surface tests of auv-gym.

Helpers are handed out as fixtures (not imported from this module) so the test
files work with every pytest import mode.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable, Iterator
from typing import Any

import gymnasium
import numpy as np
import pytest

import auv_gym
from auv_gym.envs.depth import AUVDepthEnv
from auv_gym.conditions import pinned, processes
from auv_gym.registry import ENV_IDS, PAPER_A_CONTROLLERS, PAPER_B_CONTROLLERS, SPECS

PAPER_CONTROLLERS = PAPER_A_CONTROLLERS + PAPER_B_CONTROLLERS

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
        action = rng.uniform(-action_range, action_range, env.action_space.shape).astype(np.float32)
        step = env.step(action)
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


@pytest.fixture
def rollout() -> Callable[..., list[tuple]]:
    return _rollout


# --------------------------------------------------------------------------- every registered env
#
# The contract tests (tests/test_contract_*.py) run on every env of auv_gym.registry,
# with configurations derived from its registry line, so a new env is covered by
# adding its EnvSpec.

# 5 agent steps per episode at the default control_dt: episodes end (and autoreset) often.
SHORT = {"episode_time": 0.25}


def registry_configs(env_id: str) -> dict[str, dict[str, Any]]:
    """The configurations of ``env_id`` the contract tests run on, by test id: ``plain``
    (no keywords) and, where the env has base controllers, its last (most complete)
    one with each residual variant of the registry (``{base}-{mode}``)."""
    spec = SPECS[env_id]
    configs: dict[str, dict[str, Any]] = {"plain": {}}
    if spec.controllers:
        # The last paper controller: a tuned preset is the same controller with other
        # gains (its expansion is tested in test_benchmark.py).
        base = [c for c in spec.controllers if c in PAPER_CONTROLLERS][-1]
        for mode, (_, kwargs) in spec.residual_variants.items():
            configs[f"{base}-{mode}"] = {"base_controller": base, **kwargs}
    return configs


@functools.cache
def registry_scenarios(env_id: str) -> tuple[str, ...]:
    """The scenarios of ``env_id`` the contract tests run on: those its benchmark suites
    (the registry's ``suites``) use, the env's default scenario first."""
    from auv_gym.suite import load_suite

    default = SPECS[env_id].default_scenario
    used = {case.scenario for name in SPECS[env_id].suites.values() for case in load_suite(name).cases}
    return (default, *sorted(used - {default}))


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """A test that takes ``env_config`` runs once per registered env and configuration
    of :func:`registry_configs`, and one that takes ``env_scenario`` once per scenario of
    :func:`registry_scenarios` (with ``env_config`` too: every pair); each gets the
    env's id as ``env_id``."""
    names = [name for name in ("env_scenario", "env_config") if name in metafunc.fixturenames]
    if not names:
        return
    params = []
    for env_id in ENV_IDS:
        scenarios = registry_scenarios(env_id) if "env_scenario" in names else (None,)
        configs = registry_configs(env_id).items() if "env_config" in names else [(None, None)]
        for scenario in scenarios:
            for config_name, config in configs:
                values = {"env_scenario": scenario, "env_config": config}
                ids = [env_id] + [x for x in (scenario, config_name) if x is not None]
                params.append(pytest.param(env_id, *(values[name] for name in names), id="-".join(ids)))
    metafunc.parametrize(("env_id", *names), params)


@pytest.fixture
def short() -> dict[str, Any]:
    return dict(SHORT)


def _env_class(env_id: str) -> type:
    module, name = SPECS[env_id].entry_point.split(":")
    return getattr(importlib.import_module(module), name)


@pytest.fixture
def env_class() -> Callable[[str], type]:
    """``env_class(env_id)``: the single-env class of the registry's entry point."""
    return _env_class


@pytest.fixture
def make_bare() -> Iterator[Callable[..., Any]]:
    """Factory ``make_bare(env_id, scenario=None, **config)`` of bare single envs (the
    class itself, no Gymnasium wrappers; the env's default scenario unless given),
    closed at teardown."""
    envs: list[Any] = []

    def _make(env_id: str, scenario: str | None = None, **config: Any) -> Any:
        env = _env_class(env_id)(scenario or SPECS[env_id].default_scenario, **config)
        envs.append(env)
        return env

    yield _make
    for env in envs:
        env.close()


# Factors of the default envelope's ``max_*`` limits, loosest first.
_TIGHTENING = (0.5, 0.35, 0.25, 0.18, 0.12, 0.08, 0.05, 0.035, 0.025, 0.018, 0.012)
# Tried, loosest first, only where no factor above qualifies (the -v2 envs, whose small
# initial offsets make the step from none to every env terminating steep).
_FINER = (0.24, 0.23, 0.22, 0.2, 0.16, 0.14, 0.1, 0.07, 0.06)
_TERMINATING: dict[str, dict[str, Any]] = {}


def _terminating(env_id: str, config: dict[str, Any] | None = None) -> dict[str, Any]:
    """Keywords under which random actions end some short episodes early and let others
    run to truncation: 0.5 s episodes and every ``max_*`` limit of the env's default
    envelope times the loosest factor of ``_TIGHTENING`` (then ``_FINER``) for which a probe (4 envs seeded
    11, 45 steps of uniform random actions, seed 1) sees at least 4 of each. Derived
    from the env's own defaults, so it needs nothing per env; cached per configuration."""
    config = dict(config or {})
    key = repr((env_id, sorted(config.items())))
    if key not in _TERMINATING:
        limits = {
            name: value
            for name, value in auv_gym.default_config(env_id)["envelope"].items()
            if name.startswith("max_")
        }
        assert limits, f"{env_id}: the default envelope has no max_* limits to tighten"
        for factor in (*_TIGHTENING, *_FINER):
            envelope = {name: value * factor for name, value in limits.items()}
            kwargs = {"episode_time": 0.5, "envelope": envelope}
            env = gymnasium.make_vec(
                env_id, num_envs=4, vectorization_mode="vector_entry_point", **kwargs, **config
            )
            env.reset(seed=11)
            rng = np.random.default_rng(1)
            terminations = truncations = 0
            for _ in range(45):
                _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
                terminations += int(term.sum())
                truncations += int((trunc & ~term).sum())
            env.close()
            if terminations >= 4 and truncations >= 4:
                _TERMINATING[key] = kwargs
                break
        else:
            pytest.fail(f"{env_id} {config}: no tightened envelope gives early terminations and truncations")
    return {k: (dict(v) if isinstance(v, dict) else v) for k, v in _TERMINATING[key].items()}


@pytest.fixture
def terminating() -> Callable[..., dict[str, Any]]:
    """``terminating(env_id, config=None)``: make keywords (``episode_time`` and
    ``envelope``) under which random actions end some episodes early (see ``_terminating``)."""
    return _terminating


# --------------------------------------------------------------------------- vector env vs SyncVectorEnv


def _assert_same_vector_info(native: dict[str, Any], reference: dict[str, Any], path: str = "info") -> None:
    """Same keys, same ``_key`` masks, and bit-identical values (dtypes and shapes
    included) wherever the mask is set, recursing into ``final_info``."""
    assert native.keys() == reference.keys(), f"{path}: keys {sorted(native)} != {sorted(reference)}"
    for key in native:
        if key.startswith("_"):
            continue
        mask_key = f"_{key}"
        assert mask_key in native, f"{path}: {key!r} has no mask"
        mask = reference[mask_key]
        assert native[mask_key].dtype == np.bool_, f"{path}.{mask_key}: dtype {native[mask_key].dtype}"
        assert np.array_equal(native[mask_key], mask), f"{path}.{mask_key}: {native[mask_key]} != {mask}"
        x, y = native[key], reference[key]
        where = f"{path}[{key!r}]"
        if isinstance(y, dict):
            assert isinstance(x, dict), where
            _assert_same_vector_info(x, y, where)
        elif key == "final_obs":
            for i in np.flatnonzero(mask):
                assert x[i].dtype == y[i].dtype and np.array_equal(x[i], y[i]), f"{where}[{i}]"
        else:
            assert isinstance(x, np.ndarray), f"{where}: {type(x)}"
            assert x.dtype == y.dtype, f"{where}: dtype {x.dtype} != {y.dtype}"
            assert x.shape == y.shape, f"{where}: shape {x.shape} != {y.shape}"
            if x.dtype == object:
                assert list(x[mask]) == list(y[mask]), f"{where}: {x} != {y}"
            else:
                assert np.array_equal(x[mask], y[mask]), f"{where}: {x} != {y}"


def _assert_same_vector_reset(native: tuple, reference: tuple) -> None:
    assert native[0].dtype == reference[0].dtype == np.float32
    assert np.array_equal(native[0], reference[0]), "reset observations differ"
    _assert_same_vector_info(native[1], reference[1], "reset info")


def _assert_same_vector_step(native: tuple, reference: tuple, step: int = -1) -> None:
    obs, rew, term, trunc, info = native
    r_obs, r_rew, r_term, r_trunc, r_info = reference
    assert obs.dtype == r_obs.dtype == np.float32
    assert np.array_equal(obs, r_obs), f"step {step}: observations differ"
    assert rew.dtype == r_rew.dtype and np.array_equal(rew, r_rew), f"step {step}: rewards {rew} != {r_rew}"
    assert term.dtype == trunc.dtype == np.bool_
    assert np.array_equal(term, r_term), f"step {step}: terminated {term} != {r_term}"
    assert np.array_equal(trunc, r_trunc), f"step {step}: truncated {trunc} != {r_trunc}"
    _assert_same_vector_info(info, r_info, f"step {step} info")


def _run_vector_pair(native: Any, reference: Any, n_steps: int, action_seed: int = 0, scale: float = 1.0):
    """Steps both with the same uniform random actions, comparing every step; returns
    per-env counts of (terminations, truncations)."""
    rng = np.random.default_rng(action_seed)
    terminations = np.zeros(native.num_envs, dtype=int)
    truncations = np.zeros(native.num_envs, dtype=int)
    for t in range(n_steps):
        actions = rng.uniform(-scale, scale, native.action_space.shape).astype(np.float32)
        got = native.step(actions.copy())
        _assert_same_vector_step(got, reference.step(actions.copy()), t)
        terminations += got[2]
        truncations += got[3] & ~got[2]
    return terminations, truncations


@pytest.fixture
def assert_same_vector_info() -> Callable[..., None]:
    return _assert_same_vector_info


@pytest.fixture
def assert_same_vector_reset() -> Callable[[tuple, tuple], None]:
    return _assert_same_vector_reset


@pytest.fixture
def assert_same_vector_step() -> Callable[..., None]:
    return _assert_same_vector_step


@pytest.fixture
def run_vector_pair() -> Callable[..., tuple[np.ndarray, np.ndarray]]:
    return _run_vector_pair


def _condition_on(env_id: str, condition: str) -> dict[str, Any]:
    """``gym.make`` keywords with ``condition`` on at its defaults (events early in the
    episode) and every other process pinned off (so the -v2 envs, everything on by
    default, test it alone), under the env's last paper controller where it has one."""
    prefix = {"events": "events.", "sea": "sea."}.get(condition, condition)
    kwargs = pinned(env_id, {p for p in processes(env_id) if p.startswith(prefix)})
    if condition == "actuator_dynamics":
        kwargs["actuator_dynamics"]["rate_limited"] = True
    elif condition == "sea":
        # The current changing early in the episode.
        kwargs["sea"]["current"].update(change_time_range=[0.1, 0.6], ramp_duration_range=[0.0, 0.2])
    elif condition == "events":
        for section in kwargs["events"].values():
            section["time_range"] = [0.1, 0.6]
    bases = [c for c in SPECS[env_id].controllers if c in PAPER_CONTROLLERS]
    return {**kwargs, "base_controller": bases[-1]} if bases else kwargs


@pytest.fixture
def condition_off() -> Callable[[str, str], dict[str, Any]]:
    """``gym.make`` keywords that switch off config section ``key``'s processes
    (``actuator_dynamics``, ``sensing``, ``events`` or ``sea``): merged over
    :func:`condition_on`'s, they give the same env without the condition."""
    return lambda env_id, key: {key: pinned(env_id, ())[key]}


@pytest.fixture
def condition_on() -> Callable[[str, str], dict[str, Any]]:
    """``gym.make`` keywords with a realistic condition on (``actuator_dynamics``,
    ``sensing``, ``events`` or ``sea``), under the env's last paper controller."""
    return _condition_on
