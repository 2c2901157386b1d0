"""The policies the evaluation runs on suite cases, and the ``--policy`` specs naming them.

- :class:`ClassicalPolicy`: a Paper A or B controller alone, i.e. the residual env with
  a zero residual, so the controller runs at 1 kHz inside Rust;
- :class:`LearnedPolicy`: a trained run folder (PPO, SAC, TQC or RecurrentPPO: its
  model, its VecNormalize statistics and the env keywords it was trained with, an
  observation history included);
- :class:`ModelPolicy`: a model being trained (a tuning trial's, the model selection's);
- :class:`ExportPolicy`: an export (``python -m training.export``) evaluated by the Rust
  core: its actions come from ``auv_gym._core.Policy`` (the hand-written MLP of
  ``auv_core::policy``), so neither SB3 nor torch is needed, and ``rollout`` runs a
  whole suite case inside Rust, policy and physics in one loop.

A spec is ``"ct"`` (a classical controller) or ``"label=dir1,dir2"`` (one policy per
run folder, or per ``export:DIR``: the seeds of one learned policy).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from auv_gym import migrate_config
from auv_gym._config import merge_config, to_json
from auv_gym._seeding import master_seed_of
from auv_gym.registry import env_of_controller


@dataclass
class Policy:
    """Something that picks actions for a case env."""

    label: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    classical: bool = False
    oracle: bool = False
    """Knows the true plant: shown for headroom, never a baseline."""

    def bind(self, action_space: Any) -> None:
        """Called with the case env's action space before each episode."""

    def start(self) -> None:
        """Called at the start of every episode."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class ClassicalPolicy(Policy):
    """Paper A or B controller ``name``: the residual env with a zero residual."""

    def __init__(self, name: str, label: str | None = None, **overrides: Any) -> None:
        owner = env_of_controller(name)
        if owner is None:
            raise ValueError(f"unknown classical controller {name!r}")
        super().__init__(label=label or name, env_kwargs={**overrides, "base_controller": name}, classical=True,
                         oracle=owner.is_oracle(name))
        self.dim = next(iter(owner.residual_variants.values())).length

    def bind(self, action_space: Any) -> None:
        # A controller of several vehicles (the PID) learns its action length from the case env.
        self.dim = action_space.shape[0]

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros(self.dim, dtype=np.float32)


class LearnedPolicy(Policy):
    """A trained run folder (PPO, SAC, TQC or RecurrentPPO: ``run.json`` says which);
    ``best=True`` uses the validation-selected model. A recurrent policy's state starts
    afresh with every episode."""

    def __init__(self, label: str, run_dir: Path, best: bool = True) -> None:
        from training.agents.algorithms import DeterministicActor, load_model

        run_dir = Path(run_dir)
        self.model, run, stats = load_model(run_dir, best)
        self.actor = DeterministicActor(self.model)
        # A run recorded before a key was renamed (residual_mode) makes its env under the new name.
        super().__init__(label=label, env_kwargs=migrate_config(run["env_id"], run["env_kwargs"]))
        self.run_dir = run_dir
        self.normalizer = None
        if stats is not None:
            from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

            # VecNormalize.load checks the statistics against the env's spaces.
            spaces_env = DummyVecEnv([lambda: gym.make(run["env_id"], **self.env_kwargs)])
            self.normalizer = VecNormalize.load(str(stats), spaces_env)
            self.normalizer.training = False
            self.normalizer.norm_reward = False

    def start(self) -> None:
        self.actor.reset()

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(obs)
        return self.actor(obs)


class ModelPolicy(Policy):
    """A model being trained, acting deterministically on normalized observations."""

    def __init__(self, model: Any, env_kwargs: dict[str, Any]) -> None:
        from training.agents.algorithms import DeterministicActor

        super().__init__(label="trial", env_kwargs=env_kwargs)
        self.model = model
        self.actor = DeterministicActor(model)
        venv = model.get_env()
        self.normalize = getattr(venv, "normalize_obs", None)

    def start(self) -> None:
        self.actor.reset()

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.normalize is not None:
            obs = self.normalize(obs)
        return self.actor(obs)


EXPORT_PREFIX = "export:"
"""A ``--policy`` run entry of this form names an export folder instead of a run folder."""


def is_export_spec(entry: str) -> bool:
    """Whether a ``--policy`` run entry names an export (``export:DIR``)."""
    return entry.startswith(EXPORT_PREFIX)


class ExportPolicy(Policy):
    """The export in ``export_dir`` (its ``policy.json`` and ``policy.safetensors``)."""

    def __init__(self, label: str, export_dir: Path | str) -> None:
        from auv_gym import _core

        native = _core.Policy(str(export_dir))
        manifest = json.loads(native.manifest_json())
        # An export from before a key was renamed (residual_mode) makes its env under the new name.
        env_kwargs = migrate_config(manifest["env"]["env_id"], manifest["env"]["env_kwargs"])
        super().__init__(label=label, env_kwargs=env_kwargs)
        self.native = native
        self.manifest: dict[str, Any] = manifest
        self.env_id: str = manifest["env"]["env_id"]
        self.export_dir = Path(export_dir)

    @classmethod
    def from_spec(cls, label: str, entry: str) -> ExportPolicy:
        """From a ``--policy`` run entry ``export:DIR``."""
        return cls(label, Path(entry[len(EXPORT_PREFIX):]))

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic action of one observation, or of a batch (n, obs_dim), float32."""
        return self.native.act(np.ascontiguousarray(obs, dtype=np.float32))

    def rollout(self, case: Any, **env_kwargs: Any) -> dict[str, Any]:
        """The episode of ``case.make_env(env_id, **self.env_kwargs, **env_kwargs)``
        reset with the case's seed, run entirely in Rust: a dict with ``obs``,
        ``action``, ``reward``, ``terminated``, ``truncated`` and ``info`` (arrays with a
        leading step axis, the keys of the Python env's info)."""
        config = merge_config(case.config, merge_config(self.env_kwargs, env_kwargs))
        return self.native.rollout(case.scenario, to_json(config), master_seed_of(case.seed))


def parse_policy(spec: str) -> tuple[str, list[str]]:
    """``"ct"`` -> a classical controller; ``"label=dir1,dir2"`` -> learned runs."""
    if "=" not in spec:
        return spec, []
    label, dirs = spec.split("=", 1)
    return label.strip(), [d.strip() for d in dirs.split(",") if d.strip()]


def policies_of(spec: str, best: bool = True) -> list[Policy]:
    """The policies a spec names: one classical controller, or one per run entry
    (``best``: each run's validation-selected model)."""
    label, dirs = parse_policy(spec)
    if not dirs:
        return [ClassicalPolicy(label)]
    return [ExportPolicy.from_spec(label, d) if is_export_spec(d) else LearnedPolicy(label, Path(d), best)
            for d in dirs]
