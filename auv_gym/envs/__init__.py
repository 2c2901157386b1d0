"""Environment classes."""

from auv_gym.envs.depth import AUVDepthEnv
from auv_gym.envs.pitch import AUVPitchEnv
from auv_gym.envs.rov import ROVPositioningEnv

__all__ = ["AUVDepthEnv", "AUVPitchEnv", "ROVPositioningEnv"]
