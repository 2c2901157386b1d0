"""What is particular to ``ROVPositioning-v0`` through its Python surface: documented
spaces and info, the Paper B scenarios, the residual base controllers, Paper B's
acceptance criteria, the ROV's own bad configurations, divergence.

The contract every env keeps (the Gymnasium and SB3 checkers on every scenario of the
benchmark suites, seeding and determinism, bad actions, episode bookkeeping, the errors
of every key of the default configuration, pickling) is in ``test_contract_single.py``
and ``test_contract_config.py``, run on every registered env.

Bad input must raise the package's own exception classes: ``pyo3_runtime.PanicException``
derives from ``BaseException``, so it would escape ``pytest.raises`` and fail the test.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces

import auv_gym
from auv_gym.baselines import PAPER_B_CONTROLLERS, BaseControllerPolicy, simulate_rov
from auv_gym.envs import ROVPositioningEnv
from auv_gym.errors import ConfigError, ConfigTypeError, ResetNeededError, UnknownConfigKeyError

ENV_ID = "ROVPositioning-v0"
SCENARIOS = ("case1", "case2", "randomized")
PHYSICS_PER_AGENT_STEP = 50  # control_dt / physics_dt = 0.05 / 0.001

# Keys of ``info`` and their documented shapes (None: a Python scalar).
INFO_SHAPES: dict[str, tuple[int, ...] | None] = {
    "time": None,
    "pose": (4,),
    "pose_ref": (4,),
    "state": (8,),
    "tau_command": (4,),
    "thrust_command": (8,),
    "thrust_applied": (8,),
    "disturbance": (4,),
    "command_tv": None,
    "applied_tv": None,
    "dead_band_fraction": None,
    **{f"reward_{term}": None for term in ("position", "yaw", "velocity", "effort", "rate")},
    "termination": None,
    "episode_seed": None,
}
BASE_INFO_SHAPES = {
    key: (4,) for key in ("base_command", "base_model", "base_fuzzy", "base_switching", "base_gain", "base_s")
}
TERMINATION_REASONS = {"position_error", "speed", "yaw_rate", "diverged"}
STATE_KEYS = ("x", "y", "z", "psi", "vx", "vy", "vz", "wz")
AXES = ("x", "y", "z", "psi")
CASE1_TARGET = np.array([2.5, 2.0, 0.0, np.pi / 2])
CASE2_WAYPOINTS = np.array(
    [
        [0.0, 3.0, 3.0, 0.0],
        [3.0, 3.0, 3.0, 0.0],
        [3.0, 3.0, 0.0, 0.0],
        [1.0, 3.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0],
    ]
)
# An envelope nothing short leaves, so an episode can only truncate.
WIDE_ENVELOPE = {"max_position_error": 1e4, "max_speed": 1e4, "max_yaw_rate": 1e4}

# (action_mode, base_controller) -> observation length (docstring: 24 / 28 in force mode).
OBS_DIMS = {
    ("force", "none"): 24,
    ("force", "afsmc"): 28,
    ("thrusters", "none"): 28,
    ("thrusters", "afsmc"): 36,
}
MODES_AND_BASES = pytest.mark.parametrize(
    ("action_mode", "base"),
    [("force", "none"), ("force", "afsmc"), ("thrusters", "none"), ("thrusters", "afsmc")],
    ids=["force", "force-afsmc", "thrusters", "thrusters-afsmc"],
)


def wrap(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def simulated_states(run: dict[str, np.ndarray]) -> np.ndarray:
    """simulate_rov's state at the end of every agent step."""
    every = PHYSICS_PER_AGENT_STEP
    return np.stack([run[k] for k in STATE_KEYS], axis=1)[every - 1 :: every]


# --------------------------------------------------------------------------- API checkers


# Thruster mode without a base controller is not one of the registry's residual variants,
# so the contract tests do not check it.
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_gymnasium_env_checker_passes_without_warnings_in_thruster_mode(scenario):
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(ENV_ID, scenario=scenario, action_mode="thrusters")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert [str(w.message) for w in caught] == []
    env.close()


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_sb3_env_checker_passes_without_warnings_in_thruster_mode(scenario):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")

    env = gymnasium.make(ENV_ID, scenario=scenario, action_mode="thrusters")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_checker.check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []
    env.close()


# --------------------------------------------------------------------------- registration and spaces


def test_spaces_have_the_documented_sizes():
    env = gymnasium.make(ENV_ID)
    assert isinstance(env.unwrapped, ROVPositioningEnv)
    assert env.action_space == spaces.Box(-1.0, 1.0, (4,), np.float32)
    assert env.observation_space == spaces.Box(-5.0, 5.0, (24,), np.float32)
    env.close()


@MODES_AND_BASES
def test_space_sizes_per_mode(action_mode, base):
    env = ROVPositioningEnv("case1", action_mode=action_mode, base_controller=base)
    n = 4 if action_mode == "force" else 8
    assert env.action_space == spaces.Box(-1.0, 1.0, (n,), np.float32)
    assert env.observation_space.shape == (OBS_DIMS[action_mode, base],)
    assert env.observation_space.dtype == np.float32


