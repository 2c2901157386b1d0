"""Configuration errors of every registered env, written once: every key of the env's
default configuration, walked, must reject an unknown sub-key, a value of the wrong type,
a non-finite number and an unknown option name with the package's own error naming the
key path in ``field``; so a new env, section or key is checked without a line here. The
physically invalid values of each env's own keys stay in ``test_bad_input.py`` (AUV) and
``test_rov_env.py`` (ROV).

``pyo3_runtime.PanicException`` derives from ``BaseException``: ``config_error`` catches
only ``AuvGymError``, so a panic fails the test.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import gymnasium
import numpy as np
import pytest

import auv_gym
from auv_gym.errors import AuvGymError, ConfigError, ConfigTypeError, UnknownConfigKeyError
from auv_gym.registry import ENV_IDS

EVERY_ENV = pytest.mark.parametrize("env_id", ENV_IDS)


def leaves(config: dict[str, Any], path: tuple[str, ...] = ()) -> Iterator[tuple[tuple[str, ...], Any]]:
    """Every (key path, value) of a default configuration, sections included."""
    for key, value in config.items():
        yield (*path, key), value
        if isinstance(value, dict):
            yield from leaves(value, (*path, key))


def nested(path: tuple[str, ...], value: Any) -> dict[str, Any]:
    """The ``make`` keywords that set ``path`` to ``value`` (``("a", "b")`` -> ``{"a": {"b": value}}``)."""
    for key in reversed(path[1:]):
        value = {key: value}
    return {path[0]: value}


def is_float_list(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(type(x) is float for x in value)


def config_error(env_class: type, config: dict[str, Any]) -> tuple[str, str | None, str]:
    """(class name, field, message) of what building the bare env with ``config`` raises."""
    try:
        env_class(**config)
    except AuvGymError as err:
        return type(err).__name__, err.field, str(err)
    return "no error", None, ""


# --------------------------------------------------------------------------- every key of the default config


@EVERY_ENV
def test_every_section_rejects_unknown_keys(env_id, env_class):
    cases = [({"foo": 1}, "foo"), ({"physics_DT": 0.001}, "physics_DT")]
    cases += [
        (nested((*path, "no_such_key"), 1.0), ".".join((*path, "no_such_key")))
        for path, value in leaves(auv_gym.default_config(env_id))
        if isinstance(value, dict)
    ]
    wrong = []
    for config, field in cases:
        name, got, message = config_error(env_class(env_id), config)
        if (name, got) != ("UnknownConfigKeyError", field) or field not in message:
            wrong.append(f"{config}: {name} field={got!r}")
    assert not wrong, "\n".join(wrong)
    assert issubclass(UnknownConfigKeyError, ConfigError) and issubclass(UnknownConfigKeyError, ValueError)


@EVERY_ENV
def test_every_key_rejects_a_value_of_the_wrong_type(env_id, env_class):
    cases: list[tuple[dict[str, Any], str]] = []
    for path, value in leaves(auv_gym.default_config(env_id)):
        field = ".".join(path)
        if isinstance(value, dict):
            wrong_values = ["heavy", 3.0, [1.0], {1: 30.0}]  # the last: a key that is not a string
        elif type(value) is float:
            wrong_values = ["fast", True, None, object(), 1j, {1, 2}]  # serde: a JSON boolean is not an f64
        elif type(value) is bool:
            wrong_values = ["yes"]
        elif type(value) is str:
            wrong_values = [3, None]
        elif is_float_list(value):
            wrong_values = ["abc", 1.0]
            cases.append((nested(path, ["fast"] + value[1:]), f"{field}[0]"))
        else:
            continue
        cases += [(nested(path, wrong), field) for wrong in wrong_values]
    assert len(cases) > 20
    wrong = []
    for config, field in cases:
        name, got, message = config_error(env_class(env_id), config)
        if (name, got) != ("ConfigTypeError", field) or field not in message:
            wrong.append(f"{config}: {name} field={got!r}")
    assert not wrong, "\n".join(wrong)
    assert issubclass(ConfigTypeError, TypeError)


@EVERY_ENV
def test_every_number_rejects_non_finite_values(env_id, env_class):
    cases: list[tuple[dict[str, Any], str]] = []
    for path, value in leaves(auv_gym.default_config(env_id)):
        field = ".".join(path)
        if type(value) is float:
            bad_values = (math.nan, math.inf, -math.inf, np.float32("nan"))
            cases += [(nested(path, bad), field) for bad in bad_values]
        elif is_float_list(value):
            last = len(value) - 1
            cases.append((nested(path, [math.nan] + value[1:]), f"{field}[0]"))
            cases.append((nested(path, np.array(value[:-1] + [-np.inf])), f"{field}[{last}]"))
    wrong = []
    for config, field in cases:
        name, got, message = config_error(env_class(env_id), config)
        if (name, got) != ("ConfigError", field) or field not in message:
            wrong.append(f"{config}: {name} field={got!r}")
    assert not wrong, "\n".join(wrong)


@EVERY_ENV
def test_every_option_name_is_checked(env_id, env_class):
    wrong = []
    for path, value in leaves(auv_gym.default_config(env_id)):
        if type(value) is str:
            name, got, message = config_error(env_class(env_id), nested(path, "no-such-option"))
            if (name, got) != ("ConfigError", ".".join(path)) or "no-such-option" not in message:
                wrong.append(f"{'.'.join(path)}: {name} field={got!r}")
    assert not wrong, "\n".join(wrong)


@EVERY_ENV
@pytest.mark.parametrize(
    ("config", "field", "value"),
    [
        ({"physics_dt": 0.0}, "physics_dt", "0"),
        ({"physics_dt": -0.001}, "physics_dt", "-0.001"),
        ({"control_dt": 0.0}, "control_dt", "0"),
        ({"control_dt": 0.0505}, "control_dt", "0.0505"),  # not a whole number of physics steps
        ({"episode_time": -1.0}, "episode_time", "-1"),
    ],
)
def test_invalid_time_steps(env_id, env_class, config, field, value):
    with pytest.raises(ConfigError) as exc_info:
        env_class(env_id)(**config)
    err = exc_info.value
    assert isinstance(err, ValueError) and not isinstance(err, (UnknownConfigKeyError, ConfigTypeError))
    assert err.field == field and field in str(err) and value in str(err)


@EVERY_ENV
def test_unknown_scenario_and_env_id(env_id, env_class):
    for make in (lambda: env_class(env_id)("stormy"), lambda: gymnasium.make(env_id, scenario="stormy"),
                 lambda: auv_gym.default_config(env_id, "stormy")):
        with pytest.raises(ConfigError) as exc_info:
            make()
        assert exc_info.value.field == "scenario" and "stormy" in str(exc_info.value)
    with pytest.raises(ConfigError) as exc_info:
        auv_gym.default_config(env_id.replace("-v", "-x"))
    assert exc_info.value.field == "env_id"


@EVERY_ENV
def test_render_mode_unsupported_and_huge_integers(env_id, env_class):
    with pytest.raises(ConfigError) as exc_info:
        env_class(env_id)(render_mode="video")
    assert exc_info.value.field == "render_mode"
    # Python ints beyond f64 range cannot be carried; it must still be a package error.
    with pytest.raises(AuvGymError):
        env_class(env_id)(physics_dt=10**400)


@EVERY_ENV
def test_bad_config_through_make_raises_package_error(env_id):
    section = next(k for k, v in auv_gym.default_config(env_id).items() if isinstance(v, dict))
    with pytest.raises(UnknownConfigKeyError) as exc_info:
        gymnasium.make(env_id, **{section: {"no_such_key": 1.0}})
    assert exc_info.value.field == f"{section}.no_such_key"
    # gymnasium.make re-raises TypeErrors as type(e)(message): the field survives.
    with pytest.raises(ConfigTypeError) as exc_info:
        gymnasium.make(env_id, **{section: "heavy"})
    assert exc_info.value.field == section
    with pytest.raises(ConfigError) as exc_info:
        gymnasium.make(env_id, control_dt=0.0)
    assert exc_info.value.field == "control_dt"


# --------------------------------------------------------------------------- the shared sections
#
# observation, reward and envelope keep each env's own keys but obey one set of rules
# (rust/auv-core/src/sim/sections.rs): the same bad value must give the same error
# (class, field and message) in every env.

REFERENCE_ENV = ENV_IDS[0]

SHARED_BAD_VALUES = [
    pytest.param({"observation": {"clip": 1e300}}, "observation.clip", id="clip-1e300"),  # AUVPitch-v0 took it
    pytest.param({"observation": {"clip": 1e39}}, "observation.clip", id="clip-beyond-float32"),
    pytest.param({"observation": {"clip": 1e6 * (1 + 1e-12)}}, "observation.clip", id="clip-just-above-1e6"),
    pytest.param({"observation": {"clip": 0.0}}, "observation.clip", id="clip-0"),
    pytest.param({"reward": {"effort_weight": -0.5}}, "reward.effort_weight", id="negative-weight"),
    pytest.param({"reward": {"rate_weight": 1e308, "effort_weight": 1e308}}, "reward", id="weights-add-up-to-inf"),
    pytest.param({"envelope": {"divergence_limit": -1.0}}, "envelope.divergence_limit", id="divergence-limit"),
]


@EVERY_ENV
@pytest.mark.parametrize(("config", "field"), SHARED_BAD_VALUES)
def test_a_bad_shared_section_value_gets_the_same_error_in_every_env(env_id, env_class, config, field):
    got = config_error(env_class(env_id), config)
    assert got[:2] == ("ConfigError", field), got
    assert got == config_error(env_class(REFERENCE_ENV), config)


@EVERY_ENV
def test_the_largest_observation_clip_is_accepted_and_bounds_the_space(env_id, env_class):
    env = env_class(env_id)(observation={"clip": 1e6})
    assert env.observation_space.high.max() == np.float32(1e6) and np.isfinite(env.observation_space.low).all()


def section_rule(path: tuple[str, ...], value: Any) -> list[tuple[Any, str]] | None:
    """The values key ``path`` of a shared section must reject, with the field each
    error names (None: a key without a rule: a string option or a sub-section)."""
    field, key = ".".join(path), path[-1]
    if isinstance(value, (str, dict)):
        return None
    if key == "preview":
        return [([1.0, -0.5], f"{field}[1]"), ([0.0] * 17, field)]
    if key.endswith("_weight"):
        return [(-1.0, field)]
    if key.endswith(("_scale", "_limit")) or key.startswith("max_") or key == "clip":
        return [(0.0, field), (-1.0, field)]
    return []  # a number without a known rule: reported below


@EVERY_ENV
def test_every_key_of_the_shared_sections_follows_the_shared_rules(env_id, env_class):
    """Every key of the env's default observation, reward and envelope sections, walked:
    weights reject negatives, scales, clips and limits (`max_*`, `*_limit`) reject 0 and negatives, a preview
    rejects a negative time and more than 16, each naming the key; a number with none of
    these names has no shared rule and fails here."""
    default = auv_gym.default_config(env_id)
    wrong, checked = [], 0
    for section in ("observation", "reward", "envelope"):
        for path, value in leaves(default[section], (section,)):
            rule = section_rule(path, value)
            if rule is None:
                continue
            if not rule:
                wrong.append(f"{'.'.join(path)}: no shared rule")
            for bad, field in rule:
                checked += 1
                name, got, _ = config_error(env_class(env_id), nested(path, bad))
                if (name, got) != ("ConfigError", field):
                    wrong.append(f"{'.'.join(path)} = {bad!r}: {name} field={got!r}")
    assert checked >= 12 and not wrong, "\n".join(wrong)
