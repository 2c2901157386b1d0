"""Exported policies: ``training.export`` files, the Rust MLP (``_core.Policy``) and the
ONNX graph against SB3's ``predict(deterministic=True)`` for PPO, SAC and TQC, and a
whole closed-loop episode in Rust against Python driving SB3.

The SAC and TQC runs are made here (a fresh model with VecNormalize statistics and a
``run.json`` like ``training.train``'s), with the output layer scaled up so that many
actions land past the action bounds (PPO: clipped) or deep in the squash (SAC, TQC).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")  # the train extra
pytest.importorskip("safetensors")  # the export extra

import gymnasium as gym  # noqa: E402

import auv_gym  # noqa: E402
from auv_gym import _core  # noqa: E402
from auv_gym.errors import ConfigError  # noqa: E402
from auv_gym.suite import load_suite  # noqa: E402

ACTION_TOL = 1e-5
"""Actions: Rust and ONNX against SB3, absolute."""
DEPTH_TOL = 1e-6
"""Closed loop: depth of the Rust episode against the Python one [m]."""

ENV_ID = "AUVDepth-v1"
ENV_KWARGS = {"base_controller": "ct-aftc-dzc", "action_mode": "force"}
PRETRAINED = Path(__file__).resolve().parents[1] / "training" / "pretrained" / "residual-s0"


def make_run(folder: Path, algo: str, saturate: bool, normalize: bool = True) -> Path:
    """A run folder of an untrained ``algo`` agent on the residual AUVDepth-v1 env, with
    nontrivial VecNormalize statistics (some variances small, so typical observations
    normalize past the clip) and random output biases; with ``saturate`` its output
    weights are scaled up so that many actions land past the bounds or deep in the squash."""
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from training.agents.algorithms import algo_class

    venv = VecNormalize(DummyVecEnv([lambda: gym.make(ENV_ID, **ENV_KWARGS)]), gamma=0.99)
    rng = np.random.default_rng({"ppo": 1, "sac": 2, "tqc": 3}[algo])
    dim = venv.observation_space.shape[0]
    venv.obs_rms.mean = rng.normal(0.0, 0.5, dim)
    venv.obs_rms.var = rng.uniform(0.01, 2.0, dim)
    venv.obs_rms.var[::4] = 1e-3  # |z| > 10 for most observations on these channels
    kwargs = {} if algo == "ppo" else {"buffer_size": 1000, "learning_starts": 0}
    model = algo_class(algo)("MlpPolicy", venv, policy_kwargs={"net_arch": [64, 64]}, seed=0, device="cpu",
                             **kwargs)
    head = model.policy.action_net if algo == "ppo" else model.policy.actor.mu
    with torch.no_grad():
        if saturate and algo == "ppo":
            head.weight.normal_(0.0, 1.0)  # SB3 initializes it with gain 0.01
        elif saturate:
            head.weight.mul_(10.0)
        head.bias.uniform_(-0.5, 0.5) if saturate else head.bias.uniform_(-0.1, 0.1)
    folder.mkdir(parents=True)
    model.save(str(folder / "model.zip"))
    if normalize:
        venv.save(str(folder / "vecnormalize.pkl"))
    run = {"env_id": ENV_ID, "base": "ct-aftc-dzc", "residual_mode": "force", "seed": 0,
           "env_kwargs": ENV_KWARGS, "hyperparams": {"policy": "MlpPolicy", "normalize": normalize},
           "algo": algo}
    (folder / "run.json").write_text(json.dumps(run, indent=2))
    venv.close()
    return folder


class Reference:
    """SB3 on a run folder: ``predict(normalize(obs), deterministic=True)``."""

    def __init__(self, run_dir: Path) -> None:
        from training.agents.algorithms import load_model
        from training.export import load_normalizer

        self.model, self.run, stats = load_model(run_dir)
        # The shipped run recorded the former residual_mode: read back as training does.
        self.env_kwargs = auv_gym.migrate_config(self.run["env_id"], self.run["env_kwargs"])
        self.normalizer = load_normalizer(stats, self.run["env_id"], self.env_kwargs)

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(obs)
        return self.model.predict(obs, deterministic=True)[0]


def python_episode(ref: Reference, case, env_id: str) -> tuple[np.ndarray, np.ndarray]:
    """One episode of the case with Python stepping the env and SB3 choosing: (observations seen, depths)."""
    env = case.make_env(env_id, **ref.env_kwargs)
    obs, _ = env.reset(seed=case.seed)
    seen, depths = [obs], []
    while True:
        obs, _, terminated, truncated, info = env.step(ref.act(obs))
        depths.append(info["depth"])
        if terminated or truncated:
            break
        seen.append(obs)
    env.close()
    return np.array(seen), np.array(depths)


def probe_observations(rollout_obs: np.ndarray, dim: int, seed: int) -> np.ndarray:
    """About 1000 observations: a closed-loop rollout's, uniform ones inside the env's
    box, and large ones far beyond the normalization clip."""
    rng = np.random.default_rng(seed)
    inside = rng.uniform(-5.0, 5.0, (700 - len(rollout_obs), dim))
    beyond = rng.normal(0.0, 1.0, (300, dim)) * rng.choice([30.0, 300.0], (300, dim))
    return np.concatenate([rollout_obs, inside, beyond]).astype(np.float32)


ALGOS = ["ppo", "sac", "tqc", "pretrained"]


class Workspace:
    """Run folders, exports and Python episodes, made on first use (TQC only with sb3-contrib).
    ``name`` is an algorithm, ``<algo>-mild`` (outputs mostly inside the bounds, for whole
    closed-loop episodes) or ``pretrained`` (the shipped PPO residual-s0)."""

    def __init__(self, base: Path) -> None:
        self.base = base
        self._runs: dict[str, Path] = {}
        self._exports: dict[str, Path] = {}
        self._episodes: dict[str, tuple] = {}

    def run(self, name: str) -> Path:
        if name.startswith("tqc"):
            pytest.importorskip("sb3_contrib")
        if name not in self._runs:
            algo = name.removesuffix("-mild")
            self._runs[name] = PRETRAINED if name == "pretrained" else make_run(
                self.base / "runs" / name, algo, saturate=not name.endswith("-mild"))
        return self._runs[name]

    def export(self, name: str) -> Path:
        from training.export import export

        if name not in self._exports:
            self._exports[name] = export(self.run(name), self.base / "exports" / name)
        return self._exports[name]

    def episode(self, name: str) -> tuple:
        """(reference, case, env id, observations, depths) of one Python episode."""
        if name not in self._episodes:
            ref = Reference(self.run(name))
            env_id = ref.run["env_id"]
            suite = load_suite("depth-test-v2" if env_id == "AUVDepth-v1" else "depth-test-v1")
            case = suite.cases[-1]  # depth-test-v1's last case is Paper A's
            self._episodes[name] = (ref, case, env_id, *python_episode(ref, case, env_id))
        return self._episodes[name]


@pytest.fixture(scope="module")
def ws(tmp_path_factory) -> Workspace:
    return Workspace(tmp_path_factory.mktemp("export"))


@pytest.mark.parametrize("name", ALGOS)
def test_export_writes_a_manifest_that_names_everything(name, ws):
    export = ws.export(name)
    manifest = json.loads((export / "policy.json").read_text())
    run = json.loads((ws.run(name) / "run.json").read_text())
    assert manifest["format"] == "auv-gym-policy" and manifest["algo"] == run.get("algo", "ppo")
    # The shipped run recorded the former residual_mode: the export names the current keys.
    env_kwargs = auv_gym.migrate_config(run["env_id"], run["env_kwargs"])
    assert manifest["env"]["env_id"] == run["env_id"] and manifest["env"]["env_kwargs"] == env_kwargs
    assert manifest["env"]["base_controller"] == "ct-aftc-dzc" and manifest["env"]["action_mode"] == "force"
    assert [layer["activation"] for layer in manifest["layers"]] == (
        ["tanh", "tanh", "identity"] if manifest["algo"] == "ppo" else ["relu", "relu", "identity"])
    assert [layer["out_features"] for layer in manifest["layers"]] == [64, 64, 3]
    obs = manifest["observation"]
    assert obs["normalize"] and obs["clip"] == 10.0 and obs["epsilon"] == 1e-8
    expected = ("none", "clip") if manifest["algo"] == "ppo" else ("tanh", "unscale")
    assert (manifest["action"]["squash"], manifest["action"]["bounds"]) == expected
    assert manifest["action"]["low"] == [-1.0] * 3 and manifest["action"]["high"] == [1.0] * 3
    assert (export / "policy.onnx").stat().st_size > 0
    assert manifest["source"]["model"] == ("best/best_model.zip" if name == "pretrained" else "model.zip")


@pytest.mark.parametrize("name", ALGOS)
def test_rust_and_onnx_actions_match_sb3_predict(name, ws):
    ort = pytest.importorskip("onnxruntime")
    ref, _, _, rollout_obs, _ = ws.episode(name)
    export = ws.export(name)
    obs = probe_observations(rollout_obs, rollout_obs.shape[1], seed=7)
    assert len(obs) == 1000
    expected = ref.act(obs)
    rust = _core.Policy(str(export)).act(obs)
    session = ort.InferenceSession(str(export / "policy.onnx"), providers=["CPUExecutionProvider"])
    onnx = session.run(["action"], {"obs": obs})[0]
    assert rust.dtype == np.float32 and rust.shape == expected.shape == onnx.shape
    # The probes reach the normalization clip and the action bounds (PPO clips, the others squash to +-1).
    assert (np.abs(ref.normalizer.normalize_obs(obs)) == ref.normalizer.clip_obs).mean() > 0.1
    if name != "pretrained":
        assert (np.abs(expected) >= 0.999).mean() > 0.2
    errors = {"rust-sb3": np.abs(rust - expected).max(), "onnx-sb3": np.abs(onnx - expected).max(),
              "onnx-rust": np.abs(onnx - rust).max()}
    print(f"{name}: max |action error| {errors}")
    assert max(errors.values()) <= ACTION_TOL, errors
    # One observation at a time gives the batch's rows.
    np.testing.assert_array_equal(_core.Policy(str(export)).act(obs[3]), rust[3])


FIXTURES = Path(__file__).resolve().parents[1] / "rust" / "auv-core" / "tests" / "fixtures"


@pytest.mark.parametrize("name", ["ppo-residual-s0", "sac-saturating"])
def test_the_shipped_fixtures_onnx_graphs_match_sb3_and_the_rust_mlp(name):
    """The fixtures of scripts/make_policy_fixtures.py (the Rust test
    policy_fixtures.rs holds MlpPolicy to the same SB3 actions): their ONNX graphs run
    by onnxruntime give SB3's actions, and so does the Rust MLP through the binding."""
    ort = pytest.importorskip("onnxruntime")
    from safetensors.numpy import load_file

    directory = FIXTURES / name
    expected = load_file(str(directory / "expected.safetensors"))
    obs, sb3 = expected["obs"], expected["action"]
    assert obs.dtype == sb3.dtype == np.float32 and obs.shape[0] == sb3.shape[0] == 128
    session = ort.InferenceSession(str(directory / "policy.onnx"), providers=["CPUExecutionProvider"])
    onnx = session.run(["action"], {"obs": obs})[0]
    rust = _core.Policy(str(directory)).act(obs)
    errors = {"onnx-sb3": np.abs(onnx - sb3).max(), "rust-sb3": np.abs(rust - sb3).max(),
              "onnx-rust": np.abs(onnx - rust).max()}
    print(f"{name}: max |action error| {errors}")
    assert onnx.shape == rust.shape == sb3.shape and max(errors.values()) <= ACTION_TOL, errors
    if name == "sac-saturating":  # the fixture does exercise the squash
        assert (np.abs(sb3) >= 0.999).mean() > 0.5


