"""What is particular to ``AUVDepth-v0``'s native batched vector env: its documented
batched spaces and info layout.

Everything every env's vector env promises (bit for bit against ``SyncVectorEnv`` over
autoresets, reset_mask, seeding, bad input, fresh arrays, pickling) is in
``test_contract_vector.py``, run on every registered env.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import auv_gym
from auv_gym.vector import AUVDepthVectorEnv

ENV_ID = "AUVDepth-v0"


def make_native(num_envs: int, **kwargs) -> AUVDepthVectorEnv:
    env = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    assert isinstance(env, AUVDepthVectorEnv)
    return env


@pytest.mark.parametrize(
    "config, obs_dim, act_dim",
    [
        ({}, 12, 3),
        ({"base_controller": "ct-aftc-dzc"}, 15, 3),
        ({"base_controller": "ct-aftc-dzc", "action_mode": "reference"}, 13, 1),
    ],
    ids=["plain", "base-controller", "reference-residual"],
)
def test_batched_spaces_have_the_documented_sizes(config, obs_dim, act_dim):
    env = make_native(3, **config)
    assert env.observation_space == spaces.Box(-5.0, 5.0, (3, obs_dim), np.float32)
    assert env.action_space == spaces.Box(-1.0, 1.0, (3, act_dim), np.float32)


def test_info_has_the_documented_keys_and_shapes(info_shapes):
    env = make_native(3)
    for info in (env.reset(seed=0)[1], env.step(np.zeros((3, 3)))[4]):
        for key, shape in info_shapes.items():
            assert isinstance(info[key], np.ndarray), key
            assert info[key].shape == (3,) + (shape or ()), key
            assert info[f"_{key}"].dtype == np.bool_ and info[f"_{key}"].all(), key
        assert info["termination"].dtype == object
        assert info["episode_seed"].dtype == np.int64


def test_fortran_ordered_actions_reach_the_right_envs():
    # The binding reads C-ordered actions in place; a Fortran-ordered array is
    # contiguous too but column-major, and must be read in logical order.
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, (5, 3))
    a, b = (auv_gym._core.DepthBatch("randomized", "{}", 5) for _ in range(2))
    a.reset([7 + i for i in range(5)]), b.reset([7 + i for i in range(5)])
    obs_c = a.step(np.ascontiguousarray(actions))[0].copy()
    obs_f = b.step(np.asfortranarray(actions))[0]
    np.testing.assert_array_equal(obs_c, obs_f)
