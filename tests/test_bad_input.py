"""Bad input raises the package's own exception classes, never a pyo3 PanicException.

Every check uses ``pytest.raises`` with a specific ``auv_gym.errors`` class:
``pyo3_runtime.PanicException`` derives from ``BaseException``, so it would
escape these and fail the test.
"""

from __future__ import annotations

import math
import warnings

import gymnasium
import numpy as np
import pytest

import auv_gym
from auv_gym.envs.depth import AUVDepthEnv
from auv_gym.errors import (
    ActionError,
    ActionTypeError,
    AuvGymError,
    ConfigError,
    ConfigTypeError,
    ResetNeededError,
    UnknownConfigKeyError,
)

# --------------------------------------------------------------------------- class hierarchy


def test_exception_hierarchy():
    for cls in (ConfigError, UnknownConfigKeyError, ActionError, ResetNeededError):
        assert issubclass(cls, AuvGymError) and issubclass(cls, ValueError)
    for cls in (ConfigTypeError, ActionTypeError):
        assert issubclass(cls, AuvGymError) and issubclass(cls, TypeError)
    assert issubclass(UnknownConfigKeyError, ConfigError)
    # Re-exported at the top level.
    for name in ("ActionError", "ActionTypeError", "AuvGymError", "ConfigError", "ConfigTypeError",
                 "ResetNeededError", "UnknownConfigKeyError"):
        assert getattr(auv_gym, name) is getattr(auv_gym.errors, name)


# --------------------------------------------------------------------------- actions


@pytest.fixture
def started_env(make_env):
    env = make_env("paper")
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(
    "action",
    [
        np.zeros(2),
        np.zeros((3, 1)),
        np.zeros((1, 3)),
        0.0,
        np.float32(0.5),
        np.zeros(4),
        [],
        [[0.0, 0.0, 0.0]],
    ],
    ids=["(2,)", "(3,1)", "(1,3)", "scalar", "np-scalar", "(4,)", "empty", "nested-list"],
)
def test_wrong_action_shape(started_env, action):
    with pytest.raises(ActionError) as exc_info:
        started_env.step(action)
    assert isinstance(exc_info.value, ValueError)
    assert "(3,)" in str(exc_info.value)
    assert str(np.shape(action)) in str(exc_info.value)


@pytest.mark.parametrize(
    "action",
    [
        "abc",
        b"abc",
        ["a", "b", "c"],
        np.array(["1", "2", "3"]),
        np.array([1.0, 2.0, 3.0], dtype=object),
        np.zeros(3, dtype=complex),
        [1j, 0.0, 0.0],
        None,
        {"a": 1},
        [0, 0, 2**70],  # beyond int64: NumPy makes it an object array
        [object(), 0.0, 0.0],
    ],
    ids=["str", "bytes", "str-list", "str-array", "object-array", "complex-array", "complex-list", "None",
         "dict", "huge-int", "object-list"],
)
def test_non_numeric_action(started_env, action):
    with pytest.raises(ActionTypeError) as exc_info:
        started_env.step(action)
    assert isinstance(exc_info.value, TypeError)
    assert "action" in str(exc_info.value)


def test_ragged_action(started_env):
    with pytest.raises(ActionTypeError):
        started_env.step([0.0, [1.0, 2.0], 0.0])


@pytest.mark.parametrize(
    ("action", "index"),
    [
        ([np.nan, 0.0, 0.0], 0),
        ([0.0, np.inf, 0.0], 1),
        ([0.0, 0.0, -np.inf], 2),
        (np.array([0.0, np.nan, 0.0], dtype=np.float32), 1),
        ([1e400, 0.0, 0.0], 0),  # a Python float overflow is inf
    ],
)
def test_non_finite_action(started_env, action, index):
    with pytest.raises(ActionError) as exc_info:
        started_env.step(action)
    assert isinstance(exc_info.value, ValueError)
    assert f"action[{index}]" in str(exc_info.value)


