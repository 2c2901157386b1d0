"""Turn ``gymnasium.make`` keyword arguments into the JSON the Rust core parses.

Only transport lives here: NumPy scalars and arrays become plain numbers and
lists, and non-finite floats are rejected with the key path (JSON cannot carry
them), and a key the core renamed moves to its new name (:func:`rename_keys`).
Every other check, unknown keys included, happens in Rust.
"""

from __future__ import annotations

import json
import math
import os
import sys
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.errors import ConfigError, ConfigTypeError


INFO_LEVELS = ("full", "lean")


def info_level(value: Any) -> str:
    """The ``info`` keyword of every entry point, checked: ``"full"`` (every diagnostic
    field) or ``"lean"`` (``termination`` and ``episode_seed`` only)."""
    if not isinstance(value, str):
        raise ConfigTypeError(f"info must be one of {list(INFO_LEVELS)}, got {value!r}", field="info")
    if value not in INFO_LEVELS:
        raise ConfigError(f"info {value!r} is not one of {list(INFO_LEVELS)}", field="info")
    return value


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




def rename_keys(config: Mapping[str, Any], renamed: Iterable[tuple[str, str]], *, warn: bool) -> dict[str, Any]:
    """``config`` with each top-level key the core renamed under its new name.

    ``renamed`` holds (former name, name) pairs: the ``renamed_keys`` of the env's
    core class. With ``warn`` (user code passed the keys) each former name gives a
    ``DeprecationWarning`` naming both keys, attributed to the caller's line; keys read
    back from what auv-gym wrote before the rename (pickles, shipped files) move
    silently. Both names at once raise :class:`~auv_gym.errors.ConfigError` with
    ``field`` the former name.
    """
    out = dict(config)
    for old, new in renamed:
        if old not in out:
            continue
        if new in out:
            err = ConfigError(
                f"invalid configuration value for `{old}`: is the former name of `{new}`, which is also given: "
                f"pass `{new}` only",
                field=old,
            )
            raise err
        if warn:
            warnings.warn(
                f"the configuration key `{old}` is deprecated: it is now `{new}` (same values); pass {new}=... instead",
                DeprecationWarning,
                stacklevel=_user_stacklevel(),
            )
        out = {(new if key == old else key): value for key, value in out.items()}
    return out


def _user_stacklevel() -> int:
    """The ``stacklevel`` of ``warnings.warn`` (called from :func:`rename_keys`) that
    names the first frame outside auv-gym and Gymnasium."""
    import gymnasium

    # auv-gym's and Gymnasium's own frames (make, wrappers, the vector and SB3 classes).
    internal = tuple(str(Path(m).resolve().parent) + os.sep for m in (__file__, gymnasium.__file__))
    frame, level = sys._getframe(2), 2
    while frame is not None and str(Path(frame.f_code.co_filename).resolve()).startswith(internal):
        frame, level = frame.f_back, level + 1
    return level
