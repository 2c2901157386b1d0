"""Smoke runs of the benchmarks (no timing assertions) and the check that the
benchmark's NumPy and pure-Python references simulate the same physics."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import auv_gym
from auv_gym.bench.reference_numpy import NumpyRemusBatch
from auv_gym.bench.reference_python import PythonDepthEnv

PAPER = auv_gym.default_config("AUVDepth-v0", "paper")


def test_numpy_batch_reference_matches_the_rust_batch():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (20, 3, 3))
    ref = NumpyRemusBatch(PAPER, 3)
    vec = gym.make_vec("AUVDepth-v0", num_envs=3, vectorization_mode="vector_entry_point", scenario="paper",
                       envelope={"max_pitch": 100.0, "max_pitch_rate": 100.0, "max_depth_error": 1e3})
    vec.reset(seed=0)
    for a in actions:
        states = ref.step(a)
        _, _, term, _, info = vec.step(a)
        assert not term.any()
        np.testing.assert_allclose(info["state"], states, rtol=1e-9, atol=1e-12)


def test_python_reference_env_matches_the_rust_env():
    rust = gym.make("AUVDepth-v0", scenario="paper").unwrapped
    py = PythonDepthEnv(PAPER)
    o1, _ = rust.reset(seed=0)
    o2, _ = py.reset(seed=0)
    np.testing.assert_allclose(o1, o2, rtol=1e-6, atol=1e-6)
    rng = np.random.default_rng(1)
    for _ in range(20):
        a = rng.uniform(-0.5, 0.5, 3)
        o1, r1, *_ , i1 = rust.step(a)
        o2, r2, *_ , i2 = py.step(a)
        np.testing.assert_allclose(i1["state"], i2["state"], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(o1, o2, rtol=1e-5, atol=1e-5)
        assert r1 == pytest.approx(r2, abs=1e-9)


def test_benchmark_quick_mode_writes_its_figures(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")  # G6 trains a tiny PPO; CI installs SB3
    from auv_gym.bench.__main__ import main

    assert main(["--quick", "--json", str(tmp_path / "bench.json")]) == 0
    data = json.loads((tmp_path / "bench.json").read_text())
    for key in ("G1", "G2", "G4", "G6"):
        assert np.isfinite(data["medians"][key]) and data["medians"][key] > 0, key
    # G3's numerator is a difference of two timings: its sign is noise at quick sizes.
    assert np.isfinite(data["medians"]["G3"])
    assert any(k.startswith("ns_per_env_substep") for k in data["medians"])
    assert "QUICK" in capsys.readouterr().out


def test_soak_smoke_finds_no_non_finite_values(tmp_path):
    from auv_gym.bench.soak import main

    assert main(["--substeps", "4e5", "--num-envs", "8", "--threads", "1", "--json", str(tmp_path / "s.json")]) == 0
    data = json.loads((tmp_path / "s.json").read_text())
    assert data["total_substeps"] >= 4e5 and all(r["non_finite"] == 0 for r in data["configs"])


def test_benchmark_scaling_quick_mode_plots_both_thread_counts(tmp_path):
    from auv_gym.bench.__main__ import main

    png = tmp_path / "scaling.png"
    assert main(["--quick", "--skip-ppo", "--json", str(tmp_path / "b.json"), "--scaling", str(png)]) == 0
    data = json.loads((tmp_path / "b.json").read_text())
    rows = data["scaling"]
    assert {(r["num_envs"], r["threads"]) for r in rows} == {(8, 1), (8, 2), (32, 1), (32, 2)}
    assert all(np.isfinite(r["ns_per_env_substep"]) and r["ns_per_env_substep"] > 0 for r in rows)
    assert png.stat().st_size > 10_000
    m = data["medians"]
    for key in ("physics", "controller_ratio", "simd_speedup[none]", "rust_native_s_per_step"):
        assert np.isfinite(m[key]) and m[key] > 0, key
    # A difference of two timings: its sign is noise at quick sizes.
    for key in ("controller_update_ns", "controller_ratio_floor"):
        assert np.isfinite(m[key]), key
    assert data["kernel"] == "scalar" or "-lanes8-" in data["kernel"]
