"""Native batched ``gymnasium.vector.VectorEnv`` for every auv-gym env.

``gymnasium.make_vec("AUVDepth-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds :class:`AUVDepthVectorEnv` (and ``"ROVPositioning-v0"``
:class:`ROVPositioningVectorEnv`): the N envs live in one Rust batch stepped in a
single call with the GIL released, with autoreset inside Rust. Env ``i`` seeded
with ``s`` walks through exactly the episodes of ``gymnasium.make("AUVDepth-v0")``
reset with ``seed=s`` (tested bit for bit).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from auv_gym import _core
from auv_gym._actions import as_batch_actions
from auv_gym._config import info_level, rename_keys, to_json
from auv_gym._seeding import master_seed, master_seed_of
from auv_gym.errors import ConfigError, UnknownConfigKeyError
from auv_gym.registry import SPECS, EnvSpec, stems


def normalize_seeds(seed: int | list[int | None] | None, num_envs: int) -> list[int | None]:
    """Gymnasium's convention: an int s seeds env i with s + i; a list gives one seed per env."""
    if seed is None:
        return [None] * num_envs
    if isinstance(seed, (int, np.integer)):
        return [int(seed) + i for i in range(num_envs)]
    seeds = list(seed)
    if len(seeds) != num_envs:
        err = ConfigError(f"seed list must have num_envs={num_envs} entries, got {len(seeds)}", field="seed")
        raise err
    return [None if s is None else int(s) for s in seeds]


def with_masks(info: dict[str, Any], mask: np.ndarray, copy: bool = True) -> dict[str, Any]:
    """Gymnasium's vector info layout: every key gets a ``_key`` boolean mask; with
    ``copy``, arrays are copies of the batch's buffers (which its next call rewrites)."""
    out: dict[str, Any] = {}
    # One block for every key's mask, handed out row by row (each row its own memory):
    # cheaper than one copy per key.
    masks = np.tile(mask, (len(info), 1))
    for (key, value), key_mask in zip(info.items(), masks):
        if isinstance(value, dict):
            value = with_masks(value, mask, copy)
        elif copy and isinstance(value, np.ndarray):
            value = value.copy()
        out[key] = value
        out[f"_{key}"] = key_mask
    return out


def check_num_envs(num_envs: Any) -> int:
    """``num_envs`` as a positive int, or a ConfigError naming it."""
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
        err = ConfigError(f"num_envs must be a positive integer, got {num_envs!r}", field="num_envs")
        raise err
    return int(num_envs)


_RUST_MODES = {
    AutoresetMode.NEXT_STEP: "next_step",
    AutoresetMode.SAME_STEP: "same_step",
    AutoresetMode.DISABLED: "disabled",
}


class NativeBatch:
    """Seeding and bookkeeping shared by the Gymnasium and SB3 adapters."""

    def __init__(self, core: Any, num_envs: int) -> None:
        self.core = core
        self.num_envs = num_envs
        self.seeded = np.zeros(num_envs, dtype=bool)
        self.entropy = np.random.default_rng()

    def rust_seeds(self, seeds: list[int | None], mask: np.ndarray | None = None) -> list[int | None]:
        """Master seeds for the Rust batch: a given seed maps exactly as ``env.reset(seed)``
        does; a never-seeded env gets fresh entropy; otherwise its sequence continues."""
        out: list[int | None] = []
        for i, s in enumerate(seeds):
            if mask is not None and not mask[i]:
                out.append(None)
            elif s is not None:
                out.append(master_seed_of(s))
            elif not self.seeded[i]:
                out.append(master_seed(self.entropy))
            else:
                out.append(None)
        chosen = np.ones(self.num_envs, dtype=bool) if mask is None else mask
        self.seeded |= chosen
        return out


