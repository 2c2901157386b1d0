"""Unannounced events (``events``): a thruster fault's effect on the allocation's
achieved force, the payload's weight on each vehicle against an independent
computation (the checkers, the vector env and pickle contract with events on:
test_conditions.py)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import auv_gym
from auv_gym.errors import ConfigError
from auv_gym.registry import ENV_IDS, SPECS

NO_DEAD_ZONE = {"dead_zone": {"enabled": False, "randomize": False}}
NO_DISTURBANCE = {"kind": "none", "randomize": False, "bias_range": [0.0, 0.0, 0.0, 0.0]}
LIMIT = 30.0  # ROVPositioning-v1's thrusters.command_limit
G = 9.81


def rov_fault_run(kind: str, steps: int = 30, stuck_range: list[float] | None = None) -> list[dict]:
    env = gym.make("ROVPositioning-v1", thrusters=NO_DEAD_ZONE, disturbance=NO_DISTURBANCE, events={
        "thruster_fault": {"enabled": True, "time_range": [0.5, 0.5], "channels": [False, False, True] + [False] * 5,
                           "kind": kind, "effectiveness_range": [0.25, 0.25], "stuck_range": stuck_range}})
    env.reset(seed=1)
    infos = []
    for k in range(steps):
        *_, info = env.step(np.array([np.sin(0.3 * k), -0.8, 0.6, 0.5 * np.cos(0.2 * k)], np.float32))
        infos.append(info)
    return infos


def test_a_lost_thruster_scales_its_thrust_and_the_allocation_sums_what_is_left():
    b = np.asarray(auv_gym.default_config("ROVPositioning-v1")["thrusters"]["allocation"])
    for k, info in enumerate(rov_fault_run("loss")):
        u, thrust = info["thrust_command"], info["thrust_applied"]
        u = np.clip(u, -LIMIT, LIMIT)
        healthy = np.where(u > 0, 1.0, 0.8) * u  # the default slopes m_r, m_l without a dead band
        expected = healthy.copy()
        if info["time"] > 0.5:  # agent step k covers (0.05 k, 0.05 (k + 1)]: the fault starts at 0.5 s
            expected[2] *= 0.25
        np.testing.assert_allclose(thrust, expected, rtol=1e-12, atol=1e-12, err_msg=f"step {k}")
        if info["time"] > 0.5:
            # The achieved force B T falls short of the healthy vehicle's by the lost share
            # of the failed thruster's column.
            np.testing.assert_allclose(b @ thrust, b @ healthy - 0.75 * healthy[2] * b[:, 2], atol=1e-9)
            assert abs(healthy[2]) > 1e-3  # the failing thruster was in use: the test sees the loss


@pytest.mark.parametrize("stuck_range", [[-15.0, 15.0], [4.0, 4.0], None])
def test_a_stuck_thruster_keeps_its_thrust_while_the_command_moves(stuck_range):
    infos = rov_fault_run("stuck", stuck_range=stuck_range)
    before = [i for i in infos if i["time"] <= 0.5]
    after = [i for i in infos if i["time"] > 0.5]
    stuck = {float(i["thrust_applied"][2]) for i in after}
    assert len(stuck) == 1 and stuck != {0.0}
    (value,) = stuck
    if stuck_range is None:  # at the thrust of the physics step before the fault
        u = np.clip(before[-1]["thrust_command"][2], -LIMIT, LIMIT)
        assert value == (1.0 if u > 0 else 0.8) * u
    else:
        assert stuck_range[0] <= value <= stuck_range[1]
    assert len({float(i["thrust_command"][2]) for i in after}) > 1  # the controller asks for other thrust


def test_the_rov_payload_adds_its_wet_weight_to_the_disturbance():
    env = gym.make("ROVPositioning-v1", disturbance=NO_DISTURBANCE, events={"payload": {
        "enabled": True, "time_range": [1.0, 1.0], "mass_range": [10.0, 10.0], "wet_weight_fraction": 0.5}})
    env.reset(seed=0)
    for _ in range(30):
        *_, info = env.step(np.zeros(4, np.float32))
        expected = [0.0, 0.0, -0.5 * G * 10.0 if info["time"] > 1.0 else 0.0, 0.0]
        np.testing.assert_allclose(info["disturbance"], expected, atol=1e-12)


def test_the_remus_payload_weighs_straight_down_in_the_body_frame():
    weight, arm = 20.0, 0.1
    env = gym.make("AUVDepth-v1", disturbance={"kind": "none"}, events={"payload": {
        "enabled": True, "time_range": [0.5, 0.5], "weight_range": [weight, weight], "arm": arm}})
    _, info = env.reset(seed=0)
    moved = False
    for _ in range(60):
        before = info["pitch"]
        *_, terminated, truncated, info = env.step(np.array([0.0, 0.0, 0.05], np.float32))
        if terminated or truncated:
            break
        d = info["disturbance"]  # the mean over the agent step's physics steps
        if info["time"] <= 0.5:
            np.testing.assert_array_equal(d, 0.0)
            continue

        def force(theta: float) -> np.ndarray:
            return weight * np.array([-np.sin(theta), np.cos(theta), -arm * np.cos(theta)])

        # The mean of the force over the step, by the trapezoid rule on its two ends.
        np.testing.assert_allclose(d, (force(before) + force(info["pitch"])) / 2, rtol=0, atol=2e-3 * weight)
        # In the inertial frame: straight down, whatever the pitch.
        theta = (before + info["pitch"]) / 2
        c, s = np.cos(theta), np.sin(theta)
        np.testing.assert_allclose([c * d[0] + s * d[1], -s * d[0] + c * d[1]], [0.0, weight], atol=2e-3 * weight)
        moved = moved or abs(theta) > 0.05
    assert moved  # the pitch moved, so the rotation is tested


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_off_by_default_and_bad_values_name_their_key(env_id):
    events = auv_gym.default_config(env_id)["events"]
    assert all(section["enabled"] is SPECS[env_id].realistic for section in events.values())  # on in -v2
    for name in events:
        with pytest.raises(ConfigError) as err:
            gym.make(env_id, events={name: {"time_range": [3.0, 1.0]}})
        assert err.value.field == f"events.{name}.time_range"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_events_change_the_trajectory_after_their_time(env_id, condition_on, condition_off):
    cfg = condition_on(env_id, "events")
    env = gym.make(env_id, **cfg)
    plain = gym.make(env_id, **{**cfg, **condition_off(env_id, "events")})
    a, _ = env.reset(seed=3)
    b, _ = plain.reset(seed=3)
    np.testing.assert_array_equal(a, b)  # nothing happens before the first event
    action = np.full(env.action_space.shape, 0.3, np.float32)
    for _ in range(20):
        a, b = env.step(action)[0], plain.step(action)[0]
    assert not np.array_equal(a, b)