@pytest.mark.parametrize(("preview", "dim"), [([], 16), ([0.5], 20), ([0.0, 1.0, 2.0, 5.0], 32)])
def test_preview_sets_observation_length(preview, dim):
    env = ROVPositioningEnv("case2", observation={"preview": preview})
    assert env.observation_space.shape == (dim,)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (dim,)


def test_make_forwards_scenario_and_nested_config():
    env = gymnasium.make(ENV_ID, scenario="case2", plant={"mass": [90.0, 80.0, 100.0, 8.0]},
                         thrusters={"dead_zone": {"delta_r": [1.0] * 8}})
    cfg = env.unwrapped.config
    assert cfg["plant"]["mass"] == [90.0, 80.0, 100.0, 8.0]
    assert cfg["thrusters"]["dead_zone"]["delta_r"] == [1.0] * 8
    # Merged key by key: the siblings keep their defaults.
    assert cfg["plant"]["quadratic_damping"] == [125.0, 175.0, 250.0, 12.5]
    assert cfg["thrusters"]["dead_zone"]["delta_l"] == [-3.0] * 8
    assert cfg["reference"]["kind"] == "waypoints" and cfg["episode_time"] == 180.0
    env.close()


def test_default_configs_of_the_scenarios():
    c1, c2, rnd = (auv_gym.default_config(ENV_ID, s) for s in SCENARIOS)
    assert (c1["episode_time"], c2["episode_time"], rnd["episode_time"]) == (60.0, 180.0, 30.0)
    assert c1["physics_dt"] == 0.001 and c1["control_dt"] == 0.05 and c1["controller"]["period"] == 0.002
    assert c1["plant"]["mass"] == [80.0, 80.0, 100.0, 8.0]
    assert c1["disturbance"]["kind"] == "uniform" and c1["disturbance"]["amplitude"] == [3.0] * 4
    assert c1["reference"]["kind"] == "regulation" and c2["reference"]["kind"] == "waypoints"
    assert np.array_equal(c2["reference"]["waypoints"], CASE2_WAYPOINTS)
    assert c1["action_mode"] == "force" and c1["base_controller"] == "none"
    # Fresh dicts each time.
    c1["plant"]["mass"][0] = -1.0
    assert auv_gym.default_config(ENV_ID, "case1")["plant"]["mass"][0] == 80.0


# --------------------------------------------------------------------------- info


def _check_info(info: dict[str, Any], shapes: dict[str, tuple[int, ...] | None]) -> None:
    assert set(info) == set(shapes)
    for key, shape in shapes.items():
        value = info[key]
        if shape is not None:
            assert isinstance(value, np.ndarray), key
            assert value.shape == shape and value.dtype == np.float64, key
            assert np.all(np.isfinite(value)), key
    for key in ("time", "command_tv", "dead_band_fraction"):
        assert isinstance(info[key], float) and math.isfinite(info[key]), key
    assert 0.0 <= info["dead_band_fraction"] <= 1.0
    assert info["command_tv"] >= 0.0
    assert isinstance(info["episode_seed"], int) and 0 <= info["episode_seed"] < 2**63
    assert info["termination"] is None or info["termination"] in TERMINATION_REASONS
    assert np.array_equal(info["pose"], info["state"][:4])


@MODES_AND_BASES
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_info_keys_and_shapes(scenario, action_mode, base):
    shapes = dict(INFO_SHAPES, **(BASE_INFO_SHAPES if base != "none" else {}))
    env = ROVPositioningEnv(scenario, action_mode=action_mode, base_controller=base)
    _, reset_info = env.reset(seed=3)
    _check_info(reset_info, shapes)
    assert reset_info["time"] == 0.0 and reset_info["termination"] is None
    assert reset_info["command_tv"] == 0.0
    for key in ("tau_command", "thrust_command", "thrust_applied", "disturbance"):
        assert np.all(reset_info[key] == 0.0), key
    *_, step_info = env.step(np.full(env.action_space.shape, 0.3, dtype=np.float32))
    _check_info(step_info, shapes)
    assert step_info["termination"] is None


def test_thrust_applied_is_the_dead_zone_of_the_command():
    # Case 1 has the nominal dead zone: m_l 0.8, m_r 1.0, delta_l -3, delta_r 2.
    env = ROVPositioningEnv("case1", action_mode="thrusters")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(10):
        action = rng.uniform(-1, 1, 8)
        *_, info = env.step(action)
        u = info["thrust_command"]
        np.testing.assert_allclose(u, action * 20.0, rtol=1e-15, atol=0)
        expected = np.where(u <= -3.0, 0.8 * (u + 3.0), np.where(u >= 2.0, 1.0 * (u - 2.0), 0.0))
        np.testing.assert_allclose(info["thrust_applied"], expected, rtol=1e-12, atol=1e-12)


