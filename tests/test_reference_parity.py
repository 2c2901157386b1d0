"""Parity of the Rust AUVDepth-v0 plant with an independent NumPy reference.

The reference (``reference_remus.py``) is written from EQUATIONS.md A.1-A.3, not
from the Rust source. Open-loop action sequences remove the controller from the
comparison, so any difference is in the plant, the actuator chain or the
disturbance timing.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from auv_gym.envs import AUVDepthEnv


def _load_reference():
    name = "_auv_gym_reference_remus"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, Path(__file__).with_name("reference_remus.py"))
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


ref = _load_reference()

WIDE_ENVELOPE = {"max_depth_error": 1000.0, "max_pitch": 100.0, "max_pitch_rate": 100.0, "max_speed": 100.0}
N_STEPS = 100


def _actions(seed: int) -> np.ndarray:
    """Random actions in [-1, 1], interleaved with in-band, boundary and out-of-range ones."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, size=(N_STEPS, 3))
    special = [
        [0.005, 0.005, 0.005],  # inside every dead band (scale [20, 200, 50])
        [-0.005, -0.005, -0.005],
        [0.0, 0.0, 0.0],
        [0.004, -0.008, 0.015],
        [1.0, -1.0, 1.0],
        [-1.0, 1.0, -1.0],
        [1.7, -3.0, 2.5],  # clipped to [-1, 1]
        [-2.0, 4.0, -1.5],
        [0.3, -0.02, 0.05],
        [-0.3, 0.02, -0.05],
    ]
    for i, row in enumerate(special):
        actions[3 + 9 * i] = row
    return actions


def _rollout(env: AUVDepthEnv, actions: np.ndarray):
    _, info = env.reset(seed=0)
    s0 = np.array(info["state"], dtype=np.float64)
    assert info["time"] == 0.0
    states, taus, dists, times = [], [], [], []
    for a in actions:
        _, _, terminated, truncated, info = env.step(np.asarray(a, dtype=np.float64))
        assert not terminated and not truncated, info["termination"]
        states.append(np.array(info["state"], dtype=np.float64))
        taus.append(np.array(info["tau_applied"], dtype=np.float64))
        dists.append(np.array(info["disturbance"], dtype=np.float64))
        times.append(info["time"])
    return s0, np.array(states), np.array(taus), np.array(dists), np.array(times)


def _assert_branches_visited(taus: np.ndarray) -> None:
    """Every channel sees the dead band (0), and both outer branches."""
    for ch in range(3):
        col = taus[:, ch]
        assert np.any(col == 0.0), f"channel {ch}: no action inside the dead band"
        assert np.any(col > 0.0) and np.any(col < 0.0), f"channel {ch}: an outer branch not visited"


