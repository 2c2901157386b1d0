"""rl-zoo3-style hyperparameters: load ``training/hyperparams/{algo}.yml`` and resolve
the entry for an env id (with the ``-residual`` overrides for residual agents)."""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Any

import yaml

# The YAML files are data of the training folder, beside its code packages.
HYPERPARAMS_DIR = Path(__file__).parents[1] / "hyperparams"
DEFAULT_FILE = HYPERPARAMS_DIR / "ppo.yml"
TRAINER_KEYS = {
    "n_envs", "n_timesteps", "policy", "normalize", "warmup_noise", "residual_log_std", "provenance", "env_kwargs",
}
"""Keys the trainer reads itself: ``env_kwargs`` (``gymnasium.make`` keywords, e.g. a
tuned residual range or reward weights, under those given on the command line), ``warmup_noise`` (off-policy residual agents: the
std of the actions around the base during ``learning_starts``), ``residual_log_std``
(their initial log std) and ``provenance`` (where tuned values came from)."""


def default_file(algo: str) -> Path:
    """``training/hyperparams/{algo}.yml``."""
    return HYPERPARAMS_DIR / f"{algo}.yml"


def load(env_id: str, residual: bool, path: Path = DEFAULT_FILE, mode: str | None = None) -> dict[str, Any]:
    """The merged hyperparameters for ``env_id``: the entry, then for residual agents
    ``<id>-residual``, then ``<id>-residual-<mode>`` (what ``training.tune --write``
    stores); ``policy_kwargs`` strings are parsed."""
    table = yaml.safe_load(Path(path).read_text()) or {}
    if env_id not in table:
        raise KeyError(f"{path}: no hyperparameters for {env_id!r}; known: {sorted(table)}")
    params = dict(table[env_id])
    if residual:
        params.update(table.get(f"{env_id}-residual", {}))
        if mode is not None:
            params.update(table.get(f"{env_id}-residual-{mode}", {}))
    if isinstance(params.get("policy_kwargs"), str):
        params["policy_kwargs"] = _parse_dict_call(params["policy_kwargs"])
    return params


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """``["learning_rate=1e-4", "policy_kwargs=dict(net_arch=[32])"]`` -> a dict
    (values read as YAML; ``policy_kwargs`` like the YAML files' strings)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--params takes KEY=VALUE, got {item!r}")
        out[key] = _parse_dict_call(value) if key == "policy_kwargs" else _scalar(value)
    return out


def _scalar(text: str) -> Any:
    """YAML's reading of ``text``, with ``1e-4`` a float (YAML 1.1 reads it as a string)."""
    value = yaml.safe_load(text)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def algo_kwargs(params: dict[str, Any]) -> dict[str, Any]:
    """The entries that go to the algorithm's constructor (everything but the trainer's own keys)."""
    return {k: v for k, v in params.items() if k not in TRAINER_KEYS}


def _parse_dict_call(text: str) -> dict[str, Any]:
    """``"dict(net_arch=[64, 64], log_std_init=-2.0)"`` -> a dict, without eval."""
    node = ast.parse(text, mode="eval").body
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args):
        raise ValueError(f"policy_kwargs must look like dict(key=value, ...), got {text!r}")
    return {kw.arg: ast.literal_eval(kw.value) for kw in node.keywords if kw.arg is not None}

