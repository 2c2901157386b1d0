"""Frames of ``AUVDepth-v0``: a side view of the REMUS AUV and its generalized forces.

640 x 480 RGB. Top: the vertical plane around the vehicle at equal scale, the
along-track axis relative to the vehicle (behind < 0 < ahead), depth down. The hull
(1.6 m, to scale) sits at its depth and pitch; behind it its path (grey) and the
depth reference (green dashed) from the renderer's own history; ahead the reference
preview of the observation, :math:`z_d(t + h_k)` at ``observation.preview`` placed at
the distance the vehicle covers in :math:`h_k` at its current speed. Arrows at the
hull: the commanded (light) and applied (dark) surge and heave forces along the body
axes, length logarithmic in the force (1 N and 200 N both visible), and the external
force (purple: the disturbance, plus the waves, the current's drag and a payload change
when they are on); the pitch moment tau3 is shown in the gauges only. The header's
second line lists the realistic conditions that are on.

Bottom: the three channels tau1..tau3 on a symlog axis, commanded (outline) vs applied
after saturation and dead zone (fill), over the dead band [b-, b+] of ``dead_zone``
(shaded). A channel whose command is nonzero while nothing is applied is inside its
dead band: a red dot marks its label. With ``dead_zone.randomize`` (the randomized
scenario) each episode draws its own break points around the configured ones, so the
shaded band is the nominal one; the red dots always use the episode's true band.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from auv_gym.render._canvas import (
    APPLIED,
    COMMAND,
    EXTERNAL,
    MEASURED,
    REFERENCE,
    SMALL,
    VEHICLE,
    DeadBandGauges,
    Readout,
    Renderer,
    follow,
    log_length,
    rotate,
)

LENGTH, RADIUS = 1.6, 0.095  # REMUS 100 hull [m]
BEHIND = 6.0  # track drawn behind the vehicle [m]
ARROW = 1.6  # arrow length at full action scale [m]
CHANNELS = ("surge tau1 [N]", "heave tau2 [N]", "pitch tau3 [N m]")


def hull() -> np.ndarray:
    """Side outline in body axes (x forward, z down): elliptic nose, cylinder, tapered tail."""
    x = np.linspace(-LENGTH / 2, LENGTH / 2, 41)
    nose, tail = LENGTH / 2 - 0.2, -LENGTH / 2 + 0.55
    r = np.full_like(x, RADIUS)
    front = x > nose
    r[front] = RADIUS * np.sqrt(np.clip(1 - ((x[front] - nose) / 0.2) ** 2, 0, 1))
    back = x < tail
    r[back] = RADIUS * (0.15 + 0.85 * (1 - ((tail - x[back]) / 0.55) ** 2))
    return np.concatenate([np.stack([x, -r], 1), np.stack([x[::-1], r[::-1]], 1)])


class AUVRenderer(Renderer):
    """Renderer of :class:`auv_gym.envs.depth.AUVDepthEnv` (see the module docstring)."""

    def __init__(self, env: Any) -> None:
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch, Polygon

        cfg = env.config
        super().__init__(env)
        self._hull = hull()
        self._history: deque[tuple[float, float, float]] = deque(maxlen=int(np.ceil(30.0 / env.control_dt)))
        preview = max(cfg["observation"]["preview"], default=1.0)
        ahead = 1.0 + float(cfg["reference"]["surge_speed"]) * preview
        fig = self.figure
        box = (0.09, 0.40, 0.89, 0.50)
        self._ax = ax = fig.add_axes(box)
        # Equal scale: the depth span follows from the axes' shape in pixels.
        self._half = 0.5 * (BEHIND + ahead) * (box[3] * fig.bbox.height) / (box[2] * fig.bbox.width)
        self._center = 0.0
        ax.set_xlim(-BEHIND, ahead)
        ax.set_ylim(self._half, -self._half)
        ax.set_xlabel("along-track distance from the vehicle [m]", fontsize=SMALL, labelpad=1)
        ax.set_ylabel("depth [m]", fontsize=SMALL)
        ax.tick_params(labelsize=SMALL)
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.axvline(0.0, color="k", lw=0.4, alpha=0.4)
        self._trail = self.animate(ax.plot([], [], color=VEHICLE, lw=1.0, alpha=0.7)[0])
        self._ref_behind = self.animate(ax.plot([], [], color=REFERENCE, lw=1.2, ls="--")[0])
        self._ref_ahead = self.animate(ax.plot([], [], color=REFERENCE, lw=1.2, marker="o", ms=3.5)[0])
        self._body = self.animate(ax.add_patch(Polygon(self._hull, closed=True, facecolor="#f2c500",
                                                       edgecolor="k", lw=0.8, zorder=3, visible=False)))
        self._measured = self.animate(ax.add_patch(Polygon(self._hull, closed=True, fill=False, edgecolor=MEASURED,
                                                           lw=1.0, ls="--", zorder=4, visible=False)))
        self._commanded = self.arrows(ax, 2, COMMAND, 5.0)
        self._applied = self.arrows(ax, 2, APPLIED, 2.0)
        self._external = self.arrows(ax, 1, EXTERNAL, 2.0)
        handles = [
            Line2D([], [], color=VEHICLE, lw=1.0, label="path"),
            Line2D([], [], color=REFERENCE, lw=1.2, ls="--", marker="o", ms=3,
                   label="reference (preview ahead)"),
            Patch(color=COMMAND, label="commanded force"),
            Patch(color=APPLIED, label="applied force"),
            Patch(color=EXTERNAL, label="external force"),
        ]
        if cfg["sensing"]["enabled"]:
            handles.append(Line2D([], [], color=MEASURED, lw=1.0, ls="--", label="measured"))
        ax.legend(handles=handles, loc="lower left", fontsize=SMALL - 1, ncol=5, framealpha=0.8,
                  handlelength=1.5, columnspacing=1.0)
        self._readout = Readout(self, 0.925, [("t", "{:.2f}", 6, "s"), ("depth", "{:+.3f}", 7, "m"),
                                              ("ref", "{:+.3f}", 7, "m"), ("error", "{:+.1f}", 7, "mm"),
                                              ("pitch", "{:+.1f}", 5, "deg")])

        gauges = fig.add_axes((0.22, 0.07, 0.76, 0.2))
        self._gauges = DeadBandGauges(self, gauges, CHANNELS, 1.2 * max(cfg["action"]["scale"]))
        self.restart(cfg)

    def restart(self, config: dict[str, Any]) -> None:
        self._history.clear()
        self._center = np.inf  # recentre on the new episode
        self._preview = np.asarray(config["observation"]["preview"], float)
        self._depth_scale = float(config["observation"]["depth_scale"])
        self._scale = np.asarray(config["action"]["scale"], float)
        dz = config["dead_zone"]
        nominal = " (nominal: each episode draws its own)" if dz.get("randomize") else ""
        title = f"outline: commanded, fill: applied, shaded: dead band [b-, b+]{nominal}, red dot: inside it"
        self._gauges.set_band(dz["b_minus"], dz["b_plus"], title)

    def record(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        self._history.append((float(info["state"][0]), float(info["depth"]), float(info["depth_ref"])))

    def update(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        x, z, theta, u, w = (float(v) for v in info["state"][:5])
        z_ref = float(info["depth_ref"])
        past = np.asarray(self._history)
        self._trail.set_data(past[:, 0] - x, past[:, 1])
        self._ref_behind.set_data(past[:, 0] - x, past[:, 2])
        speed = u * np.cos(theta) + w * np.sin(theta)  # dx/dt
        p = len(self._preview)
        ahead_z = z + np.asarray(obs[6 : 6 + p], float) * self._depth_scale
        self._ref_ahead.set_data(np.r_[0.0, speed * self._preview], np.r_[z_ref, ahead_z])
        # Body (x forward, z down) to the plot's (along-track, depth): a rotation by -theta.
        self._body.set_xy(rotate(self._hull, -theta) + (0.0, z))
        self._body.set_visible(True)
        if "measured_state" in info:  # sensing: the hull where the controllers see it
            xm, zm, theta_m = (float(v) for v in info["measured_state"][:3])
            self._measured.set_xy(rotate(self._hull, -theta_m) + (xm - x, zm))
        self._measured.set_visible("measured_state" in info)
        axes = rotate(np.eye(2), -theta)  # rows: the body x and z axes in the plot
        for arrows, tau in ((self._commanded, info["tau_command"]), (self._applied, info["tau_applied"])):
            length = log_length(tau[:2], self._scale[:2], ARROW)
            arrows.set_offsets(np.array([[0.0, z], [0.0, z]]))
            arrows.set_UVC(*(axes * length[:, None]).T)
        # The external force as one arrow: its direction in the plot, its length logarithmic in its size.
        force = axes.T @ np.asarray(info["disturbance"][:2], float)
        size = float(np.hypot(*force))
        arrow = force / size * log_length(size, max(self._scale[:2]), ARROW) if size > 0 else force
        self._external.set_offsets(np.array([[0.0, z]]))
        self._external.set_UVC([arrow[0]], [arrow[1]])
        center = follow(self._center, self._half, [z, z_ref, *ahead_z], margin=0.6)
        if center is not None:
            self._center = center
            self._ax.set_ylim(center + self._half, center - self._half)
            self.invalidate()
        self._gauges.update(info["tau_command"], info["tau_applied"])
        self._readout.update(info["time"], z, z_ref, 1e3 * (z_ref - z), np.degrees(theta))