@pytest.mark.parametrize("name", ["ppo-mild", "sac-mild", "tqc-mild", "pretrained"])
def test_a_rust_episode_retraces_python_driving_sb3(name, ws):
    from training.evaluation.policies import ExportPolicy

    _, case, _, python_obs, python_depth = ws.episode(name)
    episode = ExportPolicy(name, ws.export(name)).rollout(case)
    depth = episode["info"]["depth"]
    assert depth.shape == python_depth.shape, (depth.shape, python_depth.shape)
    error = np.abs(depth - python_depth).max()
    print(f"{name}: {len(depth)} steps, max |depth error| {error:.3g} m")
    assert error <= DEPTH_TOL
    assert len(depth) == 400 and not episode["terminated"]  # a whole 20 s episode
    np.testing.assert_allclose(episode["obs"][: len(python_obs)], python_obs, atol=1e-5)


def test_a_run_without_statistics_exports_without_normalization(tmp_path):
    pytest.importorskip("onnxruntime")
    import onnxruntime as ort

    from training.export import export

    run = make_run(tmp_path / "raw", "ppo", saturate=True, normalize=False)
    out = export(run, tmp_path / "raw-export")
    assert json.loads((out / "policy.json").read_text())["observation"] == {"dim": 15, "normalize": False}
    ref = Reference(run)
    assert ref.normalizer is None
    obs = np.random.default_rng(3).normal(0.0, 3.0, (200, 15)).astype(np.float32)
    expected = ref.act(obs)
    session = ort.InferenceSession(str(out / "policy.onnx"), providers=["CPUExecutionProvider"])
    onnx = session.run(None, {"obs": obs})[0]
    assert np.abs(_core.Policy(str(out)).act(obs) - expected).max() <= ACTION_TOL
    assert np.abs(onnx - expected).max() <= ACTION_TOL


