"""A short PPO run of stable-baselines3 on ``AUVDepthSB3VecEnv``.

The adapter's contract (bit for bit against ``DummyVecEnv`` over autoresets, seed
semantics, attributes, bad actions, pickling) is in ``test_contract_sb3.py``, run on
every registered env.
"""

from __future__ import annotations

import numpy as np
import pytest

# stable-baselines3 is the ``train`` extra; CI installs it, so these tests run there.
sb3 = pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import VecMonitor  # noqa: E402

from auv_gym.sb3 import AUVDepthSB3VecEnv  # noqa: E402

N = 4


def test_short_ppo_run():
    torch = pytest.importorskip("torch")
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    venv = VecMonitor(AUVDepthSB3VecEnv(num_envs=N, seed=0, episode_time=1.0))
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(256)
    assert model.num_timesteps >= 256
    # VecMonitor saw whole episodes (20 steps each) and reported them.
    assert len(model.ep_info_buffer) > 0
    obs = venv.reset()
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.shape == (N, 3)
    assert all(venv.action_space.contains(a.astype(np.float32)) for a in actions)
    obs, rewards, dones, infos = venv.step(actions)
    assert obs.shape == (N, *venv.observation_space.shape) and np.all(np.isfinite(rewards))
