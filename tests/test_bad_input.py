"""``AUVDepth-v0``'s own bad configurations raise the package's own exception classes,
never a pyo3 PanicException, naming the key path of the AUV's sections in ``field``.

Every check uses ``pytest.raises`` with a specific ``auv_gym.errors`` class:
``pyo3_runtime.PanicException`` derives from ``BaseException``, so it would
escape these and fail the test. Bad actions, episode bookkeeping, and the errors of
every key of every env's default configuration (unknown keys, wrong types, non-finite
numbers, unknown option names, scenarios and render modes) are in
``test_contract_single.py`` and ``test_contract_config.py``.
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


# --------------------------------------------------------------------------- configuration


def _raises(cls, scenario="randomized", **config):
    with pytest.raises(cls) as exc_info:
        AUVDepthEnv(scenario, **config)
    return exc_info.value


@pytest.mark.parametrize(
    ("config", "field"),
    [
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
        ({"dead_zone": {"b_plus": [1.0, 2.0]}}, "dead_zone.b_plus"),
        ({"dead_zone": {"b_plus": [1.0, 2.0, 3.0, 4.0]}}, "dead_zone.b_plus"),
        ({"dead_zone": {"randomize": 1}}, "dead_zone.randomize"),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_ill_typed_value(config, field):
    err = _raises(ConfigTypeError, **config)
    assert isinstance(err, TypeError)
    assert err.field == field
    assert field in str(err)


@pytest.mark.parametrize(
    ("config", "field", "value"),
    [
        ({"plant": {"mass": 0.0}}, "plant.mass", "0"),
        ({"plant": {"mass": -30.0}}, "plant.mass", "-30"),
        ({"plant": {"iy": 0.0}}, "plant.iy", "0"),
        ({"plant": {"iy": -1.0}}, "plant.iy", "-1"),
        ({"dead_zone": {"b_minus": [-1.0, 0.5, -1.0]}}, "dead_zone.b_minus[1]", "0.5"),
        ({"dead_zone": {"b_plus": [1.0, 1.0, -0.5]}}, "dead_zone.b_plus[2]", "-0.5"),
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


def test_non_finite_list_element_names_its_index():
    err = _raises(ConfigError, dead_zone={"b_plus": [1.0, math.nan, 1.0]})
    assert isinstance(err, ValueError)
    assert err.field == "dead_zone.b_plus[1]" and "dead_zone.b_plus[1]" in str(err)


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


def test_option_names_are_case_sensitive():
    err = _raises(ConfigError, disturbance={"kind": "Sinusoid"})
    assert isinstance(err, ValueError)
    assert err.field == "disturbance.kind" and "Sinusoid" in str(err)


def test_bad_config_through_make_raises_package_error():
    with pytest.raises(UnknownConfigKeyError) as exc_info:
        gymnasium.make("AUVDepth-v0", plant={"mas": 30.0})
    assert exc_info.value.field == "plant.mas"
    with pytest.raises(ConfigError) as exc_info:
        gymnasium.make("AUVDepth-v0", dead_zone={"b_minus": [-1.0, 0.5, -1.0]})
    assert exc_info.value.field == "dead_zone.b_minus[1]"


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
