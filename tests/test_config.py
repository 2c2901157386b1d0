"""Configuration of ``AUVDepth-v0``: defaults, overrides, option values and Python value types."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import auv_gym


def _flatten(cfg, prefix=""):
    out = {}
    for key, value in cfg.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            out.update(_flatten(value, path))
        else:
            out[path] = value
    return out


def _changed_keys(a, b):
    fa, fb = _flatten(a), _flatten(b)
    assert fa.keys() == fb.keys()
    return {k for k in fa if fa[k] != fb[k]}


# --------------------------------------------------------------------------- defaults


def test_default_config_scenarios(default_config):
    paper, randomized = default_config("paper"), default_config("randomized")
    assert auv_gym.default_config() == randomized  # the default scenario
    assert auv_gym.default_config("AUVDepth-v0") == randomized
    assert paper["physics_dt"] == 0.001 and paper["control_dt"] == 0.05 and paper["episode_time"] == 20.0
    assert paper["dead_zone"]["b_minus"] == [-2.5, -2.5, -1.2]
    assert paper["dead_zone"]["b_plus"] == [2.0, 2.0, 1.0]
    assert paper["disturbance"]["kind"] == "sinusoid"
    assert paper["disturbance"]["amplitude"] == [1.0, 5.0, 1.0]
    assert paper["reference"]["profile"] == "constant"
    assert randomized["disturbance"]["kind"] == "gauss_markov"
    assert randomized["reference"]["profile"] == "steps"
    assert randomized["initial"]["randomize"] is True and paper["initial"]["randomize"] is False
    # Paper A.3: hydrodynamic coefficients +20 %, rigid body unchanged.
    scale = paper["uncertainty"]["scale"]
    assert scale["mass"] == 1.0 and scale["iy"] == 1.0
    assert all(v == 1.2 for k, v in scale.items() if k not in ("mass", "iy"))


def test_default_config_is_a_fresh_dict(default_config):
    cfg = default_config("paper")
    cfg["plant"]["mass"] = -1.0
    assert default_config("paper")["plant"]["mass"] == 30.48


def test_config_property_is_a_fresh_dict(make_env):
    env = make_env("paper")
    cfg = env.config
    cfg["plant"]["mass"] = 99.0
    assert env.config["plant"]["mass"] == 30.48


@pytest.mark.parametrize("via_make", [False, True], ids=["class", "make"])
def test_default_config_round_trip(make_env, default_config, scenario, via_make):
    cfg = default_config(scenario)
    if via_make:
        env = gymnasium.make("AUVDepth-v0", scenario=scenario, **cfg)
        assert env.unwrapped.config == cfg
        env.close()
    else:
        assert make_env(scenario, **cfg).config == cfg
        # No overrides at all resolves to the same thing.
        assert make_env(scenario).config == cfg


def test_full_config_overrides_scenario(make_env, default_config):
    # Every key given: the scenario's presets are fully overridden.
    randomized = default_config("randomized")
    assert make_env("paper", **randomized).config == randomized


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        ({"plant": {"mass": 35.0}}, {"plant.mass": 35.0}),
        ({"uncertainty": {"scale": {"z_ww": 1.1}}}, {"uncertainty.scale.z_ww": 1.1}),
        ({"dead_zone": {"b_plus": [1.0, 3.0, 0.5]}}, {"dead_zone.b_plus": [1.0, 3.0, 0.5]}),
        ({"disturbance": {"kind": "uniform"}}, {"disturbance.kind": "uniform"}),
        ({"control_dt": 0.1}, {"control_dt": 0.1}),
        ({"episode_time": 30}, {"episode_time": 30.0}),
        ({"plant": {"coriolis": False}}, {"plant.coriolis": False}),
    ],
)
def test_nested_override_changes_only_that_key(make_env, default_config, scenario, overrides, expected):
    cfg = make_env(scenario, **overrides).config
    base = default_config(scenario)
    assert _changed_keys(cfg, base) == set(expected)
    flat = _flatten(cfg)
    for key, value in expected.items():
        assert flat[key] == value


def test_episode_length_follows_config(make_env, wide_envelope):
    env = make_env("paper", episode_time=1.0, control_dt=0.1, envelope=wide_envelope)
    assert env.control_dt == 0.1
    env.reset(seed=0)
    steps = 0
    while True:
        *_, terminated, truncated, info = env.step(np.zeros(3))
        steps += 1
        if terminated or truncated:
            break
    assert truncated and not terminated
    assert steps == 10
    assert info["time"] == pytest.approx(1.0)


@pytest.mark.parametrize(("preview", "dim"), [([], 9), ([0.5], 10), ([0.5, 1.0, 2.0, 4.0], 13)])
def test_preview_sets_observation_length(make_env, preview, dim):
    env = make_env("randomized", observation={"preview": preview, "clip": 3.0})
    assert env.observation_space.shape == (dim,)
    assert np.all(env.observation_space.high == 3.0)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (dim,) and env.observation_space.contains(obs)
    obs, *_ = env.step(np.ones(3))
    assert obs.shape == (dim,) and env.observation_space.contains(obs)


# --------------------------------------------------------------------------- disturbances


@pytest.mark.parametrize("kind", ["none", "sinusoid", "uniform", "gauss_markov"])
def test_disturbance_kinds(make_env, scenario, kind):
    env = make_env(scenario, disturbance={"kind": kind})
    assert env.config["disturbance"]["kind"] == kind
    obs, _ = env.reset(seed=1)
    disturbances = []
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(np.zeros(3))
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        assert 0.0 <= reward <= 1.0
        disturbances.append(info["disturbance"])
        if terminated or truncated:
            break
    disturbances = np.array(disturbances)
    assert np.all(np.isfinite(disturbances))
    if kind == "none":
        assert np.array_equal(disturbances, np.zeros_like(disturbances))
    else:
        assert np.any(disturbances != 0.0)


def test_sinusoid_disturbance_bounded_by_amplitude(make_env):
    amplitude = np.array([3.0, 4.0, 0.5])
    env = make_env(
        "paper", disturbance={"kind": "sinusoid", "amplitude": amplitude.tolist(), "frequency": 2.0}
    )
    env.reset(seed=0)
    peak = np.zeros(3)
    for _ in range(100):
        *_, info = env.step(np.zeros(3))
        peak = np.maximum(peak, np.abs(info["disturbance"]))
    assert np.all(peak <= amplitude + 1e-12)
    assert np.all(peak > 0.5 * amplitude)


# --------------------------------------------------------------------------- references


def _references(env, n_steps, seed=0):
    _, info = env.reset(seed=seed)
    refs = [info["depth_ref"]]
    for _ in range(n_steps):
        *_, terminated, truncated, info = env.step(np.zeros(3))
        refs.append(info["depth_ref"])
        assert not terminated
    return np.array(refs)


def test_reference_constant(make_env, wide_envelope):
    env = make_env("paper", reference={"profile": "constant", "depth": 1.5}, envelope=wide_envelope)
    refs = _references(env, 200)
    assert np.all(refs == 1.5)


def test_reference_sine(make_env, wide_envelope):
    env = make_env(
        "paper",
        reference={"profile": "sine", "depth": 1.0, "amplitude": 0.5, "period": 4.0},
        envelope=wide_envelope,
    )
    refs = _references(env, 200)  # 10 s, 2.5 periods
    assert refs[0] == pytest.approx(1.0)
    assert np.all(np.abs(refs - 1.0) <= 0.5 + 1e-12)
    assert refs.max() == pytest.approx(1.5, abs=1e-2) and refs.min() == pytest.approx(0.5, abs=1e-2)


def test_reference_steps(make_env, wide_envelope):
    env = make_env(
        "paper",
        reference={
            "profile": "steps",
            "depth": 3.0,
            "step_range": 1.0,
            "step_interval": 2.0,
            "blend_time": 0.5,
        },
        envelope=wide_envelope,
    )
    refs = _references(env, 200)
    assert refs[0] == 3.0
    assert np.all(np.abs(refs - 3.0) <= 1.0 + 1e-12)
    assert len(np.unique(np.round(refs, 9))) > 3  # the target moves
    # Seeded: the same seed repeats the profile, another seed gives another one.
    assert np.array_equal(refs, _references(env, 200))
    assert not np.array_equal(refs, _references(env, 200, seed=1))


# --------------------------------------------------------------------------- Python value types


def test_numpy_scalars_and_arrays_accepted(make_env, default_config):
    env = make_env(
        "paper",
        physics_dt=np.float64(0.001),
        control_dt=np.array(0.05),  # 0-d array
        episode_time=np.int64(10),
        plant={"mass": np.float32(35.0), "iy": np.int32(4), "coriolis": np.bool_(False)},
        dead_zone={"b_plus": np.array([1.0, 2.0, 3.0], dtype=np.float32), "b_minus": np.array([-1, -2, -3])},
        observation={"preview": np.array([0.5, 1.0])},
        disturbance={"amplitude": (1.0, 2.0, 3.0)},  # tuples too
    )
    cfg = env.config
    assert cfg["physics_dt"] == 0.001 and cfg["control_dt"] == 0.05 and cfg["episode_time"] == 10.0
    assert cfg["plant"]["mass"] == 35.0 and cfg["plant"]["iy"] == 4.0 and cfg["plant"]["coriolis"] is False
    assert cfg["dead_zone"]["b_plus"] == [1.0, 2.0, 3.0]
    assert cfg["dead_zone"]["b_minus"] == [-1.0, -2.0, -3.0]
    assert cfg["observation"]["preview"] == [0.5, 1.0]
    assert cfg["disturbance"]["amplitude"] == [1.0, 2.0, 3.0]
    assert env.observation_space.shape == (11,)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    # Equivalent plain Python values give the same env.
    plain = make_env(
        "paper",
        episode_time=10.0,
        plant={"mass": 35.0, "iy": 4.0, "coriolis": False},
        dead_zone={"b_plus": [1.0, 2.0, 3.0], "b_minus": [-1.0, -2.0, -3.0]},
        observation={"preview": [0.5, 1.0]},
        disturbance={"amplitude": [1.0, 2.0, 3.0]},
    )
    assert plain.config == cfg


def test_integers_accepted_for_floats(make_env):
    env = make_env("paper", plant={"mass": 31}, action={"scale": [10, 100, 20]})
    assert env.config["plant"]["mass"] == 31.0
    assert env.config["action"]["scale"] == [10.0, 100.0, 20.0]


def test_saturation_before_dead_zone(make_env):
    env = make_env("paper", saturation={"enabled": True, "limit": [5.0, 5.0, 5.0]})
    env.reset(seed=0)
    *_, info = env.step(np.ones(3))
    np.testing.assert_allclose(info["tau_applied"], [3.0, 3.0, 4.0])
    *_, info = env.step(-np.ones(3))
    np.testing.assert_allclose(info["tau_applied"], [-2.5, -2.5, -3.8])
