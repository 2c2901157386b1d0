"""Exceptions raised by auv-gym.

Every class derives from :class:`AuvGymError` and from the built-in exception a
user would naturally catch (``ValueError`` or ``TypeError``), so both
``except auv_gym.AuvGymError`` and ``except ValueError`` work. Configuration
errors carry the offending key path in ``field`` (for example
``"plant.mass"`` or ``"dead_zone.b_minus[1]"``).
"""

from __future__ import annotations

__all__ = [
    "AuvGymError",
    "ConfigError",
    "UnknownConfigKeyError",
    "ConfigTypeError",
    "StateError",
    "ActionError",
    "ActionTypeError",
    "ResetNeededError",
]


class AuvGymError(Exception):
    """Base class of every auv-gym error.

    ``field`` names the offending key path or argument (``"plant.mass"``,
    ``"render_mode"``), or is None where no single field is to blame.
    """

    def __init__(self, *args: object, field: str | None = None) -> None:
        super().__init__(*args)
        self._field = field

    @property
    def field(self) -> str | None:
        """The offending key path or argument."""
        if self._field is not None:
            return self._field
        # gymnasium.make re-raises a TypeError as type(e)(message) inside its except
        # block, which drops keywords but keeps the original as __context__.
        context = self.__context__
        if isinstance(context, AuvGymError) and type(context) is type(self):
            return context.field
        return None


class ConfigError(AuvGymError, ValueError):
    """A configuration value is invalid (non-positive mass, b- > 0, bad dt, ...)."""


class UnknownConfigKeyError(ConfigError):
    """A configuration key that no parameter knows (typos included)."""


class StateError(ConfigError):
    """A saved state (a pickle, ``get_state``) that cannot be restored: another format
    version, or a value that its configuration, its episode seed or its own
    invariants rule out. ``field`` is the path in the state, e.g.
    ``"state.episode.lp.plant.state[2]"``."""


class ConfigTypeError(AuvGymError, TypeError):
    """A configuration value has the wrong type (a string for a number, ...)."""


class ActionError(AuvGymError, ValueError):
    """An action of the wrong shape, or with NaN/inf components."""


class ActionTypeError(AuvGymError, TypeError):
    """An action that is not numeric (strings, objects, complex numbers)."""


class ResetNeededError(AuvGymError, ValueError):
    """``step()`` before the first ``reset()``, or after the episode ended.

    A ``ValueError`` like every other misuse, so ``except ValueError`` catches all
    bad input.
    """
