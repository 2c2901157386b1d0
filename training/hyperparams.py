"""rl-zoo3-style hyperparameters: load ``hyperparams/ppo.yml`` and resolve the entry
for an env id (with the ``-residual`` overrides for residual agents)."""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Any

import yaml

DEFAULT_FILE = Path(__file__).parent / "hyperparams" / "ppo.yml"
TRAINER_KEYS = {"n_envs", "n_timesteps", "policy", "normalize"}


def load(env_id: str, residual: bool, path: Path = DEFAULT_FILE) -> dict[str, Any]:
    """The merged hyperparameters for ``env_id``; ``policy_kwargs`` strings are parsed."""
    table = yaml.safe_load(Path(path).read_text()) or {}
    if env_id not in table:
        raise KeyError(f"{path}: no hyperparameters for {env_id!r}; known: {sorted(table)}")
    params = dict(table[env_id])
    if residual:
        params.update(table.get(f"{env_id}-residual", {}))
    if isinstance(params.get("policy_kwargs"), str):
        params["policy_kwargs"] = _parse_dict_call(params["policy_kwargs"])
    return params


def ppo_kwargs(params: dict[str, Any]) -> dict[str, Any]:
    """The entries that go to ``PPO(...)`` (everything but the trainer's own keys)."""
    return {k: v for k, v in params.items() if k not in TRAINER_KEYS}


def _parse_dict_call(text: str) -> dict[str, Any]:
    """``"dict(net_arch=[64, 64], log_std_init=-2.0)"`` -> a dict, without eval."""
    node = ast.parse(text, mode="eval").body
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args):
        raise ValueError(f"policy_kwargs must look like dict(key=value, ...), got {text!r}")
    return {kw.arg: ast.literal_eval(kw.value) for kw in node.keywords if kw.arg is not None}
