"""Turn ``gymnasium.make`` keyword arguments into the JSON the Rust core parses.

Only transport lives here: NumPy scalars and arrays become plain numbers and
lists, and non-finite floats are rejected with the key path (JSON cannot carry
them). Every other check, unknown keys included, happens in Rust.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from auv_gym.errors import ConfigError, ConfigTypeError


def to_json(overrides: Mapping[str, Any]) -> str:
    """Serialize configuration overrides for the core."""
    return json.dumps(_plain(overrides, ""), allow_nan=False)


def _plain(value: Any, path: str) -> Any:
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                err = ConfigTypeError(f"configuration keys must be strings, got {key!r} under {path or '<root>'}", field=path or "<root>")
                raise err
            out[key] = _plain(item, f"{path}.{key}" if path else key)
        return out
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(item, f"{path}[{i}]") for i, item in enumerate(value)]
    if isinstance(value, np.generic):
        value = value.item()
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            err = ConfigError(f"invalid configuration value for `{path}`: must be finite, got {value}", field=path)
            raise err
        return value
    err = ConfigTypeError(
        f"configuration key `{path}` has the wrong type: {type(value).__name__} is not a number, string, list or mapping", field=path
    )
    raise err


def from_json(text: str) -> dict[str, Any]:
    """Parse a configuration returned by the core."""
    return json.loads(text)


def merge_config(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over`` merged into ``base`` key by key (nested dicts merge, other values replace)."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge_config(out[key], value)
        else:
            out[key] = value
    return out