def _compare(env: AUVDepthEnv, actions: np.ndarray) -> dict:
    config = env.config
    s0, states, taus, dists, times = _rollout(env, actions)
    expected = ref.simulate(config, s0, actions)

    np.testing.assert_allclose(taus, expected["tau_applied"], rtol=0, atol=1e-12)
    _assert_branches_visited(expected["tau_applied"])
    np.testing.assert_allclose(times, expected["time"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dists, expected["disturbance"], rtol=1e-9, atol=1e-12)
    for k in range(len(actions)):
        np.testing.assert_allclose(
            states[k], expected["state"][k], rtol=1e-9, atol=1e-12, err_msg=f"state after agent step {k + 1}"
        )
    return {"config": config, "s0": s0, "states": states, "taus": taus}


def test_paper_scenario_matches_reference():
    env = AUVDepthEnv(scenario="paper", envelope=WIDE_ENVELOPE)
    config = env.config
    # The paper plant of A.3: +20 % on every coefficient but mass and inertia, Coriolis on.
    for name, value in config["uncertainty"]["scale"].items():
        assert value == (1.0 if name in ("mass", "iy") else 1.2), name
    assert config["plant"]["coriolis"] is True
    assert config["disturbance"]["kind"] == "sinusoid"
    assert config["saturation"]["enabled"] is False

    out = _compare(env, _actions(seed=12345))
    np.testing.assert_array_equal(out["s0"], [0.0, 2.0, 0.0, 2.0, 0.02, 0.04])
    # The run is not trivial: the vehicle actually moves and pitches.
    assert np.ptp(out["states"][:, 1]) > 0.1 and np.ptp(out["states"][:, 2]) > 0.05


def test_custom_plant_saturation_no_disturbance_matches_reference():
    plant = {"mass": 35.0, "z_qdot": -3.0, "iy": 4.1, "m_uw": 20.0, "coriolis": False}
    scale = {"mass": 1.1, "iy": 0.9, "z_qdot": 1.3, "z_ww": 0.8}
    limit = [5.0, 50.0, 10.0]
    dead_zone = {"b_minus": [-1.0, -6.0, -2.5], "b_plus": [3.0, 5.0, 2.0]}
    env = AUVDepthEnv(
        scenario="paper",
        envelope=WIDE_ENVELOPE,
        plant=plant,
        uncertainty={"scale": scale},
        saturation={"enabled": True, "limit": limit},
        dead_zone=dead_zone,
        disturbance={"kind": "none"},
    )
    config = env.config
    for key, value in plant.items():
        assert config["plant"][key] == value, key
    for key, value in scale.items():
        assert config["uncertainty"]["scale"][key] == value, key
    assert config["saturation"] == {"enabled": True, "limit": limit}
    assert config["dead_zone"]["b_minus"] == dead_zone["b_minus"]
    assert config["dead_zone"]["b_plus"] == dead_zone["b_plus"]

    out = _compare(env, _actions(seed=777))
    # Saturation binds: the largest applied force is limit - b+ (or -limit - b-).
    taus = out["taus"]
    np.testing.assert_allclose(taus.max(axis=0), np.array(limit) - dead_zone["b_plus"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(taus.min(axis=0), -np.array(limit) - dead_zone["b_minus"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(env.step(np.zeros(3))[4]["disturbance"], np.zeros(3))


# --- sanity of the reference itself (no Rust) ---------------------------------


@pytest.fixture
def paper_config():
    import auv_gym

    return auv_gym.default_config("AUVDepth-v0", "paper")


def test_reference_matches_documented_matrices(paper_config):
    """Nominal M and D(v) reproduce the matrices printed in EQUATIONS.md A.1."""
    cfg = dict(paper_config, uncertainty={"scale": dict.fromkeys(ref.COEFFICIENTS, 1.0)})
    plant = ref.Plant.from_config(cfg)
    np.testing.assert_allclose(
        plant.mass_matrix(), [[31.41, 0, 0], [0, 65.98, 1.93], [0, 1.93, 8.38]], rtol=1e-12, atol=1e-12
    )
    v = np.array([1.7, -0.4, 0.3])
    u, w, q = v
    d_matrix = np.array(
        [
            [1.62 * abs(u), 0, 0],
            [0, 131 * abs(w) + 28.6 * u, 0.632 * abs(q) + 5.22 * u],
            [0, -3.18 * abs(w) - 24.0 * u, 188 * abs(q) + 2.00 * u],
        ]
    )
    np.testing.assert_allclose(plant.damping_force(v), d_matrix @ v, rtol=1e-12)
    np.testing.assert_allclose(
        ref.dead_zone([3.0, 1.0, -1.0, -4.0], [-2.5] * 4, [2.0] * 4), [1.0, 0.0, 0.0, -1.5]
    )


def test_reference_energy_decays_without_forcing(paper_config):
    """No force, no lift/Munk/coupling terms, no Coriolis: 1/2 v'Mv is non-increasing."""
    cfg = dict(paper_config)
    cfg["plant"] = dict(paper_config["plant"], z_uw=0.0, z_uq=0.0, m_uw=0.0, m_uq=0.0, z_qq=0.0, m_ww=0.0)
    cfg["plant"]["coriolis"] = False
    plant = ref.Plant.from_config(cfg)
    s = np.array([0.0, 2.0, 0.1, 2.0, -0.5, 0.8])
    energies = [plant.kinetic_energy(s)]
    for _ in range(2000):
        s = plant.rk4_step(s, np.zeros(3), 1e-3)
        energies.append(plant.kinetic_energy(s))
    diffs = np.diff(energies)
    assert np.all(diffs < 0.0)
    assert energies[-1] < 0.9 * energies[0]
    # Continuous-time power balance dE/dt = v'(-D(v)v) = X_uu|u|^3 + Z_ww|w|^3 + M_qq|q|^3.
    v = s[3:6]
    power = v @ (plant.mass_matrix() @ plant.derivative(s, np.zeros(3))[3:6])
    expected = plant.x_uu * abs(v[0]) ** 3 + plant.z_ww * abs(v[1]) ** 3 + plant.m_qq * abs(v[2]) ** 3
    np.testing.assert_allclose(power, expected, rtol=1e-10)


def test_reference_rk4_is_fourth_order(paper_config):
    """Halving the step shrinks the global error about 16x on the full paper plant.

    The force keeps w and q away from zero, where |w|w and |q|q are only C1 and
    would spoil the local error of the steps that cross it.
    """
    plant = ref.Plant.from_config(paper_config)
    s0 = np.array([0.0, 2.0, 0.1, 2.0, 0.3, 0.5])
    force = np.array([5.0, 40.0, 8.0])
    horizon = 2.0

    def solve(h: float) -> np.ndarray:
        s = s0.copy()
        for _ in range(int(round(horizon / h))):
            s = plant.rk4_step(s, force, h)
        return s

    steps = [0.01, 0.005, 0.0025, 0.00125]
    sols = [solve(h) for h in steps]
    errors = [np.max(np.abs(a - b)) for a, b in zip(sols[:-1], sols[1:])]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.8) & (orders < 4.3)), orders
