"""An exported policy (``python -m training.export``) evaluated by the Rust core.

``ExportPolicy`` is a :class:`training.evaluate.Policy`: the comparison runs it like a
trained run folder (``--policy "label=export:DIR"``), but its actions come from
``auv_gym._core.Policy`` (the hand-written MLP of ``auv_core::policy``), so neither
SB3 nor torch is needed. ``rollout`` runs a whole suite case inside Rust, policy and
physics in one loop.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym._config import merge_config, to_json
from auv_gym._seeding import master_seed_of
from training.evaluate import Policy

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
        super().__init__(label=label, env_kwargs=dict(manifest["env"]["env_kwargs"]))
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
