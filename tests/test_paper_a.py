"""Paper A's controllers: acceptance of the paper's ranking, the residual base,
the SB3-style policy objects and the reproduction command."""

from __future__ import annotations

import json

import gymnasium
import numpy as np
import pytest

import auv_gym  # noqa: F401  (registers the envs)
from auv_gym.baselines import PAPER_A_CONTROLLERS, BaseControllerPolicy, simulate_base
from auv_gym.errors import ConfigError
from auv_gym.papers.paper_a import example_metrics, run_examples


@pytest.fixture(scope="module")
def narrow():
    runs = run_examples()
    return {name: example_metrics(run, "narrow", 20.0) for name, run in runs.items()}


def test_trajectory_compensator_cuts_steady_error_at_least_fivefold(narrow):
    steady = {k: m["max_steady_error"] for k, m in narrow.items()}
    for good in ("ct-aftc", "ct-aftc-dzc"):
        for bad in ("ct", "ct-dzc"):
            assert steady[good] * 5 <= steady[bad], steady


def test_trajectory_compensator_trembles_more_than_the_dead_zone_compensator(narrow):
    assert narrow["ct-aftc"]["total_variation"] > narrow["ct-dzc"]["total_variation"]


def test_example_4_is_best_or_tied_in_iae(narrow):
    best = min(m["iae"] for m in narrow.values())
    assert narrow["ct-aftc-dzc"]["iae"] <= best * 1.005


def test_check_numbers_of_equations_md_a7(narrow):
    # EQUATIONS.md A.7 (narrow dead zone): 11.4 / 1.0 / 8.6 / 0.9 mm.
    expected_mm = {"ct": 11.4, "ct-aftc": 1.0, "ct-dzc": 8.6, "ct-aftc-dzc": 0.9}
    for name, mm in expected_mm.items():
        assert narrow[name]["max_steady_error"] * 1e3 == pytest.approx(mm, rel=0.05), name


def test_without_leakage_the_force_estimates_approach_the_wide_dead_zone():
    run = simulate_base("ct-dzc", scenario="paper", dead_zone={"b_minus": [-6, -6, -2.5], "b_plus": [5, 5, 2]},
                        controller={"dead_zone": {"kappa": 0.0}})
    # Surge is always pushed forward, so only b+ of surge is excited; heave sees both signs.
    estimates = {"surge b+": (run["b_plus_hat1"][-1], 5.0), "heave b+": (run["b_plus_hat2"][-1], 5.0),
                 "heave b-": (run["b_minus_hat2"][-1], -6.0)}
    for name, (est, true) in estimates.items():
        assert abs(est - true) <= 0.3 * abs(true), (name, est)


def test_leakage_keeps_estimates_small():
    run = simulate_base("ct-dzc", scenario="paper", dead_zone={"b_minus": [-6, -6, -2.5], "b_plus": [5, 5, 2]})
    assert abs(run["b_minus_hat2"][-1]) < 0.5 * 6.0


@pytest.mark.parametrize("controller", PAPER_A_CONTROLLERS)
@pytest.mark.parametrize("scenario", ["paper", "randomized"])
def test_zero_residual_reproduces_the_controller_alone_bit_for_bit(controller, scenario):
    alone = simulate_base(controller, scenario=scenario, seed=3, duration=2.0)
    env = gymnasium.make("AUVDepth-v0", scenario=scenario, base_controller=controller).unwrapped
    _, info = env.reset(seed=3)
    states, commands = [], []
    for _ in range(40):
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        states.append(info["state"])
        commands.append(info["tau_command"])
        assert not (terminated or truncated)
    every = 50  # physics steps per agent step
    ref_states = np.stack([alone[k] for k in ("x", "depth", "pitch", "u", "w", "q")], axis=1)[every - 1 :: every]
    ref_cmd = np.stack([alone[f"tau{i}"] for i in (1, 2, 3)], axis=1)[every - 1 :: every]
    assert np.array_equal(np.array(states), ref_states)
    assert np.array_equal(np.array(commands), ref_cmd)


def test_force_residual_adds_to_the_base_command():
    env = gymnasium.make("AUVDepth-v0", scenario="paper", base_controller="ct").unwrapped
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([0.5, -0.2, 1.0]))
    expected = info["base_command"] + np.array([0.5, -0.2, 1.0]) * np.array([10.0, 50.0, 10.0])
    assert np.allclose(info["tau_command"], expected, rtol=0, atol=1e-9)