class NativeVectorEnv(gym.vector.VectorEnv):
    """N native envs of one kind in one Rust batch (base of the per-env classes).

    Args:
        num_envs: number of envs.
        scenario: one of the env's scenarios (``"randomized"``, the default; see its docstring).
        autoreset_mode: ``NEXT_STEP`` (default), ``SAME_STEP`` (final data in
            ``info["final_obs"]`` / ``info["final_info"]``) or ``DISABLED`` (ended envs
            wait for ``reset(options={"reset_mask": mask})``; stepping one raises
            :class:`~auv_gym.errors.ResetNeededError` before any env moves).
        max_episode_steps: extra truncation after this many steps (as ``TimeLimit``).
        threads: worker threads across envs (1 = the calling thread only).
        kernel: ``"auto"`` (default) steps groups of 8 envs together on the env's SIMD
            lane kernel (REMUS: the whole agent step, Paper A controllers included;
            ROV: the RK4 step and the SMC/AFSMC) under the widest instruction set the
            CPU has; ``"avx512"``, ``"avx2"`` or ``"portable"``
            (the lanes without SIMD) pick one; ``"scalar"`` is the one-env-at-a-time
            reference path. All are bit-identical. :attr:`kernel` says which path
            runs (e.g. ``"remus-lanes8-avx512"``, ``"rov-lanes8-avx512"``).
        copy: return copies (the default, as Gymnasium's ``SyncVectorEnv``). With
            ``False``, observations, rewards, flags and info arrays are zero-copy views
            of the Rust batch's buffers, valid until the next ``step`` or ``reset``.
        info: ``"full"`` (the default: every field of the single env's info, as arrays
            over the envs) or ``"lean"`` (``termination`` and ``episode_seed`` only; the
            per-step diagnostics are neither built nor copied). See README, "Lean info".
        **config: the same keys as the single env's ``gymnasium.make`` keywords.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}
    _batch_class: Any = None

    def __init__(
        self,
        num_envs: int = 1,
        scenario: str = "randomized",
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        threads: int = 1,
        kernel: str = "auto",
        copy: bool = True,
        render_mode: str | None = None,
        info: str = "full",
        **config: Any,
    ) -> None:
        if render_mode is not None:
            err = ConfigError(f"render_mode {render_mode!r} is not supported", field="render_mode")
            raise err
        num_envs = check_num_envs(num_envs)
        config = rename_keys(config, self._batch_class.renamed_keys, warn=True)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ConfigError(
                f"autoreset_mode {autoreset_mode!r} is not one of {[m.value for m in AutoresetMode]}",
                field="autoreset_mode",
            ) from None
        self._init_kwargs = dict(
            num_envs=num_envs,
            scenario=scenario,
            autoreset_mode=mode,
            max_episode_steps=max_episode_steps,
            threads=threads,
            kernel=kernel,
            copy=copy,
            info=info,
            **config,
        )
        self.copy = bool(copy)
        if not isinstance(kernel, str):
            raise ConfigError(f"kernel must be a kernel name such as 'auto' or 'scalar', got {kernel!r}", field="kernel")
        self.info_level = info_level(info)
        core = self._batch_class(
            scenario, to_json(config), num_envs, _RUST_MODES[mode], max_episode_steps, int(threads), kernel, self.info_level
        )
        self._batch = NativeBatch(core, int(num_envs))
        self.num_envs = int(num_envs)
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.render_mode = None
        clip = np.float32(core.observation_clip)
        self.single_observation_space = spaces.Box(-clip, clip, (core.observation_dim,), np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, (core.action_dim,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        if isinstance(seed, np.integer):
            seed = int(seed)
        # The vector-level generator takes one int; per-env seeds go to Rust below.
        super().reset(seed=seed if isinstance(seed, int) else None)
        mask = None
        unknown = sorted(set(options or {}) - {"reset_mask"})
        if unknown:
            raise UnknownConfigKeyError(
                f"unknown vector reset option {unknown[0]!r}; the native vector env knows 'reset_mask'",
                field=f"options.{unknown[0]}",
            )
        if options is not None and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
                err = ConfigError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},)", field="reset_mask")
                raise err
        seeds = self._batch.rust_seeds(normalize_seeds(seed, self.num_envs), mask)
        obs, info = self._batch.core.reset(seeds, None if mask is None else mask.tolist())
        if self.copy:
            obs = obs.copy()
        return obs, with_masks(info, np.ones(self.num_envs, dtype=bool) if mask is None else mask, self.copy)

    def step(self, actions):
        actions = as_batch_actions(actions, self.num_envs, self.single_action_space.shape[0])
        obs, rewards, terminated, truncated, info = self._batch.core.step(actions)
        if self.copy:
            obs, rewards, terminated, truncated = obs.copy(), rewards.copy(), terminated.copy(), truncated.copy()
        everyone = np.ones(self.num_envs, dtype=bool)
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            final_mask = info.pop("final_mask").copy()
            final_obs_rows = info.pop("final_obs")
            final_info = info.pop("final_info")
            out = with_masks(info, everyone, self.copy)
            if final_mask.any():
                final_obs = np.full(self.num_envs, None, dtype=object)
                for i in np.flatnonzero(final_mask):
                    final_obs[i] = final_obs_rows[i].copy() if self.copy else final_obs_rows[i]
                out["final_obs"], out["_final_obs"] = final_obs, final_mask
                out["final_info"], out["_final_info"] = with_masks(final_info, final_mask, self.copy), final_mask
            return obs, rewards, terminated, truncated, out
        info.pop("was_reset", None)
        return obs, rewards, terminated, truncated, with_masks(info, everyone, self.copy)

    @property
    def kernel(self) -> str:
        """The path a step runs: ``"<kernel>-lanes8-<isa>"`` (SIMD lanes, the instruction
        set detected at run time) or ``"scalar"``."""
        return self._batch.core.kernel

    def time_native_steps(self, steps: int) -> float:
        """Seconds for ``steps`` zero-action batch steps inside Rust (benchmark reference)."""
        return self._batch.core.time_native_steps(int(steps))

    # Pickling and deepcopy carry every env's mid-episode state: the copy continues
    # the same trajectories bit for bit.
    def __getstate__(self):
        return {
            "init": self._init_kwargs,
            "core": self._batch.core.get_state(),
            "seeded": self._batch.seeded,
            "np_random": self._np_random,
            "np_random_seed": self._np_random_seed,
        }

    def __setstate__(self, state):
        # A pickle from before a key was renamed holds the former name: it moves silently.
        self.__init__(**rename_keys(state["init"], self._batch_class.renamed_keys, warn=False))
        self._batch.core.set_state(state["core"])
        self._batch.seeded = state["seeded"]
        self._np_random, self._np_random_seed = state["np_random"], state["np_random_seed"]


def _vector_class(spec: EnvSpec) -> type[NativeVectorEnv]:
    return type(
        f"{spec.stem}VectorEnv",
        (NativeVectorEnv,),
        {
            "__module__": __name__,
            "__doc__": f"N ``{spec.stem}`` envs in one Rust batch (see :class:`auv_gym.envs.{spec.stem}Env`).",
            "_batch_class": getattr(_core, f"{spec.core}Batch"),
        },
    )


# One class per registered env, by name (``AUVDepthVectorEnv``, ...), for the
# registry's vector entry points and for pickling.
_CLASSES = {stem: _vector_class(spec) for stem, spec in stems().items()}
VECTOR_ENVS = {env_id: _CLASSES[spec.stem] for env_id, spec in SPECS.items()}
globals().update({cls.__name__: cls for cls in _CLASSES.values()})
