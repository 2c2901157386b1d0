"""The Gymnasium side shared by every native env: spaces from the core, seeding,
dtype checks, pickling. Each env subclass names its core class and documents itself."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from auv_gym._actions import as_action
from auv_gym._config import from_json, to_json
from auv_gym._seeding import master_seed
from auv_gym.errors import ConfigError


class NativeSingleEnv(gym.Env[np.ndarray, np.ndarray], EzPickle):
    """Base of the single envs; see the subclasses for the spec."""

    metadata = {"render_modes": [], "render_fps": 20}
    _core_class: Any = None

    def __init__(self, scenario: str = "randomized", render_mode: str | None = None, **config: Any) -> None:
        EzPickle.__init__(self, scenario=scenario, render_mode=render_mode, **config)
        if render_mode is not None:
            err = ConfigError(f"render_mode {render_mode!r} is not supported; {type(self).__name__} has no renderer")
            err.field = "render_mode"
            raise err
        self.render_mode = render_mode
        self._core = self._core_class(scenario, to_json(config))
        clip = np.float32(self._core.observation_clip)
        self.observation_space = spaces.Box(-clip, clip, (self._core.observation_dim,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (self._core.action_dim,), np.float32)
        self._rust_seeded = False

    @property
    def config(self) -> dict[str, Any]:
        """The resolved configuration (a fresh dict)."""
        return from_json(self._core.config_json())

    @property
    def control_dt(self) -> float:
        """Agent step [s]."""
        return self._core.control_dt

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        rust_seed = None
        if seed is not None or not self._rust_seeded:
            rust_seed = master_seed(self.np_random)
            self._rust_seeded = True
        return self._core.reset(rust_seed)

    def step(self, action):
        return self._core.step(as_action(action, self._core.action_dim))

    # Pickling and deepcopy carry the whole mid-episode state (plant, controller,
    # RNG positions, np_random), so a copy continues the same trajectory bit for bit.
    def __getstate__(self) -> dict[str, Any]:
        state = EzPickle.__getstate__(self)
        state["_native_state"] = {
            "core": self._core.get_state(),
            "np_random": self._np_random,
            "np_random_seed": self._np_random_seed,
            "rust_seeded": self._rust_seeded,
        }
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        native = state.pop("_native_state", None)
        EzPickle.__setstate__(self, state)
        if native is not None:
            self._core.set_state(native["core"])
            self._np_random = native["np_random"]
            self._np_random_seed = native["np_random_seed"]
            self._rust_seeded = native["rust_seeded"]
