"""auv-gym: Gymnasium environments for underwater-vehicle control with a Rust core.

``import auv_gym`` registers the environments with Gymnasium::

    import gymnasium as gym
    import auv_gym

    env = gym.make("AUVDepth-v0")
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium

from auv_gym import _core
from auv_gym._config import from_json, rename_keys
from auv_gym.registry import ENV_IDS, SPECS
from auv_gym.registry import spec as registry_spec
from auv_gym.errors import (
    ActionError,
    ActionTypeError,
    AuvGymError,
    ConfigError,
    ConfigTypeError,
    ResetNeededError,
    StateError,
    UnknownConfigKeyError,
)

__version__: str = _core.__version__



def default_config(env_id: str = "AUVDepth-v0", scenario: str | None = None) -> dict[str, Any]:
    """The complete default configuration of ``env_id`` for ``scenario`` (the env's
    default scenario when None) as a plain dict.

    Edit it and pass it back: ``gymnasium.make(env_id, scenario=scenario, **cfg)``.
    """
    spec = SPECS.get(env_id)
    if spec is None:
        return from_json(_core.default_config(env_id, scenario or "randomized"))  # names the known ids
    return from_json(_core.default_config(spec.core_id, scenario or spec.default_scenario))


def migrate_config(env_id: str, config: Mapping[str, Any]) -> dict[str, Any]:
    """``config`` (``make`` keywords of ``env_id``) with every key renamed since it was
    written under its current name, silently (``AUVDepth``: ``residual_mode`` is now
    ``action_mode``).

    For configurations read back from files written before a rename, such as a run
    folder's recorded env keywords; code that passes a former name to ``make`` gets a
    ``DeprecationWarning`` instead. Suites (:func:`auv_gym.suite.load_suite`) and
    pickles migrate by themselves.
    """
    return rename_keys(config, registry_spec(env_id).renamed_keys, warn=False)


def _register() -> None:
    # Truncation is each env's own (``episode_time``) so a changed control_dt or
    # episode_time can never disagree with a registered step count.
    for env_id, spec in SPECS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point=spec.entry_point,
                vector_entry_point=spec.vector_entry_point,
                kwargs={"scenario": spec.default_scenario},
            )


_register()

__all__ = [
    "ENV_IDS",
    "ActionError",
    "ActionTypeError",
    "AuvGymError",
    "ConfigError",
    "ConfigTypeError",
    "ResetNeededError",
    "StateError",
    "UnknownConfigKeyError",
    "__version__",
    "default_config",
    "migrate_config",
]
