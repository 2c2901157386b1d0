"""Property-based reliability tests of the public surface of both envs (hypothesis).

* Configuration fuzzing: ``gymnasium.make`` keywords built from the documented keys of
  ``auv_gym.default_config`` with wrong types, extreme and invalid values. Building
  either works or raises a documented ``auv_gym.errors`` class (never pyo3's
  ``PanicException``, which derives from ``BaseException``); a built env gives finite
  observations inside its space, finite rewards and documented termination reasons.
* Action fuzzing of single and native vector envs: bad actions raise only
  ``ActionError``/``ActionTypeError``/``ResetNeededError`` and leave the env exactly as
  it was (a twin env that only ever sees the valid, clipped actions stays bit-identical).
* A diverging plant terminates with ``info["termination"] == "diverged"`` and a finite
  observation.

Runs are reproducible: every ``@settings`` uses ``derandomize=True`` and no database.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import auv_gym
from auv_gym.errors import (
    ActionError,
    ActionTypeError,
    AuvGymError,
    ConfigError,
    ConfigTypeError,
    ResetNeededError,
    UnknownConfigKeyError,
)

ENV_IDS = ("AUVDepth-v0", "ROVPositioning-v0")
SCENARIOS = {"AUVDepth-v0": ("paper", "randomized"), "ROVPositioning-v0": ("case1", "case2", "randomized")}
REASONS = {
    "AUVDepth-v0": {"depth_error", "pitch", "speed", "pitch_rate", "diverged"},
    "ROVPositioning-v0": {"position_error", "speed", "yaw_rate", "diverged"},
}
# The documented values of every string-valued key (so fuzzing also reaches the
# base controllers, residual modes and disturbance/reference kinds).
CHOICES = {
    "AUVDepth-v0": {
        ("base_controller",): ["none", "ct", "ct-aftc", "ct-dzc", "ct-aftc-dzc"],
        ("action_mode",): ["force", "reference"],
        ("disturbance", "kind"): ["none", "sinusoid", "uniform", "gauss_markov"],
        ("reference", "profile"): ["constant", "steps", "sine"],
    },
    "ROVPositioning-v0": {
        ("base_controller",): ["none", "smc", "afsmc"],
        ("action_mode",): ["force", "thrusters"],
        ("disturbance", "kind"): ["none", "uniform", "gauss_markov"],
        ("reference", "kind"): ["regulation", "waypoints"],
        ("reference", "blend"): ["quintic", "steps"],
    },
}
CONFIG_ERRORS = (ConfigError, ConfigTypeError, UnknownConfigKeyError)

FUZZ = settings(
    max_examples=120,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def outcome(fn, *args: Any) -> tuple[str, Any]:
    """``("ok", result)`` or ``("err", exception)``; a ``BaseException`` that is not an
    ``Exception`` (pyo3's ``PanicException``) fails the test with its message."""
    try:
        return "ok", fn(*args)
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:  # noqa: BLE001 - classified by the caller
        return "err", exc
    except BaseException as exc:  # noqa: BLE001 - PanicException lands here
        raise AssertionError(f"{type(exc).__module__}.{type(exc).__name__} escaped: {exc}") from exc


# --------------------------------------------------------------------------- config fuzzing


def leaf_paths(value: Any, path: tuple = ()) -> list[tuple]:
    """Every key path of the default config: sections, leaves and list elements."""
    out = [path] if path else []
    if isinstance(value, dict):
        for key, item in value.items():
            out += leaf_paths(item, (*path, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            out += leaf_paths(item, (*path, i))
    return out


def get_path(cfg: Any, path: tuple) -> Any:
    for step in path:
        cfg = cfg[step]
    return cfg


def set_path(overrides: dict, defaults: dict, path: tuple, value: Any) -> None:
    """Sets ``path`` in the ``gymnasium.make`` keywords; a list element path replaces the
    whole list (the default one with that element changed)."""
    # Split at the first list index: everything before it is a dict path.
    k = next((i for i, s in enumerate(path) if isinstance(s, int)), len(path))
    node, base = overrides, defaults
    for key in path[: k - 1] if k < len(path) else path[:-1]:
        nxt = node.get(key)
        if not isinstance(nxt, dict):
            nxt = node[key] = {}
        node, base = nxt, base[key]
    if k == len(path):
        node[path[-1]] = value
        return
    key = path[k - 1]
    current = node.get(key)
    container = current if isinstance(current, list) else _deep_copy(base[key])
    target = container
    try:
        for step in path[k:-1]:
            target = target[step]
        target[path[-1]] = value
    except (IndexError, TypeError, KeyError):
        container = value  # an earlier mutation reshaped the list: replace it wholesale
    node[key] = container


def _deep_copy(value: Any) -> Any:
    return [_deep_copy(v) for v in value] if isinstance(value, list) else value


EXTREMES = [
    0, 0.0, -0.0, -1, -1.5, 1e308, -1e308, 1.7976931348623157e308, 1e-300, -1e-300, 5e-324,
    2**53 + 1, 2**63, 2**64, -(2**63), 10**30, -(10**30), 10**400, 3.4028235e38, 1e6, 1e9,
]
INVALID = [math.nan, math.inf, -math.inf, np.float32("nan"), np.float64("inf"), np.array([math.nan])]
WRONG_TYPES = [None, True, False, "", "fast", {}, {"a": 1}, [], [[1.0]], complex(1, 2), b"x", {"mass": None}]


def replacement(default: Any, choices: list[str] | None) -> st.SearchStrategy:
    """A value for a leaf whose default is ``default``: mostly a plausible one
    (a scaled number, a documented enum value, a list of the right length), else a
    hostile one (wrong types, extremes, NaN/inf, lists of the wrong length)."""
    hostile = [
        st.sampled_from(EXTREMES),
        st.sampled_from(INVALID),
        st.sampled_from(WRONG_TYPES),
        st.text(max_size=6),
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers(min_value=-(2**70), max_value=2**70),
    ]
    plausible: list[st.SearchStrategy] = []
    if isinstance(default, bool):
        plausible.append(st.booleans())
    elif isinstance(default, (int, float)):
        factors = st.sampled_from([-1.0, 0.0, 0.5, 0.9, 1.1, 2.0, 10.0, 1e-9, 1e9, 1e300, -1e300, 1e-300])
        plausible.append(factors.map(lambda f, d=default: d * f))
        plausible.append(st.sampled_from([np.float64(default), np.int64(int(default)), np.float32(default)]))
        if isinstance(default, int):
            plausible.append(st.integers(0, 20))
    elif isinstance(default, list):
        n = len(default)
        element = st.one_of(st.floats(-1e3, 1e3), st.sampled_from(EXTREMES), st.sampled_from(INVALID[:3]))
        hostile.append(st.lists(element, min_size=0, max_size=n + 3).filter(lambda v, n=n: len(v) != n))
        hostile.append(st.lists(st.text(max_size=3), min_size=max(n, 1), max_size=max(n, 1)))
        if n and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in default):
            plausible.append(st.lists(element, min_size=n, max_size=n))
            plausible.append(st.just(np.asarray(default, dtype=np.float64)))
        plausible.append(st.just(default))
    elif isinstance(default, str):
        plausible.append(st.sampled_from(choices or [default]))
    elif isinstance(default, dict):
        hostile.append(st.just(list(default.values())))
        plausible.append(st.just(default))
    if not plausible:
        return st.one_of(*hostile)
    # Two plausible values for every hostile one (one_of would merge a repeated branch).
    return st.integers(0, 2).flatmap(lambda i: st.one_of(*plausible) if i else st.one_of(*hostile))


@st.composite
def make_kwargs(draw: st.DrawFn, env_id: str) -> tuple[str, dict[str, Any]]:
    if draw(st.sampled_from(range(20))) == 7:
        scenario = draw(st.sampled_from(["bogus", "", "Paper", "case3"]))
    else:
        scenario = draw(st.sampled_from(SCENARIOS[env_id]))
    defaults = auv_gym.default_config(env_id, scenario if scenario in SCENARIOS[env_id] else "randomized")
    paths = leaf_paths(defaults)
    overrides: dict[str, Any] = {}
    for path in draw(st.lists(st.sampled_from(paths), min_size=1, max_size=3)):
        choices = CHOICES[env_id].get(path)
        value = draw(replacement(get_path(defaults, path), choices))
        set_path(overrides, defaults, path, value)
    if draw(st.integers(0, 9)) == 0:  # now and then a garbage key somewhere
        section = draw(st.sampled_from([(), *[p for p in paths if isinstance(get_path(defaults, p), dict)]]))
        node = overrides
        for key in section:
            node = node.setdefault(key, {}) if isinstance(node.get(key, {}), dict) else {}
        node[draw(st.sampled_from(["mas", "Mass", "x", "plant ", "0"]))] = 1.0
    return scenario, overrides


def check_rollout(env: gymnasium.Env, env_id: str, steps: int, seed: int) -> None:
    """reset + ``steps`` uniform random actions: finite observations in the space, finite
    rewards, documented termination reasons."""
    space = env.observation_space
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    for k in range(steps + 1):
        assert obs.dtype == np.float32 and obs.shape == space.shape, (obs.dtype, obs.shape)
        assert np.all(np.isfinite(obs)), f"step {k}: non-finite observation {obs}"
        assert space.contains(obs), f"step {k}: observation outside {space}: {obs}"
        if k == steps:
            break
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        assert isinstance(reward, float) and math.isfinite(reward), f"step {k}: reward {reward!r}"
        if terminated:
            assert info["termination"] in REASONS[env_id], info["termination"]
        else:
            assert info["termination"] is None, info["termination"]
        if terminated or truncated:
            obs, info = env.reset()


def _check_config_error(exc: BaseException, overrides: dict) -> None:
    assert isinstance(exc, AuvGymError) and isinstance(exc, CONFIG_ERRORS), (
        f"{type(exc).__name__}: {exc} for {overrides!r}"
    )
    # gymnasium.make re-raises a TypeError from the env creator as a fresh
    # ``type(e)(message)`` chained to the original, which drops ``field`` (see
    # test_config_type_error_through_make_keeps_its_field); the original is the cause.
    field = exc.field if exc.field is not None else getattr(exc.__cause__, "field", None)
    assert isinstance(field, str) and field, f"{type(exc).__name__} without a field: {exc}"


@pytest.mark.parametrize("env_id", ENV_IDS)
@FUZZ
@given(data=st.data())
def test_make_with_fuzzed_config_builds_or_raises_a_documented_error(env_id, data):
    scenario, overrides = data.draw(make_kwargs(env_id), label="scenario, overrides")
    seed = data.draw(st.integers(0, 2**32 - 1), label="seed")
    status, result = outcome(lambda: gymnasium.make(env_id, scenario=scenario, **overrides))
    if status == "err":
        _check_config_error(result, overrides)
        return
    env = result
    try:
        event("built")
        status, result = outcome(check_rollout, env, env_id, 20, seed)
        if status == "err":
            raise result
    finally:
        env.close()


# --------------------------------------------------------------------------- action fuzzing

# Configurations the action sequences run on: short episodes (truncation and reset),
# a tight envelope (termination), base controllers, the other action layouts.
ACTION_CONFIGS = {
    "AUVDepth-v0": [
        {"scenario": "randomized", "episode_time": 0.5},
        {"scenario": "paper", "envelope": {"max_pitch_rate": 0.05}},
        {"scenario": "randomized", "base_controller": "ct-aftc-dzc", "episode_time": 0.6},
        {"scenario": "paper", "base_controller": "ct", "action_mode": "reference", "episode_time": 0.4},
    ],
    "ROVPositioning-v0": [
        {"scenario": "randomized", "episode_time": 0.5},
        {"scenario": "case1", "envelope": {"max_speed": 0.02}},
        {"scenario": "randomized", "base_controller": "afsmc", "episode_time": 0.6},
        {"scenario": "case2", "action_mode": "thrusters", "base_controller": "smc", "episode_time": 0.4},
    ],
}

HUGE = [1e308, -1e308, 3.4e38, -3.4e38, 1e10, -7.5, 2.0, -1.0000001]
NONFINITE = [math.nan, math.inf, -math.inf]


def clip64(action: Any) -> np.ndarray:
    return np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)


@st.composite
def action_cases(draw: st.DrawFn, shape: tuple[int, ...], flat_ok: bool = False) -> tuple[Any, Any]:
    """``(action, expected)``: ``expected`` is the clipped float64 array the env must treat
    the action as, or the exception class it must raise. ``shape`` is the valid shape;
    ``flat_ok``: a vector env of 1-D actions also takes shape ``(num_envs,)``."""
    size = int(np.prod(shape))
    kind = draw(st.sampled_from(["valid", "valid", "valid", "huge", "int", "nonfinite", "shape", "dtype"]))
    unit = st.floats(-1.0, 1.0, width=32)
    if kind == "valid":
        dtype = draw(st.sampled_from([np.float32, np.float64, np.float16, np.longdouble, ">f8", "<f4"]))
        a = np.asarray(draw(st.lists(unit, min_size=size, max_size=size)), dtype=dtype).reshape(shape)
        layout = draw(st.sampled_from(["plain", "list", "strided", "reversed", "fortran", "readonly"]))
        if layout == "list":
            return a.tolist(), clip64(a)
        if layout == "strided":  # a non-contiguous view of the same values
            wide = np.zeros((*shape[:-1], 2 * shape[-1]), dtype=a.dtype)
            wide[..., ::2] = a
            return wide[..., ::2], clip64(a)
        if layout == "reversed":
            return a[..., ::-1].copy()[..., ::-1], clip64(a)
        if layout == "fortran":
            return np.asfortranarray(a), clip64(a)
        if layout == "readonly":
            a.setflags(write=False)
        return a, clip64(a)
    if kind == "huge":
        a = np.asarray(draw(st.lists(st.one_of(unit, st.sampled_from(HUGE)), min_size=size, max_size=size)))
        return a.reshape(shape), clip64(a.reshape(shape))
    if kind == "int":
        dtype = draw(st.sampled_from([np.int8, np.int64, np.uint64, np.uint8]))
        info = np.iinfo(dtype)
        values = draw(st.lists(st.sampled_from([0, 1, info.max, info.min, -1 if info.min < 0 else 2]),
                               min_size=size, max_size=size))
        a = np.asarray(values, dtype=dtype).reshape(shape)
        return a, clip64(a)
    if kind == "nonfinite":
        a = np.asarray(draw(st.lists(unit, min_size=size, max_size=size)), dtype=np.float64)
        a[draw(st.integers(0, size - 1))] = draw(st.sampled_from(NONFINITE))
        if draw(st.booleans()):
            a = a.astype(np.float32)
        elif draw(st.booleans()):
            a = a.astype(np.float16)
        return a.reshape(shape), ActionError
    if kind == "shape":
        wrong = draw(st.sampled_from([
            (size - 1,), (size + 1,), (*shape, 1), (1, *shape), (), (0,), (2, *shape),
            (shape[0] + 1, *shape[1:]),
        ]).filter(lambda s: s != shape and not (flat_ok and s == (size,))))
        if wrong == ():
            return 0.5, ActionError
        return np.zeros(wrong), ActionError
    bad = draw(st.sampled_from(
        ["str", "bytes", "strs", "complex", "bool", "object", "none", "dict", "ragged", "time"]
    ))
    return {
        "str": ("abc", ActionTypeError),
        "bytes": (b"\x00\x01", ActionTypeError),
        "strs": (np.full(shape, "1"), ActionTypeError),
        "complex": (np.zeros(shape, dtype=complex), ActionTypeError),
        "bool": (np.ones(shape, dtype=bool), ActionTypeError),
        "object": (np.array([object()] * size, dtype=object).reshape(shape), ActionTypeError),
        "none": (None, ActionTypeError),
        "dict": ({"a": 1}, ActionTypeError),
        "ragged": ([[0.0], [0.0, 1.0]], ActionTypeError),
        "time": (np.zeros(shape, dtype="datetime64[s]"), ActionTypeError),
    }[bad]


def same(x: Any, y: Any, where: str = "") -> None:
    """Bit-identical values (dtypes included), recursing into tuples and dicts."""
    if isinstance(x, dict):
        assert isinstance(y, dict) and x.keys() == y.keys(), f"{where}: keys differ"
        for key in x:
            same(x[key], y[key], f"{where}[{key!r}]")
    elif isinstance(x, (tuple, list)):
        assert type(x) is type(y) and len(x) == len(y), f"{where}: {x!r} != {y!r}"
        for i, (a, b) in enumerate(zip(x, y)):
            same(a, b, f"{where}[{i}]")
    elif isinstance(x, np.ndarray):
        assert isinstance(y, np.ndarray), f"{where}: {x!r} != {y!r}"
        assert x.dtype == y.dtype and x.shape == y.shape, f"{where}: {x!r} != {y!r}"
        if x.dtype == object:
            assert x.tolist() == y.tolist(), f"{where}: {x!r} != {y!r}"
        else:
            assert np.array_equal(x, y), f"{where}: {x!r} != {y!r}"
    else:
        assert type(x) is type(y) and x == y, f"{where}: {x!r} != {y!r}"


def assert_obs_ok(obs: np.ndarray, space: gymnasium.Space, where: str) -> None:
    assert np.all(np.isfinite(obs)), f"{where}: non-finite observation {obs}"
    assert space.contains(obs), f"{where}: observation outside the space: {obs}"


@pytest.mark.parametrize("env_id", ENV_IDS)
@FUZZ
@given(data=st.data())
def test_single_env_rejects_bad_actions_and_keeps_working(env_id, data):
    config = data.draw(st.sampled_from(ACTION_CONFIGS[env_id]), label="config")
    seed = data.draw(st.integers(0, 2**32 - 1), label="seed")
    fuzzed, twin = gymnasium.make(env_id, **config), gymnasium.make(env_id, **config)
    try:
        shape = fuzzed.action_space.shape
        same(fuzzed.reset(seed=seed), twin.reset(seed=seed), "reset")
        cases = data.draw(st.lists(action_cases(shape), min_size=1, max_size=30), label="actions")
        done = False
        for k, (action, expected) in enumerate(cases):
            status, result = outcome(fuzzed.step, action)
            if done:
                # The episode has ended: a valid action gets ResetNeededError; a bad one
                # its own error or ResetNeededError.
                allowed = (expected, ResetNeededError) if isinstance(expected, type) else (ResetNeededError,)
                assert status == "err" and isinstance(result, allowed), f"step {k} after the end: {result!r}"
                event("stepped after the end")
                same(fuzzed.reset(), twin.reset(), f"reset after step {k}")
                done = False
                continue
            if isinstance(expected, type):
                assert status == "err", f"step {k}: {action!r} was accepted"
                assert type(result) is expected, f"step {k}: {action!r} raised {result!r}"
                continue
            assert status == "ok", f"step {k}: valid action {action!r} raised {result!r}"
            want = twin.step(expected)
            same(result, want, f"step {k}")
            assert_obs_ok(result[0], fuzzed.observation_space, f"step {k}")
            assert math.isfinite(result[1])
            if result[2]:
                assert result[4]["termination"] in REASONS[env_id]
            if result[2] or result[3]:
                done = True  # the next case probes stepping after the end; both reset then
    finally:
        fuzzed.close()
        twin.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
@FUZZ
@given(data=st.data())
def test_native_vector_env_rejects_bad_actions_and_keeps_working(env_id, data):
    config = data.draw(st.sampled_from(ACTION_CONFIGS[env_id]), label="config")
    seed = data.draw(st.integers(0, 2**32 - 1), label="seed")

    def make():
        return gymnasium.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", **config)

    fuzzed, twin = make(), make()
    try:
        n = fuzzed.single_action_space.shape[0]
        same(fuzzed.reset(seed=seed), twin.reset(seed=seed), "reset")
        strategy = st.lists(action_cases((3, n), flat_ok=n == 1), min_size=1, max_size=30)
        cases = data.draw(strategy, label="actions")
        for k, (action, expected) in enumerate(cases):
            status, result = outcome(fuzzed.step, action)
            if isinstance(expected, type):
                assert status == "err", f"step {k}: {action!r} was accepted"
                assert type(result) is expected, f"step {k}: {action!r} raised {result!r}"
                continue
            assert status == "ok", f"step {k}: valid actions {action!r} raised {result!r}"
            same(result, twin.step(expected), f"step {k}")  # also: a rejected step moved nothing
            obs, rewards, terminated, _, info = result
            assert_obs_ok(obs, fuzzed.observation_space, f"step {k}")
            assert rewards.dtype == np.float64 and np.all(np.isfinite(rewards)), rewards
            for i in np.flatnonzero(terminated):
                assert info["termination"][i] in REASONS[env_id], info["termination"]
            if np.any(terminated | result[3]):
                event("an episode ended")
    finally:
        fuzzed.close()
        twin.close()


# --------------------------------------------------------------------------- divergence


def diverging_config(env_id: str, mode: str, scale: float) -> tuple[dict[str, Any], int]:
    """A configuration whose actions of magnitude 1 (or, for "gains", whose base controller)
    blow the plant up, and its action size."""
    if env_id == "AUVDepth-v0":
        return {
            "open": ({"action": {"scale": [scale] * 3}}, 3),
            "base": ({"base_controller": "ct", "residual": {"force_scale": [scale] * 3}}, 3),
            "gains": ({"base_controller": "ct", "controller": {"kp": scale, "kv": scale}}, 3),
        }[mode]
    return {
        "open": ({"action": {"force_scale": [scale] * 4}}, 4),
        "base": ({"base_controller": "smc", "residual": {"force_scale": [scale] * 4}}, 4),
        "gains": ({"base_controller": "smc", "controller": {"eta": [scale] * 4}}, 4),
        # All eight commands of one sign: the vertical thrusters add up (the horizontal
        # ones cancel), so the heave force is 4x the command.
        "thrusters": ({"action_mode": "thrusters", "action": {"thruster_scale": scale}}, 8),
    }[mode]


@pytest.mark.parametrize("env_id", ENV_IDS)
@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(data=st.data())
def test_diverging_plant_terminates_with_a_finite_observation(env_id, data):
    modes = ["open", "base", "gains"] + (["thrusters"] if env_id != "AUVDepth-v0" else [])
    mode = data.draw(st.sampled_from(modes), label="mode")
    scale = 10.0 ** data.draw(st.integers(12, 308), label="log10 scale")
    scenario = data.draw(st.sampled_from(SCENARIOS[env_id]))
    config, n = diverging_config(env_id, mode, scale)
    env = gymnasium.make(env_id, scenario=scenario, **config)
    try:
        env.reset(seed=data.draw(st.integers(0, 2**16), label="seed"))
        if mode == "gains":  # the base controller alone blows up (a zero residual)
            action = np.zeros(n)
        elif mode == "thrusters":
            action = np.full(n, data.draw(st.sampled_from([-1.0, 1.0])))
        else:
            action = np.asarray(data.draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=n, max_size=n)))
        obs, reward, terminated, truncated, info = env.step(action)
        assert terminated and not truncated, info["termination"]
        assert info["termination"] == "diverged"
        assert_obs_ok(obs, env.observation_space, "diverged step")
        assert np.all(np.isfinite(info["state"])), info["state"]  # the last finite state
        weights = sum(v for k, v in env.unwrapped.config["reward"].items() if k.endswith("_weight"))
        assert reward == pytest.approx(1.0 - weights, abs=1e-12)  # "a diverged step gets the minimum"
        status, err = outcome(env.step, action)
        assert status == "err" and type(err) is ResetNeededError, err
        obs, info = env.reset()
        assert_obs_ok(obs, env.observation_space, "reset after divergence")
        obs, *_ = env.step(np.zeros(n))
        assert_obs_ok(obs, env.observation_space, "step after divergence")
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_diverging_env_of_a_vector_env_autoresets(env_id):
    config, n = diverging_config(env_id, "open", 1e200)
    env = gymnasium.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", **config)
    try:
        env.reset(seed=5)
        actions = np.zeros((3, n))
        actions[1] = 1.0
        obs, rewards, terminated, truncated, info = env.step(actions)
        assert terminated.tolist() == [False, True, False] and not truncated.any()
        assert info["termination"].tolist() == [None, "diverged", None]
        assert_obs_ok(obs, env.observation_space, "diverged step")
        assert np.all(np.isfinite(rewards))
        obs, rewards, terminated, truncated, info = env.step(actions)  # env 1 resets (NEXT_STEP)
        assert not terminated[1] and info["time"][1] == 0.0
        assert_obs_ok(obs, env.observation_space, "autoreset step")
    finally:
        env.close()


# --------------------------------------------------------------------------- regressions found by the fuzzing


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_config_type_error_through_make_keeps_its_field(env_id):
    with pytest.raises(ConfigTypeError) as err:
        gymnasium.make(env_id, plant={"mass": "heavy"})
    assert err.value.field == "plant.mass"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_huge_reward_weights_keep_rewards_finite(env_id):
    weights = {"effort_weight": 1e308, "rate_weight": 1e308}
    status, env = outcome(lambda: gymnasium.make(env_id, reward=weights))
    if status == "err":  # rejecting the configuration would be fine too
        assert isinstance(env, ConfigError)
        return
    env.reset(seed=0)
    n = env.action_space.shape[0]
    rewards = [env.step(np.full(n, (-1.0) ** k))[1] for k in range(3)]  # effort and rate costs of 1
    env.close()
    assert all(math.isfinite(r) for r in rewards), rewards
