"""Validation of agent actions at the Python boundary (dtype and shape).

Finiteness and clipping are checked again in Rust, which owns the semantics.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_gym.errors import ActionError, ActionTypeError


# Native-endian float64 and float32, the two dtypes Rust reads directly.
_F64, _F32 = np.dtype(np.float64), np.dtype(np.float32)


def as_action(action: Any, dim: int) -> np.ndarray:
    """``action`` as a float32 or float64 array of shape ``(dim,)`` (converted from any
    real array-like of that shape); Rust reads it without keeping it.

    Finiteness is checked in Rust, which names the offending component.
    """
    if type(action) is np.ndarray and action.shape == (dim,) and (action.dtype is _F64 or action.dtype is _F32):
        return action  # the common case (SB3, Gymnasium samples): no conversion
    if isinstance(action, (str, bytes)):
        raise ActionTypeError(f"action must be a numeric array of shape ({dim},), got {type(action).__name__}")
    try:
        arr = np.asarray(action)
    except (TypeError, ValueError) as exc:
        raise ActionTypeError(f"action cannot be converted to a numeric array: {exc}") from None
    if arr.dtype.kind not in "fiu":
        raise ActionTypeError(f"action must be a real numeric array (float or int), got dtype {arr.dtype}")
    if arr.shape != (dim,):
        raise ActionError(f"action must have shape ({dim},), got {arr.shape}")
    return np.array(arr, dtype=np.float64, copy=True)


def as_batch_actions(actions: Any, num_envs: int, dim: int) -> np.ndarray:
    """A contiguous float64 copy of a batch of actions of shape ``(num_envs, dim)``."""
    if isinstance(actions, (str, bytes)):
        raise ActionTypeError(f"actions must be a numeric array of shape ({num_envs}, {dim}), got {type(actions).__name__}")
    try:
        arr = np.asarray(actions)
    except (TypeError, ValueError) as exc:
        raise ActionTypeError(f"actions cannot be converted to a numeric array: {exc}") from None
    if arr.dtype.kind not in "fiu":
        raise ActionTypeError(f"actions must be a real numeric array (float or int), got dtype {arr.dtype}")
    if arr.shape == (num_envs * dim,) and dim == 1:
        arr = arr.reshape(num_envs, 1)
    if arr.shape != (num_envs, dim):
        raise ActionError(f"actions must have shape ({num_envs}, {dim}), got {arr.shape}")
    return np.array(arr, dtype=np.float64, order="C", copy=True)