def test_reference_residual_shifts_the_tracked_depth():
    base = gymnasium.make("AUVDepth-v0", scenario="paper", base_controller="ct", action_mode="reference").unwrapped
    assert base.action_space.shape == (1,)
    base.reset(seed=0)
    for _ in range(200):
        _, _, _, _, info = base.step(np.array([0.5]))
    # The CT loop settles near z_d + 0.5 m instead of z_d = 0.
    assert info["depth"] == pytest.approx(0.5, abs=0.05)


def test_observation_includes_the_normalized_base_command():
    env = gymnasium.make("AUVDepth-v0", scenario="paper", base_controller="ct-aftc-dzc").unwrapped
    obs, _ = env.reset(seed=0)
    assert obs.shape == (15,)
    obs, _, _, _, info = env.step(np.zeros(3))
    scale = np.array([20.0, 200.0, 50.0])
    assert np.allclose(obs[-3:], np.clip(info["base_command"] / scale, -5, 5).astype(np.float32))


def test_base_controller_terms_add_up():
    env = gymnasium.make("AUVDepth-v0", scenario="paper", base_controller="ct-aftc-dzc").unwrapped
    env.reset(seed=0)
    for _ in range(20):
        _, _, _, _, info = env.step(np.zeros(3))
    assert np.allclose(info["base_command"], info["base_computed_torque"] + info["base_tau_f"], atol=1e-9)
    assert info["base_y_f"] != 0.0


def test_unknown_controller_is_a_config_error():
    with pytest.raises(ConfigError) as err:
        gymnasium.make("AUVDepth-v0", base_controller="lqr")
    assert err.value.field == "base_controller"
    with pytest.raises(ConfigError):
        BaseControllerPolicy("lqr")


def test_controller_period_must_be_whole_physics_steps():
    with pytest.raises(ConfigError) as err:
        gymnasium.make("AUVDepth-v0", base_controller="ct", controller={"period": 0.0015})
    assert err.value.field == "controller.period"


def test_zero_order_hold_at_a_slower_controller_rate_changes_the_trajectory():
    fast = simulate_base("ct", duration=1.0)
    slow = simulate_base("ct", duration=1.0, controller={"period": 0.005})
    assert not np.array_equal(fast["depth"], slow["depth"])
    # Held commands change only every 5 physics steps.
    changes = np.flatnonzero(np.diff(slow["tau1"]) != 0) + 1
    assert np.all(changes % 5 == 0)


def test_policy_runs_under_sb3_evaluate_policy():
    evaluation = pytest.importorskip("stable_baselines3.common.evaluation")  # CI installs SB3
    from stable_baselines3.common.monitor import Monitor

    policy = BaseControllerPolicy("ct-aftc-dzc")
    env = Monitor(policy.make_env(scenario="paper"))
    mean, std = evaluation.evaluate_policy(policy, env, n_eval_episodes=1, deterministic=True)
    # The paper case under Example 4 earns a high return over 400 steps.
    assert 300 < mean <= 400
    action, state = policy.predict(np.zeros((4, 15), dtype=np.float32))
    assert action.shape == (4, 3) and state is None


def test_reproduction_command_writes_every_artefact(tmp_path):
    from auv_gym.papers.__main__ import main

    assert main(["a", "--out", str(tmp_path), "--duration", "2", "--csv-every", "10"]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    for k, name in enumerate(PAPER_A_CONTROLLERS, start=1):
        assert f"example{k}_{name}.csv" in names
        assert f"fig{k + 4}_example{k}_{name}.png" in names
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert set(data["examples"]) == set(PAPER_A_CONTROLLERS)
    assert "| Example 4" in (tmp_path / "metrics.md").read_text()
    rows = (tmp_path / "example1_ct.csv").read_text().splitlines()
    assert len(rows) == 1 + 200  # 2000 samples, every 10th


def test_kappa_option_reaches_the_controller(tmp_path):
    from auv_gym.papers.paper_a import reproduce

    reproduce(tmp_path, kappa=0.0, dead_zone="wide", duration=2.0, csv_every=100)
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert data["settings"]["kappa"] == 0.0 and data["settings"]["dead_zone"] == "wide"