def test_command_tv_and_dead_band_fraction():
    env = ROVPositioningEnv("case1")
    env.reset(seed=0)
    first = env.step(np.array([0.5, 0.2, -0.3, 0.1]))[4]
    # A constant command within the step: no variation (the first substep has no predecessor).
    assert first["command_tv"] == 0.0
    second = env.step(np.array([-0.5, 0.2, 0.3, 0.1]))[4]
    # The command jumps once, at the step's first physics step.
    expected = np.abs(second["thrust_command"] - first["thrust_command"]).sum()
    assert second["command_tv"] == pytest.approx(expected, rel=1e-12)
    zero = env.step(np.zeros(4))[4]
    assert zero["dead_band_fraction"] == 1.0  # every command 0, inside (-3, 2)
    assert np.all(zero["thrust_applied"] == 0.0)
    assert second["dead_band_fraction"] == 0.0


def test_disturbance_info():
    env = ROVPositioningEnv("case1", disturbance={"kind": "none", "bias": [1.0, -2.0, 0.5, 0.25]})
    env.reset(seed=0)
    np.testing.assert_allclose(env.step(np.zeros(4))[4]["disturbance"], [1.0, -2.0, 0.5, 0.25], rtol=1e-12)
    amplitude = np.array([1.0, 2.0, 3.0, 0.5])
    run = simulate_rov("afsmc", scenario="case1", duration=2.0, disturbance={"amplitude": amplitude.tolist()})
    d = np.stack([run[f"disturbance_{a}"] for a in AXES], axis=1)
    # U(-a, a) per component at every physics step.
    assert np.all(np.abs(d) <= amplitude) and np.all(np.abs(d).max(axis=0) > 0.95 * amplitude)
    assert np.all(np.abs(d.mean(axis=0)) < 0.1 * amplitude)
    env = ROVPositioningEnv("case1", disturbance={"amplitude": amplitude.tolist()})
    env.reset(seed=0)
    means = np.array([env.step(np.zeros(4))[4]["disturbance"] for _ in range(20)])
    assert np.all(np.abs(means) <= amplitude) and np.all(means != 0.0)


def test_simulate_rov_lengths_follow_the_config():
    assert simulate_rov("smc", scenario="case1", episode_time=1.0)["x"].shape == (1000,)
    run = simulate_rov("smc", scenario="case1", duration=1.0, physics_dt=0.002)
    assert run["x"].shape == (500,) and run["time"][0] == pytest.approx(0.002)
    assert all(v.dtype == np.float64 and v.shape == (500,) for v in run.values())


def test_force_mode_allocates_the_command():
    env = ROVPositioningEnv("case1")
    env.reset(seed=0)
    action = np.array([0.5, -0.25, 0.75, -0.4])
    *_, info = env.step(action)
    np.testing.assert_allclose(info["tau_command"], action * [40.0, 40.0, 40.0, 10.0], rtol=1e-15)
    # Heave is shared by the four vertical thrusters: 30 N / 4 / m_hat 0.9.
    np.testing.assert_allclose(info["thrust_command"][4:], 30.0 / 4 / 0.9, rtol=1e-12)
    # And the pseudo-inverse reproduces the requested force through B (slopes 0.9 undone).
    b = np.array(auv_gym.default_config(ENV_ID, "case1")["thrusters"]["allocation"])
    np.testing.assert_allclose(b @ (info["thrust_command"] * 0.9), info["tau_command"], atol=1e-12)


# --------------------------------------------------------------------------- seeding


def test_case1_seeds_differ_in_the_disturbance_only():
    # Case 1 starts the same for every seed, but the disturbance differs.
    env = ROVPositioningEnv("case1")
    _, i0 = env.reset(seed=0)
    s0 = env.step(np.zeros(4))[4]
    _, i1 = env.reset(seed=1)
    s1 = env.step(np.zeros(4))[4]
    assert np.array_equal(i0["state"], i1["state"])
    assert not np.array_equal(s0["disturbance"], s1["disturbance"])
    assert not np.array_equal(s0["state"], s1["state"])


# --------------------------------------------------------------------------- scenarios


def test_case1_starts_at_rest_at_the_origin():
    env = ROVPositioningEnv("case1")
    obs, info = env.reset(seed=0)
    assert np.array_equal(info["state"], np.zeros(8))
    assert np.array_equal(info["pose_ref"], CASE1_TARGET)
    # [pose error (body = inertial at psi 0), velocity error, velocity, 2 previews, previous action].
    e = CASE1_TARGET
    expected = np.concatenate([e, np.zeros(8), e, e, np.zeros(4)]).astype(np.float32)
    assert np.array_equal(obs, expected)
    obs2, info2 = env.reset(seed=99)
    assert np.array_equal(obs, obs2) and np.array_equal(info["state"], info2["state"])
    # The regulation target never moves.
    for _ in range(5):
        *_, info = env.step(np.zeros(4))
        assert np.array_equal(info["pose_ref"], CASE1_TARGET)