def test_the_comparison_evaluates_an_export(ws):
    from auv_gym.suite import Suite
    from training.evaluation.compare import evaluate

    suite = load_suite("depth-test-v2")
    suite = Suite(suite.name, suite.version, suite.env_id, suite.cases[:1], suite.description, suite.raw)
    results = evaluate(suite, [f"exported=export:{ws.export('ppo')}"])
    assert not results["exported"]["classical"] and np.isfinite(results["exported"]["per_case"]["iae"]).all()


def test_the_command_line_writes_the_three_files(ws, tmp_path):
    from training.export import main

    assert main([str(ws.run("ppo")), "--out", str(tmp_path / "cli")]) == 0
    names = {p.name for p in (tmp_path / "cli").iterdir()}
    assert names == {"policy.json", "policy.safetensors", "policy.onnx"}


def test_unsupported_actors_are_refused_by_name(tmp_path):
    import torch.nn as nn
    from stable_baselines3 import PPO

    from training.export import actor_layers

    env = gym.make("AUVPitch-v0")
    model = PPO("MlpPolicy", env, policy_kwargs={"net_arch": [8], "activation_fn": nn.ELU}, device="cpu")
    with pytest.raises(ValueError, match="ELU"):
        actor_layers(model, "ppo")
    with pytest.raises(ValueError, match="a2c"):
        actor_layers(model, "a2c")


