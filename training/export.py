"""Export a trained run's actor for deployment without Python.

    python -m training.export RUN_DIR --out DIR [--final] [--no-onnx]

Writes into ``DIR``:

- ``policy.safetensors``: the actor's layers (``layers.<i>.weight`` [out, in] and
  ``layers.<i>.bias`` [out], float32 as trained) and the VecNormalize observation
  statistics (``obs_norm.mean``, ``obs_norm.var``, float64 as SB3 keeps them);
- ``policy.json``: the manifest (format below) that the Rust core reads
  (``auv_core::policy::MlpPolicy::load``);
- ``policy.onnx``: the same computation as one ONNX graph, observation normalization
  and action clipping or squashing included (input ``obs`` float32 [batch, obs_dim],
  output ``action`` float32 [batch, action_dim]).

Together they reproduce ``model.predict(normalize(obs), deterministic=True)``:

1. ``x = clip((obs - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)`` (VecNormalize,
   skipped where the run has no statistics);
2. the actor MLP: ``x = act_i(W_i x + b_i)``; the last layer's activation is ``identity``;
3. the action post-processing: an optional clamp of the mean to +-``mean_clamp``
   (SAC/TQC with gSDE), then ``squash = "tanh"`` and ``bounds = "unscale"``
   (SAC, TQC: ``low + (tanh(mu) + 1) (high - low) / 2``, which is ``tanh(mu)`` on our
   [-1, 1] boxes) or ``squash = "none"`` and ``bounds = "clip"`` (PPO: the Gaussian mean
   clipped to the action space).

The manifest also carries what the policy was trained on: the env id, the ``make``
keywords, the resolved configuration (so the Rust core builds the same env without
the Python registry), the residual mode and scales (for information), and the
source run with the library versions.

ONNX follows SB3's export recipe (an ``nn.Module`` around the actor's deterministic
forward pass, exported with ``torch.onnx.export``) with the pre- and post-processing
that the recipe leaves out put inside the graph. Exporter options are pinned in
``ONNX_OPTIONS``: opset 17, the TorchScript exporter (``dynamo=False``: it needs no
onnxscript and gives a plain, stable graph), constant folding, a dynamic batch axis.
Normalization runs in float64 inside the graph, as SB3 does it in NumPy.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from training import atomic

FORMAT = "auv-gym-policy"
FORMAT_VERSION = 1
MANIFEST = "policy.json"
WEIGHTS = "policy.safetensors"
ONNX = "policy.onnx"

ONNX_OPSET = 17
ONNX_OPTIONS: dict[str, Any] = {
    "opset_version": ONNX_OPSET,
    "dynamo": False,
    "do_constant_folding": True,
    "input_names": ["obs"],
    "output_names": ["action"],
    "dynamic_axes": {"obs": {0: "batch"}, "action": {0: "batch"}},
}
"""The pinned ``torch.onnx.export`` keywords."""

ACTIVATIONS = ("tanh", "relu", "identity")
"""The activations the Rust MLP evaluates."""


def actor_layers(model: Any, algo: str) -> tuple[list[tuple[Any, str]], dict[str, Any]]:
    """The actor of an SB3 model as (torch Linear, activation after it) pairs, and its
    action post-processing (``mean_clamp``, ``squash``, ``bounds``)."""
    import torch.nn as nn
    from stable_baselines3.common.torch_layers import FlattenExtractor

    policy = model.policy
    if algo == "ppo":
        extractor = policy.pi_features_extractor
        hidden = policy.mlp_extractor.policy_net
        head: Any = policy.action_net
        squash = bool(policy.squash_output)
    elif algo in ("sac", "tqc"):
        actor = policy.actor
        extractor = actor.features_extractor
        hidden = actor.latent_pi
        head = actor.mu
        squash = True
    else:
        why = " (a recurrent policy: the Rust runner has no LSTM yet)" if algo == "recurrentppo" else ""
        raise ValueError(f"cannot export algorithm {algo!r}{why}: choose one of ppo, sac, tqc")
    if not isinstance(extractor, FlattenExtractor):
        name = type(extractor).__name__
        raise ValueError(f"cannot export features extractor {name}: only MlpPolicy's FlattenExtractor")
    mean_clamp = None
    if isinstance(head, nn.Sequential):  # gSDE: Linear then Hardtanh(-clip_mean, clip_mean)
        modules = list(head)
        clamp = modules[1] if len(modules) == 2 else None
        symmetric = isinstance(clamp, nn.Hardtanh) and clamp.min_val == -clamp.max_val
        if not symmetric:
            raise ValueError(f"cannot export action head {head}")
        head, mean_clamp = modules[0], float(modules[1].max_val)
    layers: list[tuple[Any, str]] = []
    for module in hidden:
        if isinstance(module, nn.Linear):
            layers.append((module, "identity"))
        elif isinstance(module, (nn.Tanh, nn.ReLU)) and layers and layers[-1][1] == "identity":
            layers[-1] = (layers[-1][0], "tanh" if isinstance(module, nn.Tanh) else "relu")
        else:
            raise ValueError(f"cannot export layer {module!r} of the actor: Linear with Tanh or ReLU only")
    if not isinstance(head, nn.Linear):
        raise ValueError(f"cannot export action head {head!r}")
    layers.append((head, "identity"))
    post = {"mean_clamp": mean_clamp, "squash": "tanh" if squash else "none",
            "bounds": "unscale" if squash else "clip"}
    return layers, post


def load_normalizer(stats: Path | None, env_id: str, env_kwargs: dict[str, Any]) -> Any:
    """The run's VecNormalize (evaluation mode), or None."""
    if stats is None:
        return None
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = DummyVecEnv([lambda: gym.make(env_id, **env_kwargs)])
    normalizer = VecNormalize.load(str(stats), venv)
    normalizer.training = False
    normalizer.norm_reward = False
    return normalizer


