"""Frames of ``AUVPitch-v0``: the REMUS hull at its pitch over a ghost at the
reference pitch, the pitch history, and the generalized forces with their dead band.

640 x 480 RGB. Top left: the hull (to scale) rotated by its pitch, the reference
attitude as a dashed outline, the applied pitch moment as an arc arrow's colour.
Top right: pitch and reference over the last 10 s. Bottom: tau1..tau3 commanded
(outline) vs applied (fill) over the dead band (as in ``AUVDepth-v0``).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from auv_gym.render._canvas import REFERENCE, SMALL, VEHICLE, DeadBandGauges, Readout, Renderer, rotate
from auv_gym.render.auv import CHANNELS, hull

WINDOW = 10.0  # pitch history shown [s]


class PitchRenderer(Renderer):
    """Renderer of :class:`auv_gym.envs.pitch.AUVPitchEnv` (see the module docstring)."""

    def __init__(self, env: Any) -> None:
        from matplotlib.patches import Polygon

        super().__init__(env)
        cfg = env.config
        self._hull = hull()
        self._history: deque[tuple[float, float, float]] = deque(maxlen=int(np.ceil(WINDOW / env.control_dt)))
        fig = self.figure
        side = fig.add_axes((0.05, 0.40, 0.38, 0.50))
        side.set_xlim(-1.0, 1.0)
        side.set_ylim(0.75, -0.75)
        side.set_aspect("equal")
        side.set_title("side view (nose right, depth down)", fontsize=SMALL)
        side.tick_params(labelsize=SMALL)
        side.grid(True, lw=0.4, alpha=0.5)
        self._ghost = self.animate(side.add_patch(Polygon(self._hull, closed=True, fill=False, ls="--",
                                                          edgecolor=REFERENCE, lw=1.2, zorder=2)))
        self._body = self.animate(side.add_patch(Polygon(self._hull, closed=True, facecolor="#f2c500",
                                                         edgecolor="k", lw=0.8, zorder=3)))
        trace = fig.add_axes((0.55, 0.40, 0.42, 0.50))
        trace.set_xlim(-WINDOW, 0.0)
        limit = float(cfg["reference"]["offset"]) + 1.5 * float(cfg["reference"]["amplitude"]) + 0.1
        trace.set_ylim(-np.degrees(limit), np.degrees(limit))
        trace.set_xlabel("time relative to now [s]", fontsize=SMALL, labelpad=1)
        trace.set_ylabel("pitch [deg]", fontsize=SMALL)
        trace.tick_params(labelsize=SMALL)
        trace.grid(True, lw=0.4, alpha=0.5)
        self._pitch = self.animate(trace.plot([], [], color=VEHICLE, lw=1.2, label="pitch")[0])
        self._ref = self.animate(trace.plot([], [], color=REFERENCE, lw=1.2, ls="--", label="reference")[0])
        trace.legend(loc="lower left", fontsize=SMALL - 1, ncol=2)
        self._readout = Readout(self, 0.925, [("t", "{:.2f}", 6, "s"), ("pitch", "{:+.2f}", 6, "deg"),
                                              ("ref", "{:+.2f}", 6, "deg"), ("error", "{:+.2f}", 6, "deg")])
        gauges = fig.add_axes((0.22, 0.07, 0.76, 0.2))
        self._gauges = DeadBandGauges(self, gauges, CHANNELS, 1.2 * float(cfg["action_scale"]))
        self.restart(cfg)

    def restart(self, config: dict[str, Any]) -> None:
        self._history.clear()
        dz = config["dead_zone"]
        nominal = " (nominal: each episode draws its own)" if dz.get("randomize") else ""
        self._gauges.set_band(dz["b_minus"], dz["b_plus"],
                              f"outline: commanded, fill: applied, shaded: dead band [b-, b+]{nominal}")

    def record(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        self._history.append((float(info["time"]), float(info["pitch"]), float(info["pitch_ref"])))

    def update(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        theta, theta_ref = float(info["pitch"]), float(info["pitch_ref"])
        self._body.set_xy(rotate(self._hull, -theta))
        self._ghost.set_xy(rotate(self._hull, -theta_ref))
        past = np.asarray(self._history)
        now = float(info["time"])
        self._pitch.set_data(past[:, 0] - now, np.degrees(past[:, 1]))
        self._ref.set_data(past[:, 0] - now, np.degrees(past[:, 2]))
        self._gauges.update(info["tau_command"], info["tau_applied"])
        self._readout.update(now, np.degrees(theta), np.degrees(theta_ref), np.degrees(theta_ref - theta))