def test_loading_errors_are_config_errors_naming_the_file_and_field(ws, tmp_path):
    import shutil

    with pytest.raises(ConfigError, match="nowhere.*cannot read the manifest"):
        _core.Policy(str(tmp_path / "nowhere"))
    with pytest.raises(ConfigError, match="policy.json.*cannot read the manifest"):
        _core.Policy(str(tmp_path))
    bad = tmp_path / "bad"
    shutil.copytree(ws.export("ppo"), bad)
    manifest = json.loads((bad / "policy.json").read_text())
    manifest["layers"][1]["weight"] = "layers.9.weight"
    (bad / "policy.json").write_text(json.dumps(manifest))
    with pytest.raises(ConfigError, match="policy.safetensors") as err:
        _core.Policy(str(bad))
    assert err.value.field == "layers[1].weight" and "layers.9.weight" in str(err.value)
    manifest["layers"][1]["weight"] = "layers.1.weight"
    manifest["layers"][0]["out_features"] = 32
    (bad / "policy.json").write_text(json.dumps(manifest))
    with pytest.raises(ConfigError) as err:
        _core.Policy(str(bad))
    assert err.value.field == "layers[0].weight" and "[64, 15]" in str(err.value)

    policy = _core.Policy(str(ws.export("ppo")))
    with pytest.raises(ConfigError) as err:
        policy.act(np.zeros(12, np.float32))
    assert err.value.field == "obs"
    case = load_suite("depth-test-v2").cases[0]
    with pytest.raises(ConfigError) as err:  # without the base controller the observation has 12 entries
        policy.rollout(case.scenario, json.dumps({"base_controller": "none"}), 0)
    assert err.value.field == "observation.dim"
