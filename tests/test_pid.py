"""The PID baseline (``base_controller="pid"``) on both vehicles: against a NumPy
implementation of its law, the native vector env against single envs (the PID runs on
the scalar path), its place in the -v2 envs' controller lists, and its errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import SyncVectorEnv

from auv_gym.errors import ConfigError
from auv_gym.registry import SPECS
from reference_remus import Plant


def _numpy_pid_commands(infos: list[dict], cfg: dict) -> np.ndarray:
    """The REMUS PID's command at each update, from the state and reference the core
    reports at the previous agent step (one controller update per agent step)."""
    c, plant = cfg["controller"], cfg["plant"]
    nominal = Plant.from_config({"plant": plant, "uncertainty": {"scale": {k: 1.0 for k in cfg["uncertainty"]["scale"]}}})
    mass = nominal.mass_matrix()
    kp, kv, ki = (np.broadcast_to(np.asarray(v, float), 3) for v in (c["kp"], c["kv"], c["pid"]["ki"]))
    dt, tf = c["period"], c["pid"]["derivative_filter"]
    alpha = dt / (tf + dt)
    integral, derivative, last = np.zeros(3), np.zeros(3), None
    out = []
    for info in infos[:-1]:
        state, t = info["state"], info["time"]
        eta_r = np.array([cfg["reference"]["surge_speed"] * t, info["depth_ref"], c["pitch_ref"]])
        e = eta_r - state[:3]
        if last is not None:
            derivative += alpha * ((e - last) / dt - derivative)
        last = e
        a = kp * e + ki * integral + kv * derivative
        integral += e * dt
        s, co = np.sin(state[2]), np.cos(state[2])
        body = np.array([co * a[0] - s * a[1], s * a[0] + co * a[1], a[2]])
        out.append(mass @ body)
    return np.array(out)


def test_the_auv_pid_matches_a_numpy_implementation_of_its_law():
    controller = {"period": 0.05, "kp": [2.0, 5.0, 8.0], "kv": [3.0, 4.0, 6.0],
                  "pid": {"ki": [0.5, 1.0, 0.2], "derivative_filter": 0.2}}
    env = gym.make("AUVDepth-v0", base_controller="pid", controller=controller)
    _, info = env.reset(seed=3)
    infos = [info]
    for _ in range(40):
        infos.append(env.step(np.zeros(3, np.float32))[4])
    expected = _numpy_pid_commands(infos, env.unwrapped.config)
    got = np.array([i["base_command"] for i in infos[1:]])
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)
    assert np.abs(got).max() > 1.0  # the PID acted


@pytest.mark.parametrize("env_id", ["AUVDepth-v1", "ROVPositioning-v1"])
def test_the_native_vector_env_matches_single_envs_on_the_scalar_path(env_id, assert_same_vector_reset,
                                                                     run_vector_pair):
    cfg = {"base_controller": "pid"}
    native = gym.make_vec(env_id, num_envs=5, vectorization_mode="vector_entry_point", **cfg)
    assert native.kernel == "scalar"  # the lanes have no PID
    reference = SyncVectorEnv([lambda: gym.make(env_id, **cfg) for _ in range(5)])
    assert_same_vector_reset(native.reset(seed=11), reference.reset(seed=11))
    run_vector_pair(native, reference, n_steps=15)


@pytest.mark.parametrize("env_id", ["AUVDepth-v2", "ROVPositioning-v2"])
def test_the_realistic_envs_list_the_pid_and_it_holds_the_reference(env_id):
    assert "pid" in SPECS[env_id].controllers and "pid" not in SPECS[env_id.replace("v2", "v1")].controllers
    env = gym.make(env_id, base_controller="pid", sensing={"enabled": False}, reward={"kind": "tracking-v2"})
    env.reset(seed=5)
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
        steps += 1
        if terminated or truncated:
            break
    assert info["termination"] is None or steps > 10
    assert np.all(np.isfinite(info["base_command"]))


def test_bad_pid_values_and_the_rov_gains_mode_name_their_key():
    with pytest.raises(ConfigError) as err:
        gym.make("AUVDepth-v2", base_controller="pid", controller={"pid": {"ki": [1.0, -1.0, 1.0]}})
    assert err.value.field == "controller.pid.ki[1]"
    with pytest.raises(ConfigError) as err:
        gym.make("ROVPositioning-v2", base_controller="pid", controller={"pid": {"kv": [1.0, 1.0, -2.0, 1.0]}})
    assert err.value.field == "controller.pid.kv[2]"
    with pytest.raises(ConfigError) as err:
        gym.make("ROVPositioning-v2", base_controller="pid", action_mode="gains")
    assert err.value.field == "action_mode"
    # The AUV's gains mode schedules the PID's kp and kv as it does computed torque's.
    env = gym.make("AUVDepth-v2", base_controller="pid", action_mode="gains")
    env.reset(seed=0)
    assert env.action_space.shape == (6,)
