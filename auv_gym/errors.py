"""Exceptions raised by auv-gym.

Every class derives from :class:`AuvGymError` and from the built-in exception a
user would naturally catch (``ValueError`` or ``TypeError``), so both
``except auv_gym.AuvGymError`` and ``except ValueError`` work. Configuration
errors carry the offending key path in ``field`` (for example
``"plant.mass"`` or ``"dead_zone.b_minus[1]"``).
"""

from __future__ import annotations

import re

__all__ = [
    "AuvGymError",
    "ConfigError",
    "UnknownConfigKeyError",
    "ConfigTypeError",
    "ActionError",
    "ActionTypeError",
    "ResetNeededError",
]


class AuvGymError(Exception):
    """Base class of every auv-gym error."""

    field: str | None = None


class ConfigError(AuvGymError, ValueError):
    """A configuration value is invalid (non-positive mass, b- > 0, bad dt, ...)."""


class UnknownConfigKeyError(ConfigError):
    """A configuration key that no parameter knows (typos included)."""


class ConfigTypeError(AuvGymError, TypeError):
    """A configuration value has the wrong type (a string for a number, ...)."""

    def __init__(self, *args: object) -> None:
        super().__init__(*args)
        # gymnasium.make re-raises TypeErrors as type(e)(message), dropping attributes:
        # recover the key path from the message ("configuration key `plant.mass` ...").
        match = re.search(r"`([^`]+)`", str(args[0])) if args else None
        if match:
            self.field = match.group(1)


class ActionError(AuvGymError, ValueError):
    """An action of the wrong shape, or with NaN/inf components."""


class ActionTypeError(AuvGymError, TypeError):
    """An action that is not numeric (strings, objects, complex numbers)."""


class ResetNeededError(AuvGymError, ValueError):
    """``step()`` before the first ``reset()``, or after the episode ended.

    A ``ValueError`` like every other misuse, so ``except ValueError`` catches all
    bad input.
    """