def test_case2_reference_passes_through_the_waypoints():
    run = simulate_rov("smc", scenario="case2", seed=0)
    times = run["time"]
    assert times.shape == (180_000,)
    assert times[0] == pytest.approx(0.001) and times[-1] == pytest.approx(180.0)
    ref = np.stack([run[f"{a}_ref"] for a in AXES], axis=1)
    for k, t in enumerate((30.0, 60.0, 90.0, 120.0, 150.0)):
        i = int(round(t / 0.001)) - 1
        assert times[i] == pytest.approx(t)
        np.testing.assert_allclose(ref[i], CASE2_WAYPOINTS[k], atol=1e-9, err_msg=f"waypoint {k + 1}, {t} s")
        # Rest-to-rest quintic blends: the reference is (nearly) still around each waypoint.
        np.testing.assert_allclose(ref[i - 1], CASE2_WAYPOINTS[k], atol=1e-9)
    np.testing.assert_allclose(ref[-1], CASE2_WAYPOINTS[-1], atol=0)  # held after 150 s
    assert np.all(run["psi_ref"] == 0.0)  # yaw held at 0
    # Between waypoints the path is a blend: halfway along segment 2 ((0,3,3) -> (3,3,3)).
    np.testing.assert_allclose(ref[44_999], [1.5, 3.0, 3.0, 0.0], atol=1e-9)