def export(run_dir: Path, out: Path, best: bool = True, onnx: bool = True) -> Path:
    """Exports ``run_dir``'s model (validation-best unless ``best=False``) into ``out``."""
    import gymnasium as gym
    import stable_baselines3
    import torch
    from safetensors.numpy import save_file

    import auv_gym
    from training.agents.algorithms import load_model, model_files, run_algo

    run_dir = Path(run_dir)
    out = Path(out)
    model, run, stats = load_model(run_dir, best)
    algo = run_algo(run)
    env_id = run["env_id"]
    env_kwargs = auv_gym.migrate_config(env_id, run["env_kwargs"])  # a run recorded before a key was renamed
    env = gym.make(env_id, **env_kwargs)
    config = env.unwrapped.config
    scenario = env.spec.kwargs["scenario"]  # the registered default unless the run named one
    obs_dim, action_dim = env.observation_space.shape[0], env.action_space.shape[0]
    has_base = config.get("base_controller", "none") != "none"
    env.close()
    if model.observation_space.shape != (obs_dim,) or model.action_space.shape != (action_dim,):
        raise ValueError(f"{run_dir}: the model's spaces do not match {env_id} with {env_kwargs}")
    normalizer = load_normalizer(stats, env_id, env_kwargs)

    layers, post = actor_layers(model, algo)
    tensors: dict[str, np.ndarray] = {}
    manifest_layers = []
    for i, (linear, activation) in enumerate(layers):
        w = linear.weight.detach().cpu().numpy().astype(np.float32)
        b = linear.bias.detach().cpu().numpy().astype(np.float32)
        tensors[f"layers.{i}.weight"], tensors[f"layers.{i}.bias"] = w, b
        manifest_layers.append({
            "weight": f"layers.{i}.weight", "bias": f"layers.{i}.bias",
            "in_features": int(w.shape[1]), "out_features": int(w.shape[0]), "activation": activation,
        })
    normalize = normalizer is not None and bool(normalizer.norm_obs)
    observation: dict[str, Any] = {"dim": int(obs_dim), "normalize": normalize}
    if observation["normalize"]:
        tensors["obs_norm.mean"] = np.asarray(normalizer.obs_rms.mean, np.float64)
        tensors["obs_norm.var"] = np.asarray(normalizer.obs_rms.var, np.float64)
        observation.update(mean="obs_norm.mean", var="obs_norm.var", epsilon=float(normalizer.epsilon),
                           clip=float(normalizer.clip_obs))
    low = np.asarray(model.action_space.low, np.float32)
    high = np.asarray(model.action_space.high, np.float32)
    model_file, _ = model_files(run_dir, best)
    manifest = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "weights": WEIGHTS,
        "algo": algo,
        "env": {
            "env_id": env_id,
            "scenario": scenario,
            "env_kwargs": env_kwargs,
            "config": config,
            "observation_dim": int(obs_dim),
            "action_dim": int(action_dim),
            "base_controller": config.get("base_controller"),
            "action_mode": config.get("action_mode") if has_base else None,
            "residual": config.get("residual"),
        },
        "observation": observation,
        "layers": manifest_layers,
        "action": {
            "dim": int(action_dim),
            **post,
            "low": [float(v) for v in low],
            "high": [float(v) for v in high],
        },
        "source": {
            "run_dir": str(run_dir),
            "model": str(model_file.relative_to(run_dir)),
            "statistics": str(stats.relative_to(run_dir)) if stats is not None else None,
            "versions": {
                "auv_gym": auv_gym.__version__,
                "stable_baselines3": stable_baselines3.__version__,
                "torch": torch.__version__,
            },
        },
    }
    out.mkdir(parents=True, exist_ok=True)
    # The weights first and the manifest that names them last, each crash-safe: a kill
    # leaves the previous export or the new one.
    with atomic.atomic_path(out / WEIGHTS) as tmp:
        save_file(tensors, str(tmp), metadata={"format": FORMAT})
    if onnx:
        with atomic.atomic_path(out / ONNX) as tmp:
            export_onnx(layers, post, tensors, observation, low, high, tmp)
    atomic.write_text(out / MANIFEST, json.dumps(manifest, indent=2) + "\n")
    return out


