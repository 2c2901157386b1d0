"""The Gymnasium side shared by every native env: spaces from the core, seeding,
dtype checks, pickling. Each env subclass names its core class and documents itself."""

from __future__ import annotations

import importlib
import os
import sys
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from auv_gym._actions import as_action
from auv_gym._config import from_json, info_level, merge_config, rename_keys, to_json
from auv_gym._seeding import master_seed
from auv_gym.errors import ConfigError, ConfigTypeError, UnknownConfigKeyError

RENDER_MODES = ("rgb_array", "human")


def has_display() -> bool:
    """Whether a window can open (render_mode="human")."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or sys.platform in ("darwin", "win32")


class NativeSingleEnv(gym.Env[np.ndarray, np.ndarray], EzPickle):
    """Base of the single envs; see the subclasses for the spec."""

    # "human" is listed even headless (make() would otherwise wrap rgb_array frames in
    # Gymnasium's pygame HumanRendering); without a display it warns and shows no window.
    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 20}
    _core_class: Any = None
    # "module:Class" of the env's renderer, imported only when a render_mode is set,
    # so an env without rendering never imports matplotlib or pays for frames.
    _renderer: str = ""

    def __init__(
        self, scenario: str = "randomized", render_mode: str | None = None, info: str = "full", **config: Any
    ) -> None:
        # A renamed key (AUVDepth's residual_mode) warns and travels under its new name,
        # into pickles too.
        config = rename_keys(config, self._core_class.renamed_keys, warn=True)
        EzPickle.__init__(self, scenario=scenario, render_mode=render_mode, info=info, **config)
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ConfigError(
                f"render_mode {render_mode!r} is not supported; use one of {list(RENDER_MODES)} or None",
                field="render_mode",
            )
        self.info_level = info_level(info)
        if render_mode is not None and self.info_level != "full":
            # The frames draw the info's state, commands and disturbance.
            raise ConfigError(f"render_mode {render_mode!r} needs info='full', got info={info!r}", field="info")
        self.render_mode = render_mode
        self._scenario, self._make_config = scenario, config
        self._core = self._core_class(scenario, to_json(config), self.info_level)
        # (scenario, config) of an episode started with reset(options=...), else None.
        self._episode_source: tuple[str, dict[str, Any]] | None = None
        clip = np.float32(self._core.observation_clip)
        self.observation_space = spaces.Box(-clip, clip, (self._core.observation_dim,), np.float32)
        self._action_dim = self._core.action_dim
        self.action_space = spaces.Box(-1.0, 1.0, (self._action_dim,), np.float32)
        # One frame per agent step: videos play in real time.
        self.metadata = {**self.metadata, "render_fps": 1.0 / self._core.control_dt}
        self._rust_seeded = False
        self._frames: Any = None
        if render_mode is not None:
            module, name = self._renderer.split(":")
            self._frames = getattr(importlib.import_module(module), name)(self)

    @property
    def config(self) -> dict[str, Any]:
        """The resolved configuration (a fresh dict)."""
        return from_json(self._core.config_json())

    @property
    def control_dt(self) -> float:
        """Agent step [s]."""
        return self._core.control_dt

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Starts an episode. ``options`` applies to that one episode:

        - ``{"config": {...}}``: configuration overrides (the ``make`` keywords, nested
          dicts merging key by key) on top of the env's own. The episode is the one an
          env made with those overrides draws from the same seed sequence, so a reset
          without a seed continues the sequence.
        - ``{"case": case}``: one benchmark case (an ``auv_gym.suite.Case``, or a dict
          with ``scenario``, ``seed`` and ``config``), with the case's own seed unless
          ``seed`` is given: the episode of ``case.make_env(env_id, **make_kwargs)``
          reset with that seed, bit for bit (the env's own keywords, such as a base
          controller, win).

        The next reset without options returns to the env's own configuration. Options
        that would change the observation or action space (a base controller, a
        residual mode) raise :class:`~auv_gym.errors.ConfigError` with
        ``field="options.config"``; unknown option keys raise
        :class:`~auv_gym.errors.UnknownConfigKeyError`.
        """
        source, case_seed = _episode_source(self._scenario, self._make_config, options, self._core_class.renamed_keys)
        if source != self._episode_source:
            scenario, config = source or (self._scenario, self._make_config)
            self._core.reconfigure(scenario, to_json(config))
            self._episode_source = source
        if seed is None and case_seed is not None:
            seed = case_seed
        super().reset(seed=seed)
        rust_seed = None
        if seed is not None or not self._rust_seeded:
            rust_seed = master_seed(self.np_random)
            self._rust_seeded = True
        obs, info = self._core.reset(rust_seed)
        self._after("reset", obs, info)
        return obs, info

    def step(self, action):
        out = self._core.step(as_action(action, self._action_dim))
        if self._frames is not None:  # one attribute test per step without a render mode
            self._after("step", out[0], out[4])
        return out

    def _after(self, event: str, obs: np.ndarray, info: dict[str, Any]) -> None:
        if self._frames is not None:
            getattr(self._frames, event)(obs, info)
            if self.render_mode == "human":
                self._frames.show()

    def render(self) -> np.ndarray | None:
        """``render_mode="rgb_array"``: the current frame, uint8 (480, 640, 3), one per
        agent step (``metadata["render_fps"]`` is ``1 / control_dt``, so videos play in
        real time); ``"human"``: the same frame in a matplotlib window, where a display
        exists. Without a render mode nothing is drawn or imported."""
        if self._frames is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to make()")
            return None
        if self.render_mode == "human":
            self._frames.show()
            return None
        return self._frames.frame()

    def close(self) -> None:
        if self._frames is not None:
            self._frames.close()
        super().close()

    # Pickling and deepcopy carry the whole mid-episode state (plant, controller,
    # RNG positions, np_random), so a copy continues the same trajectory bit for bit.
    def __getstate__(self) -> dict[str, Any]:
        state = EzPickle.__getstate__(self)
        state["_native_state"] = {
            "core": self._core.get_state(),
            "np_random": self._np_random,
            "np_random_seed": self._np_random_seed,
            "rust_seeded": self._rust_seeded,
            "episode_source": self._episode_source,
        }
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        native = state.pop("_native_state", None)
        # A pickle from before a key was renamed holds the former name: it moves silently
        # (the core state parses it as it is).
        renamed = self._core_class.renamed_keys
        state["_ezpickle_kwargs"] = rename_keys(state.get("_ezpickle_kwargs", {}), renamed, warn=False)
        EzPickle.__setstate__(self, state)
        if native is not None:
            source = native.get("episode_source")
            if source is not None:
                source = (source[0], rename_keys(source[1], renamed, warn=False))
                self._core.reconfigure(source[0], to_json(source[1]))
                self._episode_source = source
            self._core.set_state(native["core"])
            self._np_random = native["np_random"]
            self._np_random_seed = native["np_random_seed"]
            self._rust_seeded = native["rust_seeded"]