def test_bad_action_does_not_corrupt_the_episode(make_env):
    env = make_env("randomized")
    reference = make_env("randomized")
    env.reset(seed=9)
    reference.reset(seed=9)
    for bad in ([np.nan, 0, 0], np.zeros(2), "x"):
        with pytest.raises((ActionError, ActionTypeError)):
            env.step(bad)
    action = np.array([0.2, -0.1, 0.3])
    obs, reward, terminated, truncated, info = env.step(action)
    ref_obs, ref_reward, ref_terminated, ref_truncated, ref_info = reference.step(action)
    assert np.array_equal(obs, ref_obs) and reward == ref_reward
    assert info["time"] == ref_info["time"] == pytest.approx(0.05)


def test_bad_action_through_make_raises_package_error():
    env = gymnasium.make("AUVDepth-v0")
    env.reset(seed=0)
    with pytest.raises(ActionError):
        env.step(np.zeros(2, dtype=np.float32))
    with pytest.raises(ActionTypeError):
        env.step("abc")
    env.close()


def test_step_before_reset(make_env):
    env = make_env("randomized")  # the bare class, no OrderEnforcing wrapper
    with pytest.raises(ResetNeededError) as exc_info:
        env.step(np.zeros(3))
    assert isinstance(exc_info.value, ValueError)
    assert "reset" in str(exc_info.value)
    # The error is about the call, not the action: a bad action before reset still fails cleanly.
    with pytest.raises((ResetNeededError, ActionError)):
        env.step(np.zeros(2))


def test_step_before_reset_on_fresh_copy(make_env):
    import pickle

    env = make_env("paper")
    clone = pickle.loads(pickle.dumps(env))  # a copy of an env never reset must be reset too
    with pytest.raises(ResetNeededError):
        clone.step(np.zeros(3))
    env.reset(seed=0)
    clone = pickle.loads(pickle.dumps(env))  # a copy mid-episode continues the episode
    assert np.array_equal(clone.step(np.zeros(3))[0], env.step(np.zeros(3))[0])


# --------------------------------------------------------------------------- configuration


def _raises(cls, scenario="randomized", **config):
    with pytest.raises(cls) as exc_info:
        AUVDepthEnv(scenario, **config)
    return exc_info.value


@pytest.mark.parametrize(
    ("config", "field"),
    [
        ({"foo": 1}, "foo"),
        ({"physics_DT": 0.001}, "physics_DT"),
        ({"plant": {"mas": 30.0}}, "plant.mas"),
        ({"dead_zone": {"b_min": [-1.0, -1.0, -1.0]}}, "dead_zone.b_min"),
        ({"uncertainty": {"scale": {"mas": 1.0}}}, "uncertainty.scale.mas"),
        ({"disturbance": {"amplitud": [1.0, 1.0, 1.0]}}, "disturbance.amplitud"),
    ],
)
def test_unknown_key(config, field):
    err = _raises(UnknownConfigKeyError, **config)
    assert isinstance(err, ConfigError) and isinstance(err, ValueError)
    assert err.field == field
    assert field in str(err)