def test_case2_reference_in_the_env_info():
    env = ROVPositioningEnv("case2", envelope=WIDE_ENVELOPE)
    _, info = env.reset(seed=0)
    assert np.array_equal(info["pose_ref"], np.zeros(4))  # starts at the origin
    refs = {}
    for k in range(1, 3001):
        *_, info = env.step(np.zeros(4))
        if k % 600 == 0:
            refs[k // 600] = (info["time"], info["pose_ref"])
    for k in range(1, 6):
        t, ref = refs[k]
        assert t == pytest.approx(30.0 * k)
        np.testing.assert_allclose(ref, CASE2_WAYPOINTS[k - 1], atol=1e-9)


def test_case2_step_blend_jumps_to_each_waypoint():
    env = ROVPositioningEnv("case2", reference={"blend": "steps"}, envelope=WIDE_ENVELOPE)
    env.reset(seed=0)
    *_, info = env.step(np.zeros(4))
    assert np.array_equal(info["pose_ref"], CASE2_WAYPOINTS[0])  # segment 1 from its start


def test_randomized_scenario_draws_the_start():
    env = ROVPositioningEnv("randomized")
    starts = [env.reset(seed=s)[1] for s in range(3)]
    for info in starts:
        assert np.any(info["state"] != 0.0)
        assert np.all(np.abs(info["state"][:4]) <= [0.5, 0.5, 0.5, 0.3])
        assert np.all(np.abs(info["state"][4:]) <= 0.1)
    assert len({info["state"].tobytes() for info in starts}) == 3


# --------------------------------------------------------------------------- observation and reward


def test_observation_layout_after_a_step():
    env = ROVPositioningEnv("case1", base_controller="afsmc")
    env.reset(seed=0)
    action = np.array([0.4, -0.3, 2.0, -0.1])
    obs, *_, info = env.step(action)
    s = info["state"]
    psi = s[3]
    c, si = np.cos(psi), np.sin(psi)
    e = info["pose_ref"] - s[:4]
    body_e = [c * e[0] + si * e[1], -si * e[0] + c * e[1], e[2], wrap(e[3])]
    np.testing.assert_allclose(obs[:4], np.clip(body_e, -5, 5), atol=1e-6)
    np.testing.assert_allclose(obs[4:8], np.clip(-s[4:] / 0.5, -5, 5), atol=1e-6)  # regulation: x_d' = 0
    np.testing.assert_allclose(obs[8:12], np.clip(s[4:] / 0.5, -5, 5), atol=1e-6)
    assert np.array_equal(obs[20:24], np.clip(action, -1, 1).astype(np.float32))
    # The base output in action units: z and yaw are unchanged by the body rotation.
    np.testing.assert_allclose(obs[26:28], np.clip(info["base_command"][2:] / [40.0, 10.0], -5, 5), rtol=1e-6)


def test_reward_matches_documented_formula():
    # Case 1 regulates (reference velocity 0), so every cost follows from the info.
    env = ROVPositioningEnv("case1")
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    prev = np.zeros(4)
    for _ in range(60):
        action = rng.uniform(-1, 1, 4)
        _, reward, terminated, truncated, info = env.step(action)
        s, ref = info["state"], info["pose_ref"]
        expected = (
            1.0
            - 0.6 * min(np.linalg.norm(ref[:3] - s[:3]) / 2.0, 1.0)
            - 0.1 * min(abs(wrap(ref[3] - s[3])) / 0.5, 1.0)
            - 0.1 * min(np.linalg.norm(s[4:7]) / 0.5, 1.0)
            - 0.1 * float(action @ action) / 4
            - 0.1 * float((action - prev) @ (action - prev)) / 16
        )
        assert reward == pytest.approx(expected, abs=1e-12)
        assert 0.0 <= reward <= 1.0
        prev = action
        assert not (terminated or truncated)


# --------------------------------------------------------------------------- episode end


@pytest.mark.parametrize(
    ("action_mode", "config"),
    [
        ("force", {"action": {"force_scale": [1e300] * 4}}),
        ("thrusters", {"action": {"thruster_scale": 1e300}}),
    ],
)
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_divergence_terminates_with_finite_observation(scenario, action_mode, config):
    env = ROVPositioningEnv(scenario, action_mode=action_mode, **config)
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(np.ones(env.action_space.shape))
    assert terminated is True and truncated is False
    assert info["termination"] == "diverged"
    assert obs.dtype == np.float32 and np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
    assert np.all(np.isfinite(info["state"]))
    assert reward == pytest.approx(0.0, abs=1e-12)  # 1 - sum of the weights
    with pytest.raises(ResetNeededError):
        env.step(np.zeros(env.action_space.shape))
    obs, _ = env.reset()
    assert np.all(np.isfinite(obs))


@pytest.mark.parametrize(
    ("config", "action", "reason"),
    [
        ({"envelope": {"max_position_error": 1.0}}, [0.0, 0.0, 0.0, 0.0], "position_error"),
        ({"envelope": {"max_speed": 0.05}}, [1.0, 0.0, 0.0, 0.0], "speed"),
        ({"envelope": {"max_yaw_rate": 0.1}}, [0.0, 0.0, 0.0, 1.0], "yaw_rate"),
    ],
)
def test_envelope_termination_reasons(config, action, reason):
    env = ROVPositioningEnv("case1", **config)
    env.reset(seed=0)
    for _ in range(200):
        obs, reward, terminated, truncated, info = env.step(np.array(action))
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        assert 0.0 <= reward <= 1.0
        if terminated:
            break
        assert info["termination"] is None
    assert terminated is True and truncated is False
    assert info["termination"] == reason


def test_random_episodes_bounded():
    env = ROVPositioningEnv("randomized", episode_time=5.0)
    for seed in range(2):
        env.reset(seed=seed)
        env.action_space.seed(seed)
        for _ in range(100):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert obs.dtype == np.float32 and env.observation_space.contains(obs)
            assert 0.0 <= reward <= 1.0
            assert (info["termination"] is not None) is terminated
            if terminated or truncated:
                break


# Regression: a NaN base command used to be applied as zero thrust and reach the observation.
def test_nan_base_command_is_rejected_or_terminates():
    try:
        env = ROVPositioningEnv("case1", base_controller="afsmc", controller={"gamma": [1e308] * 4})
    except ConfigError as err:  # rejecting the gain up front would also be fine
        assert err.field.startswith("controller.gamma")
        return
    env.reset(seed=0)
    obs, reward, terminated, _, info = env.step(np.zeros(4))
    assert np.all(np.isfinite(obs)), f"non-finite observation components {np.flatnonzero(~np.isfinite(obs))}"
    assert np.all(np.isfinite(info["thrust_command"]))
    assert terminated is False or info["termination"] == "diverged"


# --------------------------------------------------------------------------- residual on a base controller


@pytest.mark.parametrize("action_mode", ["force", "thrusters"])
@pytest.mark.parametrize("controller", PAPER_B_CONTROLLERS)
@pytest.mark.parametrize("scenario", ["case1", "randomized"])
def test_zero_residual_reproduces_the_controller_alone_bit_for_bit(scenario, controller, action_mode):
    steps = 40
    alone = simulate_rov(
        controller, scenario=scenario, seed=3, duration=steps * 0.05, action_mode=action_mode
    )
    assert alone["x"].shape == (steps * PHYSICS_PER_AGENT_STEP,)
    env = ROVPositioningEnv(scenario, base_controller=controller, action_mode=action_mode)
    env.reset(seed=3)
    infos = []
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
        assert not (terminated or truncated)
        infos.append(info)
    every = PHYSICS_PER_AGENT_STEP
    assert np.array_equal(np.array([i["state"] for i in infos]), simulated_states(alone))
    at_steps = {k: v[every - 1 :: every] for k, v in alone.items()}
    assert np.array_equal([i["time"] for i in infos], at_steps["time"])
    for j in range(8):
        assert np.array_equal([i["thrust_command"][j] for i in infos], at_steps[f"u{j + 1}"]), j
        assert np.array_equal([i["thrust_applied"][j] for i in infos], at_steps[f"thrust{j + 1}"]), j
    for k, axis in enumerate(AXES):
        assert np.array_equal([i["pose_ref"][k] for i in infos], at_steps[f"{axis}_ref"]), axis
        assert np.array_equal([i["base_command"][k] for i in infos], at_steps[f"base_{axis}"]), axis
        assert np.array_equal([i["base_s"][k] for i in infos], at_steps[f"s_{axis}"]), axis
        assert np.array_equal([i["tau_command"][k] for i in infos], at_steps[f"tau_{axis}"]), axis


@pytest.mark.parametrize("action_mode", ["force", "thrusters"])
@pytest.mark.parametrize("controller", PAPER_B_CONTROLLERS)
def test_nonzero_residual_changes_the_trajectory(controller, action_mode):
    alone = simulated_states(
        simulate_rov(controller, scenario="case1", seed=0, duration=0.5, action_mode=action_mode)
    )
    env = ROVPositioningEnv("case1", base_controller=controller, action_mode=action_mode)
    env.reset(seed=0)
    residual = np.full(env.action_space.shape, 0.5)
    residual[::2] = -0.5
    states = np.array([env.step(residual)[4]["state"] for _ in range(10)])
    assert not np.array_equal(states[0], alone[0])
    assert np.all(np.any(states != alone, axis=1))


def test_force_residual_adds_to_the_base_force():
    env = ROVPositioningEnv("case1", base_controller="afsmc")
    env.reset(seed=0)
    residual = np.array([0.5, -0.2, 1.0, -0.8])
    *_, info = env.step(residual)
    # Heave and yaw of the body-frame force are those of the inertial base command.
    np.testing.assert_allclose(
        info["tau_command"][2:], info["base_command"][2:] + residual[2:] * [10.0, 2.5], rtol=0, atol=1e-9
    )


def test_thruster_residual_adds_to_the_base_commands():
    env = ROVPositioningEnv("case1", base_controller="smc", action_mode="thrusters")
    env.reset(seed=0)
    residual = np.linspace(-1, 1, 8)
    obs, *_, info = env.step(residual)
    # The observation's last 8 are the held base commands over action.thruster_scale (20);
    # the applied command adds the residual times residual.thruster_scale (5).
    base = obs[-8:].astype(np.float64)
    assert np.all(np.abs(base) < 5.0)  # not clipped
    np.testing.assert_allclose(info["thrust_command"], base * 20.0 + residual * 5.0, rtol=1e-6, atol=1e-5)


# --------------------------------------------------------------------------- SB3-style policy


def test_base_controller_policy_infers_the_rov_env():
    for name in PAPER_B_CONTROLLERS:
        policy = BaseControllerPolicy(name)
        assert policy.env_id == ENV_ID and policy.action_dim == 4
        assert policy.env_kwargs() == {"base_controller": name}
    thrusters = BaseControllerPolicy("afsmc", action_dim=8)
    assert thrusters.env_kwargs() == {"base_controller": "afsmc", "action_mode": "thrusters"}
    env = thrusters.make_env(scenario="case1")
    assert env.action_space.shape == (8,) and env.unwrapped.config["base_controller"] == "afsmc"
    env.close()
    with pytest.raises(ConfigError) as err:
        BaseControllerPolicy("lqr", env_id=ENV_ID)
    assert err.value.field == "base_controller"
    with pytest.raises(ConfigError):
        BaseControllerPolicy("ct", env_id=ENV_ID)  # a Paper A controller on the ROV


def test_policy_runs_under_sb3_evaluate_policy():
    evaluation = pytest.importorskip("stable_baselines3.common.evaluation")
    from stable_baselines3.common.monitor import Monitor

    policy = BaseControllerPolicy("afsmc")
    env = Monitor(policy.make_env(scenario="case1", episode_time=5.0))
    assert env.unwrapped.config["base_controller"] == "afsmc"
    rewards, lengths = evaluation.evaluate_policy(
        policy, env, n_eval_episodes=2, deterministic=True, return_episode_rewards=True
    )
    assert lengths == [100, 100]  # 5 s of 0.05 s steps, no early termination
    assert all(0.0 < r <= 100.0 for r in rewards)
    mean, std = evaluation.evaluate_policy(policy, env, n_eval_episodes=1)
    assert 0.0 < mean <= 100.0 and std == 0.0
    action, state = policy.predict(np.zeros((3, 28), np.float32))
    assert action.shape == (3, 4) and action.dtype == np.float32 and state is None
    assert policy.predict(np.zeros(28, np.float32))[0].shape == (4,)
    env.close()


# --------------------------------------------------------------------------- Paper B acceptance


@pytest.fixture(scope="module")
def paper_b_runs():
    return {
        (case, name): simulate_rov(name, scenario=case, seed=0)
        for case in ("case1", "case2")
        for name in PAPER_B_CONTROLLERS
    }


def _last_10s_max_error(run: dict[str, np.ndarray], axis: str) -> float:
    last = run["time"] >= run["time"][-1] - 10.0
    err = run[axis] - run[f"{axis}_ref"]
    if axis == "psi":
        err = wrap(err)
    return float(np.max(np.abs(err[last])))


@pytest.mark.parametrize("axis", ["z", "psi"])
@pytest.mark.parametrize(("case", "duration"), [("case1", 60.0), ("case2", 180.0)])
def test_afsmc_beats_smc_over_the_last_10_s(paper_b_runs, case, duration, axis):
    smc, afsmc = paper_b_runs[case, "smc"], paper_b_runs[case, "afsmc"]
    for run in (smc, afsmc):
        assert run["time"].shape == (int(duration * 1000),)  # ran to the end, no divergence
        assert run["time"][-1] == pytest.approx(duration)
    assert _last_10s_max_error(afsmc, axis) < _last_10s_max_error(smc, axis)


def test_afsmc_case2_yaw_stays_in_the_boundary_layer(paper_b_runs):
    run = paper_b_runs["case2", "afsmc"]
    phi = auv_gym.default_config(ENV_ID, "case2")["controller"]["phi"][3]
    assert phi == 0.05
    after = run["time"] > 10.0
    assert np.max(np.abs(wrap(run["psi"] - run["psi_ref"]))[after]) <= phi


def test_paper_b_runs_track_the_case1_target(paper_b_runs):
    for name in PAPER_B_CONTROLLERS:
        run = paper_b_runs["case1", name]
        final = np.array([run[a][-1] for a in AXES])
        np.testing.assert_allclose(final, CASE1_TARGET, atol=0.1, err_msg=name)


# --------------------------------------------------------------------------- bad input: configuration


def _raises(cls, scenario="case1", **config):
    with pytest.raises(cls) as exc_info:
        ROVPositioningEnv(scenario, **config)
    return exc_info.value


@pytest.mark.parametrize(
    ("config", "field"),
    [
        ({"plant": {"mas": [80.0] * 4}}, "plant.mas"),
        ({"thrusters": {"dead_zone": {"m_lx": [1.0] * 8}}}, "thrusters.dead_zone.m_lx"),
        ({"controller": {"lamda": [1.0] * 4}}, "controller.lamda"),
        ({"uncertainty": {"scale": {"mas": [1.0] * 4}}}, "uncertainty.scale.mas"),
        ({"reference": {"waypoint": [[0.0] * 4]}}, "reference.waypoint"),
        ({"residual": {"scale": 1.0}}, "residual.scale"),
    ],
)
def test_unknown_key(config, field):
    err = _raises(UnknownConfigKeyError, **config)
    assert isinstance(err, ConfigError) and err.field == field and field in str(err)


@pytest.mark.parametrize(
    ("config", "field"),
    [
        ({"plant": {"mass": [80.0, 80.0, 100.0]}}, "plant.mass"),
        ({"thrusters": {"allocation": [[1.0] * 8] * 3}}, "thrusters.allocation"),
        ({"thrusters": {"dead_zone": {"delta_l": [-3.0] * 7}}}, "thrusters.dead_zone.delta_l"),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_ill_typed_value(config, field):
    err = _raises(ConfigTypeError, **config)
    assert isinstance(err, TypeError) and err.field == field and field in str(err)


@pytest.mark.parametrize(
    ("config", "field", "value"),
    [
        ({"plant": {"mass": [80.0, 80.0, 0.0, 8.0]}}, "plant.mass[2]", "0"),
        ({"plant": {"mass": [80.0, -1.0, 100.0, 8.0]}}, "plant.mass[1]", "-1"),
        ({"thrusters": {"dead_zone": {"delta_l": [-3.0, -3.0, 0.5] + [-3.0] * 5}}},
         "thrusters.dead_zone.delta_l[2]", "0.5"),
        ({"thrusters": {"dead_zone": {"delta_r": [2.0] * 7 + [-0.1]}}},
         "thrusters.dead_zone.delta_r[7]", "-0.1"),
        ({"thrusters": {"dead_zone": {"m_l": [0.8] * 5 + [0.0] + [0.8] * 2}}},
         "thrusters.dead_zone.m_l[5]", "0"),
        ({"thrusters": {"dead_zone": {"m_r": [1.0] * 7 + [-1.0]}}}, "thrusters.dead_zone.m_r[7]", "-1"),
        ({"thrusters": {"m_hat_l": [0.9] * 7 + [0.0]}}, "thrusters.m_hat_l[7]", "0"),
        ({"thrusters": {"allocation": [[0.0] * 8] * 4}}, "thrusters.allocation", "rank"),
        ({"thrusters": {"allocation": [[1.0] + [0.0] * 7] * 4}}, "thrusters.allocation", "rank"),
        ({"disturbance": {"amplitude": [3.0, -1.0, 3.0, 3.0]}}, "disturbance.amplitude[1]", "-1"),
        ({"disturbance": {"time_constant": 0.0}}, "disturbance.time_constant", "0"),
        ({"action": {"force_scale": [40.0, 40.0, 0.0, 10.0]}}, "action.force_scale[2]", "0"),
        ({"residual": {"thruster_scale": -5.0}}, "residual.thruster_scale", "-5"),
        ({"observation": {"preview": [-1.0]}}, "observation.preview", "-1"),
        ({"observation": {"clip": 1e39}}, "observation.clip", "1e"),
        ({"envelope": {"max_speed": 0.0}}, "envelope.max_speed", "0"),
        ({"uncertainty": {"mass_range": 1.0}}, "uncertainty.mass_range", "1"),
        ({"uncertainty": {"scale": {"mass": [1.0, 1.0, 0.0, 1.0]}}}, "uncertainty.scale.mass[2]", "0"),
        ({"reward": {"position_weight": -1.0}}, "reward.position_weight", "-1"),
        ({"reference": {"waypoints": []}}, "reference.waypoints", "0"),
        ({"reference": {"segment_time": 0.0}}, "reference.segment_time", "0"),
        ({"controller": {"phi": [0.05, 0.0, 0.05, 0.05]}}, "controller.phi[1]", "0"),
        ({"controller": {"period": 0.0015}}, "controller.period", "0.0015"),
        ({"controller": {"centers": [1.0, 0.0]}}, "controller.centers", "ascending"),
        ({"controller": {"mass_max_scale": [0.5, 1.25, 1.25, 1.25]}}, "controller.mass_max_scale[0]", "0.5"),
        ({"initial": {"pose": [1e9, 0.0, 0.0, 0.0]}}, "initial.pose[0]", "divergence_limit"),
    ],
)
def test_physically_invalid_value(config, field, value):
    err = _raises(ConfigError, **config)
    assert not isinstance(err, UnknownConfigKeyError)
    assert err.field == field and field in str(err) and value in str(err)


@pytest.mark.parametrize(
    ("config", "field"),
    [
        ({"plant": {"mass": [80.0, 80.0, math.nan, 8.0]}}, "plant.mass[2]"),
        ({"plant": {"quadratic_damping": [125.0, 175.0, 250.0, math.inf]}}, "plant.quadratic_damping[3]"),
        ({"thrusters": {"dead_zone": {"delta_l": np.array([-3.0] * 7 + [np.nan])}}},
         "thrusters.dead_zone.delta_l[7]"),
        ({"thrusters": {"allocation": [[0.0] * 8, [0.0] * 8, [0.0] * 4 + [np.inf] + [0.0] * 3, [0.0] * 8]}},
         "thrusters.allocation[2][4]"),
        ({"disturbance": {"bias": [0.0, 0.0, 0.0, np.float32("nan")]}}, "disturbance.bias[3]"),
        ({"controller": {"gamma": [1000.0, math.inf, 1000.0, 1000.0]}}, "controller.gamma[1]"),
    ],
)
def test_non_finite_config_value(config, field):
    err = _raises(ConfigError, **config)
    assert err.field == field and field in str(err)


def test_option_names_are_case_sensitive():
    err = _raises(ConfigError, base_controller="AFSMC")
    assert err.field == "base_controller" and "AFSMC" in str(err)


def test_scenario_names_are_the_rovs_own_and_case_sensitive():
    with pytest.raises(ConfigError) as exc_info:
        gymnasium.make(ENV_ID, scenario="paper")  # the AUV's scenario
    assert exc_info.value.field == "scenario"
    with pytest.raises(ConfigError) as exc_info:
        auv_gym.default_config(ENV_ID, "Case1")
    assert exc_info.value.field == "scenario" and "Case1" in str(exc_info.value)


def test_simulate_rov_bad_arguments():
    for name in ("lqr", "ct", "none"):
        with pytest.raises(ConfigError) as exc_info:
            simulate_rov(name)
        assert exc_info.value.field == "base_controller"
    for duration in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ConfigError) as exc_info:
            simulate_rov("smc", duration=duration)
        assert exc_info.value.field == "duration"
    with pytest.raises(ConfigError) as exc_info:
        simulate_rov("smc", scenario="case3", duration=1.0)
    assert exc_info.value.field == "scenario"
    with pytest.raises(ConfigError) as exc_info:
        simulate_rov("afsmc", duration=1.0, plant={"mass": [0.0, 80.0, 100.0, 8.0]})
    assert exc_info.value.field == "plant.mass[0]"
    with pytest.raises(UnknownConfigKeyError):
        simulate_rov("afsmc", duration=1.0, controller={"lamda": [1.0] * 4})


def test_bad_config_through_make_raises_package_error():
    with pytest.raises(UnknownConfigKeyError) as exc_info:
        gymnasium.make(ENV_ID, thrusters={"dead_zone": {"deltal": [0.0] * 8}})
    assert exc_info.value.field == "thrusters.dead_zone.deltal"
    with pytest.raises(ConfigError) as exc_info:
        gymnasium.make(ENV_ID, thrusters={"dead_zone": {"delta_l": [1.0] * 8}})
    assert exc_info.value.field == "thrusters.dead_zone.delta_l[0]"