RESET_OPTIONS = ("config", "case")


def _episode_source(
    scenario: str, make_config: dict[str, Any], options: dict[str, Any] | None, renamed: list[tuple[str, str]]
) -> tuple[tuple[str, dict[str, Any]] | None, int | None]:
    """The (scenario, config) that ``options`` asks for this one episode (None: the
    env's own), and the seed a suite case brings; a renamed key (``renamed``: the
    core's (former name, name) pairs) moves to its name, with a warning in
    ``options["config"]``."""
    if not options:
        return None, None
    if not isinstance(options, dict):
        raise ConfigTypeError(f"options must be a dict, got {type(options).__name__}", field="options")
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise UnknownConfigKeyError(
            f"unknown reset option {unknown[0]!r}; known: {list(RESET_OPTIONS)}", field=f"options.{unknown[0]}"
        )
    if "config" in options and "case" in options:
        raise ConfigError("pass either options['config'] or options['case'], not both", field="options")
    if "config" in options:
        overrides = options["config"]
        if not isinstance(overrides, dict):
            raise ConfigTypeError("options['config'] must be a dict of make() keywords", field="options.config")
        return (scenario, merge_config(make_config, rename_keys(overrides, renamed, warn=True))), None
    case = options["case"]
    if isinstance(case, dict):
        missing = [k for k in ("scenario", "seed", "config") if k not in case]
        if missing:
            raise ConfigError(f"options['case'] lacks {missing[0]!r}", field=f"options.case.{missing[0]}")
        case_scenario, case_seed, case_config = case["scenario"], case["seed"], case["config"]
    elif all(hasattr(case, k) for k in ("scenario", "seed", "config")):
        case_scenario, case_seed, case_config = case.scenario, case.seed, case.config
    else:
        raise ConfigTypeError(
            "options['case'] must be an auv_gym.suite.Case or a dict with scenario, seed and config",
            field="options.case",
        )
    # As Case.make_env(env_id, **make_config): the env's own keywords (a base controller, ...) win,
    # and a case's renamed key (suite data, perhaps written before the rename) moves silently.
    case_config = rename_keys(case_config, renamed, warn=False)
    return (case_scenario, merge_config(case_config, make_config)), int(case_seed)