@pytest.mark.parametrize(
    ("config", "field"),
    [
        ({"plant": {"mass": "fast"}}, "plant.mass"),
        ({"physics_dt": True}, "physics_dt"),  # serde: a JSON boolean is not an f64
        ({"control_dt": None}, "control_dt"),
        ({"dead_zone": {"b_plus": [1.0, 2.0]}}, "dead_zone.b_plus"),
        ({"dead_zone": {"b_plus": [1.0, 2.0, 3.0, 4.0]}}, "dead_zone.b_plus"),
        ({"dead_zone": {"b_plus": 2.0}}, "dead_zone.b_plus"),
        ({"dead_zone": {"randomize": 1}}, "dead_zone.randomize"),
        ({"plant": "heavy"}, "plant"),
        ({"plant": 3.0}, "plant"),
        ({"observation": {"preview": "soon"}}, "observation.preview"),
        ({"disturbance": {"kind": 3}}, "disturbance.kind"),
        ({"physics_dt": object()}, "physics_dt"),
        ({"physics_dt": 1j}, "physics_dt"),
        ({"plant": {"mass": {1, 2}}}, "plant.mass"),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_ill_typed_value(config, field):
    err = _raises(ConfigTypeError, **config)
    assert isinstance(err, TypeError)
    assert err.field == field
    assert field in str(err)


def test_non_string_config_key():
    err = _raises(ConfigTypeError, plant={1: 30.0})
    assert isinstance(err, TypeError)
    assert "plant" in str(err)


@pytest.mark.parametrize(
    ("config", "field", "value"),
    [
        ({"plant": {"mass": 0.0}}, "plant.mass", "0"),
        ({"plant": {"mass": -30.0}}, "plant.mass", "-30"),
        ({"plant": {"iy": 0.0}}, "plant.iy", "0"),
        ({"plant": {"iy": -1.0}}, "plant.iy", "-1"),
        ({"dead_zone": {"b_minus": [-1.0, 0.5, -1.0]}}, "dead_zone.b_minus[1]", "0.5"),
        ({"dead_zone": {"b_plus": [1.0, 1.0, -0.5]}}, "dead_zone.b_plus[2]", "-0.5"),
        ({"physics_dt": 0.0}, "physics_dt", "0"),
        ({"physics_dt": -0.001}, "physics_dt", "-0.001"),
        ({"control_dt": 0.0505}, "control_dt", "0.0505"),
        ({"control_dt": 0.0}, "control_dt", "0"),
        ({"episode_time": -1.0}, "episode_time", "-1"),
        ({"disturbance": {"amplitude": [-1.0, 1.0, 1.0]}}, "disturbance.amplitude[0]", "-1"),
        ({"disturbance": {"time_constant": 0.0}}, "disturbance.time_constant", "0"),
        ({"action": {"scale": [20.0, 0.0, 50.0]}}, "action.scale[1]", "0"),
        ({"observation": {"clip": 0.0}}, "observation.clip", "0"),
        ({"observation": {"preview": [-1.0]}}, "observation.preview", "-1"),
        ({"uncertainty": {"hydro_range": 1.0}}, "uncertainty.hydro_range", "1"),
        ({"uncertainty": {"scale": {"z_ww": 0.0}}}, "uncertainty.scale.z_ww", "0"),
        ({"saturation": {"enabled": True, "limit": [-1.0, 1.0, 1.0]}}, "saturation.limit[0]", "-1"),
        ({"initial": {"surge_range": [2.5, 1.5]}}, "initial.surge_range", "2.5"),
        ({"reward": {"depth_weight": -0.1}}, "reward.depth_weight", "-0.1"),
        ({"envelope": {"max_pitch": 0.0}}, "envelope.max_pitch", "0"),
    ],
)
def test_physically_invalid_value(config, field, value):
    err = _raises(ConfigError, **config)
    assert isinstance(err, ValueError) and not isinstance(err, UnknownConfigKeyError)
    assert err.field == field
    assert field in str(err)
    assert value in str(err)


@pytest.mark.parametrize(
    ("config", "field"),
    [
        ({"plant": {"mass": math.nan}}, "plant.mass"),
        ({"control_dt": math.inf}, "control_dt"),
        ({"physics_dt": -math.inf}, "physics_dt"),
        ({"dead_zone": {"b_plus": [1.0, math.nan, 1.0]}}, "dead_zone.b_plus[1]"),
        ({"dead_zone": {"b_minus": np.array([-1.0, -1.0, -np.inf])}}, "dead_zone.b_minus[2]"),
        ({"plant": {"iy": np.float32("nan")}}, "plant.iy"),
        ({"uncertainty": {"scale": {"m_qq": math.inf}}}, "uncertainty.scale.m_qq"),
    ],
)
def test_non_finite_config_value(config, field):
    err = _raises(ConfigError, **config)
    assert isinstance(err, ValueError)
    assert err.field == field
    assert field in str(err)


@pytest.mark.parametrize(
    "plant",
    [{"z_qdot": -100.0}, {"z_wdot": 100.0}, {"m_qdot": 100.0}],
    ids=["z_qdot", "z_wdot", "m_qdot"],
)
def test_mass_matrix_not_positive_definite(plant):
    err = _raises(ConfigError, plant=plant)
    assert isinstance(err, ValueError)
    # The mass matrix is a property of the whole section; the message names its coefficients.
    assert err.field == "plant"
    assert "positive definite" in str(err) and "z_qdot" in str(err)


def test_mass_matrix_error_names_offending_coefficient():
    err = _raises(ConfigError, plant={"z_qdot": -100.0})
    assert err.field in ("plant.z_qdot", "plant")


def test_scaled_plant_not_positive_definite():
    # Nominal plant fine, the +scale plant is not.
    err = _raises(ConfigError, "paper", uncertainty={"scale": {"z_qdot": 60.0}})
    assert isinstance(err, ValueError)
    assert err.field is not None and err.field.startswith("uncertainty.scale")
    assert "positive definite" in str(err)


def test_unknown_scenario():
    with pytest.raises(ConfigError) as exc_info:
        AUVDepthEnv("stormy")
    assert isinstance(exc_info.value, ValueError)
    assert exc_info.value.field == "scenario"
    assert "stormy" in str(exc_info.value)
    with pytest.raises(ConfigError) as exc_info:
        gymnasium.make("AUVDepth-v0", scenario="stormy")
    assert exc_info.value.field == "scenario"


@pytest.mark.parametrize(
    ("config", "field", "value"),
    [
        ({"disturbance": {"kind": "tsunami"}}, "disturbance.kind", "tsunami"),
        ({"disturbance": {"kind": "Sinusoid"}}, "disturbance.kind", "Sinusoid"),
        ({"reference": {"profile": "zigzag"}}, "reference.profile", "zigzag"),
    ],
)
def test_unknown_option_name(config, field, value):
    err = _raises(ConfigError, **config)
    assert isinstance(err, ValueError)
    assert err.field == field
    assert value in str(err)


def test_default_config_bad_arguments():
    with pytest.raises(ConfigError) as exc_info:
        auv_gym.default_config("AUVDepth-v9")
    assert exc_info.value.field == "env_id"
    with pytest.raises(ConfigError) as exc_info:
        auv_gym.default_config("AUVDepth-v0", "stormy")
    assert exc_info.value.field == "scenario"


def test_bad_config_through_make_raises_package_error():
    with pytest.raises(UnknownConfigKeyError) as exc_info:
        gymnasium.make("AUVDepth-v0", plant={"mas": 30.0})
    assert exc_info.value.field == "plant.mas"
    with pytest.raises(ConfigError) as exc_info:
        gymnasium.make("AUVDepth-v0", dead_zone={"b_minus": [-1.0, 0.5, -1.0]})
    assert exc_info.value.field == "dead_zone.b_minus[1]"


def test_render_mode_unsupported():
    with pytest.raises(ConfigError):
        AUVDepthEnv(render_mode="video")


def test_huge_integer_config_value():
    # Python ints beyond f64 range cannot be carried; it must still be a package error.
    with pytest.raises(AuvGymError):
        AUVDepthEnv(physics_dt=10**400)


# --------------------------------------------------------------------------- regressions (bugs found and fixed)


@pytest.mark.parametrize(
    ("scenario", "config", "field"),
    [
        ("paper", {"uncertainty": []}, "uncertainty"),
        ("paper", {"plant": [35.0]}, "plant"),
        ("randomized", {"initial": [1.0]}, "initial"),
    ],
    ids=["uncertainty", "plant", "initial"],
)
def test_list_for_section_is_rejected(scenario, config, field):
    err = _raises(ConfigTypeError, scenario, **config)
    assert err.field == field


def test_huge_initial_range_rejected_or_finite():
    try:
        env = AUVDepthEnv("randomized", initial={"pitch_range": 1.7e308})
    except ConfigError as err:
        assert err.field == "initial.pitch_range"
        return
    obs, info = env.reset(seed=0)
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
    assert np.all(np.isfinite(info["state"]))


def test_observation_clip_beyond_float32_rejected_or_clean():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            env = AUVDepthEnv("randomized", observation={"clip": 1e39})
        except ConfigError as err:
            assert err.field == "observation.clip"
            return
    assert np.all(np.isfinite(env.observation_space.high))
