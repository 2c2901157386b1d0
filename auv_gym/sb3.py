"""A stable-baselines3 ``VecEnv`` on the native Rust batch.

SB3 does not accept Gymnasium vector envs, so this adapter speaks SB3's protocol
directly: ``reset()`` returns observations only, ``step_wait()`` returns
``(obs, rewards, dones, infos)`` with ``dones = terminated | truncated``, an env
that finishes is reset at once and its true final observation is in
``infos[i]["terminal_observation"]`` with ``infos[i]["TimeLimit.truncated"]``.
Seeds given to :meth:`seed` apply at the next :meth:`reset`. Every array handed
out is fresh, so SB3 may keep references to it.

Importing this module imports stable-baselines3 (the ``train`` extra).
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("auv_gym.sb3 needs stable-baselines3: pip install 'auv-gym[train]'") from exc

from auv_gym import _core
from auv_gym._actions import as_batch_actions
from auv_gym._config import info_level, rename_keys, to_json
from auv_gym.registry import SPECS, EnvSpec, stems
from auv_gym.vector import NativeBatch, check_num_envs


def info_rows(info: dict[str, Any], num_envs: int) -> list[dict[str, Any]]:
    """Split a dict of per-env arrays into one dict per env.

    The arrays are the Rust batch's buffers, overwritten by its next step, so each
    block is copied once and the rows handed out are views of the copy; scalars
    become Python numbers in one ``tolist()`` per key.
    """
    keys = list(info)
    columns = [list(v.copy()) if v.ndim > 1 else v.tolist() for v in info.values()]
    return [dict(zip(keys, row)) for row in zip(*columns)] if keys else [{} for _ in range(num_envs)]


class _EnvHandle:
    """What ``get_attr``/``set_attr``/``env_method`` see for env i: attributes set on
    it, else those of a prototype single env with the same configuration."""

    def __init__(self, prototype: Any) -> None:
        object.__setattr__(self, "_prototype", prototype)

    def __getattr__(self, name: str) -> Any:
        return getattr(object.__getattribute__(self, "_prototype"), name)


class NativeSB3VecEnv(VecEnv):
    """N native envs of one kind in one Rust batch, for stable-baselines3.

    Args:
        num_envs: number of envs.
        scenario: one of the env's scenarios (``"randomized"``, the default; see its docstring).
        seed: if given, seeds the first reset (env i gets ``seed + i``, as SB3 does).
        threads: worker threads across envs.
        max_episode_steps: extra truncation after this many steps.
        info: ``"full"`` (the default: every field of the single env's info in each
            env's dict) or ``"lean"`` (``termination`` and ``episode_seed``, beside
            SB3's own ``TimeLimit.truncated`` and ``terminal_observation``; what
            ``learn`` and ``VecMonitor`` need, at a fraction of the per-step cost).
            ``training.train`` trains on lean info. See README, "Lean info".
        **config: the same keys as the single env's ``gymnasium.make`` keywords.
    """

    _batch_class: Any = None
    _env_class: Any = None

    def __init__(
        self,
        num_envs: int = 8,
        scenario: str = "randomized",
        seed: int | None = None,
        threads: int = 1,
        max_episode_steps: int | None = None,
        info: str = "full",
        **config: Any,
    ) -> None:
        num_envs = check_num_envs(num_envs)
        config = rename_keys(config, self._batch_class.renamed_keys, warn=True)
        self._init_kwargs = dict(
            num_envs=num_envs, scenario=scenario, seed=seed, threads=threads, max_episode_steps=max_episode_steps,
            info=info, **config
        )
        self.info_level = info_level(info)
        core = self._batch_class(
            scenario, to_json(config), int(num_envs), "same_step", max_episode_steps, int(threads), info=self.info_level
        )
        self._batch = NativeBatch(core, int(num_envs))
        prototype = self._env_class(scenario=scenario, **config)
        self._handles = [_EnvHandle(prototype) for _ in range(int(num_envs))]
        self._actions: np.ndarray | None = None
        super().__init__(int(num_envs), prototype.observation_space, prototype.action_space)
        if seed is not None:
            self.seed(seed)

    # -- the SB3 protocol ------------------------------------------------------------
    def reset(self) -> np.ndarray:
        seeds = self._batch.rust_seeds(list(self._seeds))
        obs, info = self._batch.core.reset(seeds)
        self.reset_infos = info_rows(info, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        # SB3 keeps the observation across the next step, which rewrites the buffer.
        return obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = as_batch_actions(actions, self.num_envs, self.action_space.shape[0])

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        actions, self._actions = self._actions, None
        obs, rewards, terminated, truncated, info = self._batch.core.step(actions)
        final_mask = info.pop("final_mask")
        final_obs = info.pop("final_obs")
        final_info = info.pop("final_info")
        infos = info_rows(info, self.num_envs)
        if final_mask.any():
            finals = info_rows(final_info, self.num_envs)
            for i in np.flatnonzero(final_mask):
                self.reset_infos[i] = infos[i]
                infos[i] = finals[i]
                infos[i]["terminal_observation"] = final_obs[i].copy()
        # As DummyVecEnv does: every info says whether a time limit (not the MDP) ended it.
        for row, limit in zip(infos, (truncated & ~terminated).tolist()):
            row["TimeLimit.truncated"] = limit
        dones = np.logical_or(terminated, truncated)
        return obs.copy(), rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        pass

    # -- attributes -------------------------------------------------------------------
    def _targets(self, indices: None | int | Iterable[int]) -> list[_EnvHandle]:
        if indices is None:
            return self._handles
        if isinstance(indices, int):
            return [self._handles[indices]]
        return [self._handles[i] for i in indices]

    def get_attr(self, attr_name: str, indices: None | int | Iterable[int] = None) -> list[Any]:
        return [getattr(h, attr_name) for h in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: None | int | Iterable[int] = None) -> None:
        for h in self._targets(indices):
            object.__setattr__(h, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: None | int | Iterable[int] = None, **method_kwargs: Any
    ) -> list[Any]:
        return [getattr(h, method_name)(*method_args, **method_kwargs) for h in self._targets(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: None | int | Iterable[int] = None) -> list[bool]:
        return [False for _ in self._targets(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]

    # Pickling carries every env's mid-episode state and the pending seeds.
    def __getstate__(self):
        return {
            "init": self._init_kwargs,
            "core": self._batch.core.get_state(),
            "seeded": self._batch.seeded,
            "seeds": list(self._seeds),
            "reset_infos": self.reset_infos,
        }

    def __setstate__(self, state):
        # A pickle from before a key was renamed holds the former name: it moves silently.
        init = dict(rename_keys(state["init"], self._batch_class.renamed_keys, warn=False), seed=None)
        self.__init__(**init)
        self._batch.core.set_state(state["core"])
        self._batch.seeded = state["seeded"]
        self._seeds = state["seeds"]
        self.reset_infos = state["reset_infos"]


def _sb3_class(spec: EnvSpec) -> type[NativeSB3VecEnv]:
    module, name = spec.entry_point.split(":")
    return type(
        f"{spec.stem}SB3VecEnv",
        (NativeSB3VecEnv,),
        {
            "__module__": __name__,
            "__doc__": f"N ``{spec.stem}`` envs in one Rust batch, for stable-baselines3.",
            "_batch_class": getattr(_core, f"{spec.core}Batch"),
            "_env_class": getattr(importlib.import_module(module), name),
        },
    )


# One class per registered env, by name (``AUVDepthSB3VecEnv``, ...), also for pickling.
_CLASSES = {stem: _sb3_class(spec) for stem, spec in stems().items()}
SB3_VEC_ENVS = {env_id: _CLASSES[spec.stem] for env_id, spec in SPECS.items()}
globals().update({cls.__name__: cls for cls in _CLASSES.values()})


def make_sb3_vec_env(env_id: str, num_envs: int = 8, **kwargs: Any) -> NativeSB3VecEnv:
    """The native SB3 VecEnv of a registered auv-gym env id."""
    try:
        cls = SB3_VEC_ENVS[env_id]
    except KeyError:
        from auv_gym.errors import ConfigError

        raise ConfigError(f"no native SB3 VecEnv for {env_id!r}; known: {sorted(SB3_VEC_ENVS)}", field="env_id") from None
    # Versions of a task share a class; the id picks its default scenario (as make() does).
    return cls(num_envs, **{"scenario": SPECS[env_id].default_scenario, **kwargs})
