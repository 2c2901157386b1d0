"""Frames and videos of the envs.

``gymnasium.make(env_id, render_mode="rgb_array")`` makes ``env.render()`` return a
640 x 480 RGB frame (uint8, C-contiguous) of the latest reset or step:
``AUVDepth-v0`` a side view (:mod:`auv_gym.render.auv`), ``ROVPositioning-v0`` a top
view with the thrusters (:mod:`auv_gym.render.rov`). ``render_mode="human"`` shows the
same frames in a matplotlib window (with a display and an interactive backend; without
them it warns once and shows no window).
Without a render_mode nothing here is imported. The frames work with
``gymnasium.wrappers.RecordVideo`` (needs moviepy); :func:`write_video` streams an
episode to a file with imageio instead, at the env's real-time rate.

Needs matplotlib; videos need ``imageio`` and ``imageio-ffmpeg``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


def write_video(env: Any, act: Callable[[np.ndarray], Any], path: str | Path, *, seed: int | None = None,
                caption: str = "", fps: float | None = None) -> dict[str, Any]:
    """Run one episode of ``env`` (made with ``render_mode="rgb_array"``), actions from
    ``act(obs)``, and write its frames (one per reset and step) to ``path`` (``.mp4``:
    H.264 through imageio-ffmpeg). ``caption`` is shown in the frame's title. Returns the
    number of frames, the return and the termination reason."""
    import imageio.v2 as imageio

    frames = getattr(env.unwrapped, "_frames", None)
    if frames is None:
        raise ValueError("write_video needs an env made with render_mode='rgb_array'")
    frames.caption = caption
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fps = float(fps or env.metadata["render_fps"])
    obs, info = env.reset(seed=seed)
    total, count = 0.0, 1
    with imageio.get_writer(path, fps=fps, macro_block_size=16) as writer:
        writer.append_data(env.render())
        while True:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            writer.append_data(env.render())
            total += float(reward)
            count += 1
            if terminated or truncated:
                break
    return {"path": str(path), "frames": count, "seconds": count / fps, "return": total,
            "termination": info["termination"]}


def controller_video(env_id: str, controller: str, path: str | Path, *, scenario: str, seed: int = 0,
                     **config: Any) -> dict[str, Any]:
    """A video of classical ``controller`` alone (the residual env with a zero residual,
    :class:`auv_gym.baselines.BaseControllerPolicy`) on ``scenario`` with ``config``."""
    from auv_gym.baselines import BaseControllerPolicy

    policy = BaseControllerPolicy(controller, env_id=env_id)
    env = policy.make_env(scenario=scenario, render_mode="rgb_array", **config)
    try:
        return write_video(env, lambda obs: policy.predict(obs)[0], path, seed=seed,
                           caption=f"zero residual, scenario {scenario}, seed {seed}")
    finally:
        env.close()


__all__ = ["controller_video", "write_video"]