def export_onnx(layers: list[tuple[Any, str]], post: dict[str, Any], tensors: dict[str, np.ndarray],
                observation: dict[str, Any], low: np.ndarray, high: np.ndarray, path: Path) -> Path:
    """Writes the actor with its normalization and post-processing as one ONNX graph."""
    import copy

    import torch
    import torch.nn as nn

    class Deployed(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            modules: list[nn.Module] = []
            for linear, activation in layers:
                modules.append(copy.deepcopy(linear).float())
                if activation == "tanh":
                    modules.append(nn.Tanh())
                elif activation == "relu":
                    modules.append(nn.ReLU())
            self.net = nn.Sequential(*modules)
            self.normalize = bool(observation["normalize"])
            if self.normalize:
                mean = torch.as_tensor(tensors["obs_norm.mean"], dtype=torch.float64)
                var = torch.as_tensor(tensors["obs_norm.var"], dtype=torch.float64)
                self.register_buffer("mean", mean)
                self.register_buffer("std", torch.sqrt(var + observation["epsilon"]))
                self.clip = float(observation["clip"])
            self.register_buffer("low", torch.as_tensor(low, dtype=torch.float32))
            self.register_buffer("high", torch.as_tensor(high, dtype=torch.float32))

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            x = obs
            if self.normalize:
                x = torch.clamp((obs.double() - self.mean) / self.std, -self.clip, self.clip).float()
            a = self.net(x)
            if post["mean_clamp"] is not None:
                a = torch.clamp(a, -post["mean_clamp"], post["mean_clamp"])
            if post["squash"] == "tanh":
                a = torch.tanh(a)
            if post["bounds"] == "unscale":
                return self.low + 0.5 * (a + 1.0) * (self.high - self.low)
            return torch.minimum(torch.maximum(a, self.low), self.high)

    module = Deployed().eval()
    dummy = torch.zeros((1, int(observation["dim"])), dtype=torch.float32)
    with torch.no_grad(), warnings.catch_warnings():
        # dynamo=False is chosen (see ONNX_OPTIONS); torch >= 2.9 warns that it is the legacy path
        # and its internals raise DeprecationWarnings of their own.
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.onnx.export(module, (dummy,), str(path), **ONNX_OPTIONS)
    return path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.export", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run_dir", type=Path, help="a training run folder (run.json, model.zip, best/)")
    p.add_argument("--out", type=Path, required=True, help="the export folder to write")
    p.add_argument("--final", action="store_true",
                   help="export the final model instead of the validation-best one")
    p.add_argument("--no-onnx", action="store_true", help="skip the ONNX file (no torch.onnx needed)")
    args = p.parse_args(argv)
    out = export(args.run_dir, args.out, best=not args.final, onnx=not args.no_onnx)
    print(f"exported: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
