"""What is particular to ``ROVPositioning-v0``'s native batched vector env: its
documented batched spaces and info layout, and thruster mode without a base controller
(an ROV configuration that is not one of the registry's residual variants).

Everything every env's vector env and SB3 adapter promise is in
``test_contract_vector.py`` and ``test_contract_sb3.py``, run on every registered env.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from auv_gym.vector import ROVPositioningVectorEnv

ENV_ID = "ROVPositioning-v0"
N = 3
THRUSTERS = {"action_mode": "thrusters"}


def make_native(num_envs: int = N, **kwargs) -> ROVPositioningVectorEnv:
    env = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    assert isinstance(env, ROVPositioningVectorEnv)
    return env


@pytest.mark.parametrize(
    ("config", "obs_dim", "act_dim"),
    [
        ({}, 24, 4),
        ({"base_controller": "afsmc"}, 28, 4),
        (THRUSTERS, 28, 8),
        ({"base_controller": "smc", **THRUSTERS}, 36, 8),
    ],
    ids=["plain", "afsmc", "thrusters", "smc-thrusters"],
)
def test_batched_spaces_and_info_have_the_documented_layout(config, obs_dim, act_dim):
    env = make_native(**config)
    assert env.observation_space == spaces.Box(-5.0, 5.0, (N, obs_dim), np.float32)
    assert env.action_space == spaces.Box(-1.0, 1.0, (N, act_dim), np.float32)
    shapes = {"time": (), "pose": (4,), "pose_ref": (4,), "state": (8,), "thrust_command": (8,),
              "command_tv": (), "episode_seed": ()}
    for info in (env.reset(seed=0)[1], env.step(env.action_space.sample())[4]):
        for key, shape in shapes.items():
            assert info[key].shape == (N, *shape) and info[f"_{key}"].all(), key
        assert info["termination"].dtype == object and info["episode_seed"].dtype == np.int64
        assert ("base_command" in info) is ("base_controller" in config)


@pytest.mark.parametrize(
    "mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=["next-step", "same-step"]
)
def test_thruster_mode_without_a_base_matches_sync_vector_env(mode, short, assert_same_vector_reset,
                                                             run_vector_pair):
    native = make_native(autoreset_mode=mode, **short, **THRUSTERS)
    reference = SyncVectorEnv([lambda: gym.make(ENV_ID, **short, **THRUSTERS)] * N, autoreset_mode=mode)
    assert native.single_action_space.shape == (8,)
    assert_same_vector_reset(native.reset(seed=11), reference.reset(seed=11))
    terminations, truncations = run_vector_pair(native, reference, n_steps=20, action_seed=1)
    assert np.all(terminations + truncations >= 3) and truncations.sum() > 0
    assert_same_vector_reset(native.reset(), reference.reset())
    run_vector_pair(native, reference, n_steps=6, action_seed=2)


@pytest.mark.parametrize("config", [{}, THRUSTERS], ids=["force", "thrusters"])
def test_the_oracle_on_the_lanes_matches_single_envs(config, short, assert_same_vector_reset, run_vector_pair):
    # ROVPositioning-v1 draws each episode's plant and dead zones: every lane's oracle
    # models its own (the lanes gather per-lane design models and command conversions).
    kwargs = {**short, **config, "base_controller": "oracle"}
    native = gym.make_vec("ROVPositioning-v1", num_envs=N, vectorization_mode="vector_entry_point", **kwargs)
    reference = SyncVectorEnv([lambda: gym.make("ROVPositioning-v1", **kwargs)] * N)
    assert_same_vector_reset(native.reset(seed=5), reference.reset(seed=5))
    run_vector_pair(native, reference, n_steps=20, action_seed=3)
