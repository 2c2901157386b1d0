"""Environment classes."""

from auv_gym.envs.depth import AUVDepthEnv

__all__ = ["AUVDepthEnv"]
