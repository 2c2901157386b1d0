"""Frames of ``ROVPositioning-v0``: a top view, the thrusters, a depth strip and the commands.

640 x 480 RGB. Left, the top view (north up, east right, equal scale, following the
vehicle): a schematic 0.8 m x 0.6 m hull at its pose, its path over the last 60 s,
the reference pose (green outline), the reference path behind, the observation's
preview points ahead (``observation.preview``) and the external horizontal force -d
(purple: the disturbance, plus a current's drag and a payload when on; length
logarithmic). The header's second line lists the realistic conditions that are on. Middle, the hull in its own frame, bow up, with the eight
thrusters: the four horizontal ones as arrows of the force each puts on the hull
along its line of action from ``thrusters.allocation`` (light: commanded u, dark:
applied thrust T; length logarithmic), the four vertical ones as circles (size: the
command, blue: thrust down, orange: up). A thruster inside its dead zone (command
nonzero, no thrust) is ringed in red. The horizontal thrusters sit at the point of
their line of action nearest the centre and the vertical ones on an inner square:
the allocation matrix fixes directions and moment arms, not positions. Right, the
depth and its reference over the last 10 s. Bottom, every thruster's command u
(outline) and thrust T (fill) on a symlog axis over its dead zone
[delta_l, delta_r] (shaded; with ``thrusters.dead_zone.randomize`` each episode draws
its own, so the band is the nominal one, while the red marks use the true one; a red
dot marks the label of a thruster inside its dead zone).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from auv_gym.render._canvas import (
    ALERT,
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
    in_dead_band,
    log_length,
    rotate,
)

# Hull outline in body axes (x forward, y starboard) [m].
HULL = np.array([[0.45, 0.0], [0.32, 0.3], [-0.35, 0.3], [-0.35, -0.3], [0.32, -0.3]])
MAP_HALF = 3.0  # half width of the top view [m]
DEPTH_HALF = 1.5  # half height of the depth strip [m]
STRIP_S = 10.0  # time shown by the depth strip [s]
ARROW = 0.3  # thruster arrow at full scale [m]


def world(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Body points (x fwd, y stbd) at ``pose`` as top-view plot coordinates (east, north)."""
    return rotate(points, pose[3])[:, ::-1] + (pose[1], pose[0])


def layout(allocation: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per thruster: horizontal or not, body position (x, y) and horizontal direction."""
    b = np.asarray(allocation, float)
    horizontal = np.hypot(b[0], b[1]) >= np.abs(b[2])
    norm = np.maximum(np.hypot(b[0], b[1]), 1e-12)
    direction = b[:2].T / norm[:, None]
    # Nearest point to the centre of the line of action p x d = N / |(X, Y)|: p = (N / |.|) (d_y, -d_x).
    position = (b[3] / norm)[:, None] * np.stack([direction[:, 1], -direction[:, 0]], 1)
    inner = np.array([[0.14, 0.14], [0.14, -0.14], [-0.14, 0.14], [-0.14, -0.14]])
    vertical = np.flatnonzero(~horizontal)
    position[vertical] = inner[np.arange(vertical.size) % 4]
    return horizontal, position, direction


class ROVRenderer(Renderer):
    """Renderer of :class:`auv_gym.envs.rov.ROVPositioningEnv` (see the module docstring)."""

    def __init__(self, env: Any) -> None:
        from matplotlib.patches import Polygon

        cfg = env.config
        super().__init__(env)
        self._preview = len(cfg["observation"]["preview"])
        self._horizontal, self._position, self._direction = layout(cfg["thrusters"]["allocation"])
        self._limit = 3.0 * max(float(cfg["action"]["thruster_scale"]), 20.0)
        self._history: deque[np.ndarray] = deque(maxlen=int(np.ceil(60.0 / env.control_dt)))
        self._strip = int(np.ceil(STRIP_S / env.control_dt))
        fig = self.figure
        self._readout = Readout(self, 0.925, [("t", "{:.2f}", 6, "s"), ("|e_xy|", "{:.3f}", 6, "m"),
                                              ("e_z", "{:+.3f}", 7, "m"), ("e_yaw", "{:+.1f}", 6, "deg"),
                                              ("in dead zone", "{:.0f}", 1, "of 8")])

        self._map = m = fig.add_axes((0.08, 0.37, 0.375, 0.50))
        m.set_aspect("equal")
        m.set_xlim(-MAP_HALF, MAP_HALF)
        m.set_ylim(-MAP_HALF, MAP_HALF)
        sensed = "; orange dashes: the measured pose" if cfg["sensing"]["enabled"] else ""
        m.set_title("top view (green dashes: the reference" + sensed + ")", fontsize=SMALL - 1, pad=2)
        m.set_xlabel("east y [m]", fontsize=SMALL, labelpad=1)
        m.set_ylabel("north x [m]", fontsize=SMALL, labelpad=1)
        m.tick_params(labelsize=SMALL)
        m.grid(True, lw=0.4, alpha=0.5)
        self._center = np.array([np.inf, np.inf])  # (east, north)
        self._trail = self.animate(m.plot([], [], color=VEHICLE, lw=1.0, alpha=0.7)[0])
        self._ref_trail = self.animate(m.plot([], [], color=REFERENCE, lw=1.0, ls="--")[0])
        self._ahead = self.animate(m.plot([], [], color=REFERENCE, lw=1.0, marker="o", ms=3)[0])
        self._ghost = self.animate(m.add_patch(Polygon(HULL, closed=True, fill=False, edgecolor=REFERENCE,
                                                       lw=1.2, ls="--", visible=False)))
        self._body = self.animate(m.add_patch(Polygon(HULL, closed=True, facecolor="#f2c500", edgecolor="k",
                                                      lw=0.8, zorder=3, visible=False)))
        self._external = self.arrows(m, 1, EXTERNAL, 2.0)
        # Under sensing: the hull where the controllers see it.
        self._measured = self.animate(m.add_patch(Polygon(HULL, closed=True, fill=False, edgecolor=MEASURED,
                                                          lw=1.0, ls="--", zorder=4, visible=False)))

        c = fig.add_axes((0.52, 0.44, 0.29, 0.387))
        c.set_aspect("equal")
        c.set_xlim(-0.75, 0.75)
        c.set_ylim(-0.75, 0.75)
        c.set_xticks([])
        c.set_yticks([])
        c.set_title("thrusters (body frame, bow up)", fontsize=SMALL, pad=2)
        c.add_patch(Polygon(HULL[:, ::-1], closed=True, facecolor="#fbeaa0", edgecolor="k", lw=0.8))
        plot_pos = self._position[:, ::-1]  # (stbd, fwd)
        for j, xy in enumerate(plot_pos):  # numbers outside the horizontal ones, above the vertical ones
            where = xy * 1.5 if self._horizontal[j] else xy + (0.0, 0.1)
            c.text(*where, str(j + 1), fontsize=SMALL, ha="center", va="center", color="#333333")
        legend = ("arrow: force on the hull, light commanded,\ndark applied; circle: vertical thrust, blue\n"
                  "down, orange up; red ring: in dead zone")
        fig.text(0.52, 0.43, legend, fontsize=SMALL - 1, va="top")
        h = np.flatnonzero(self._horizontal)
        self._h = h
        self._commanded = self.arrows(c, h.size, COMMAND, 5.0)
        self._applied = self.arrows(c, h.size, APPLIED, 2.0)
        for arrows in (self._commanded, self._applied):
            arrows.set_offsets(plot_pos[h])
        self._thrusters = self.animate(c.scatter(plot_pos[:, 0], plot_pos[:, 1], s=20, zorder=5,
                                                 marker="o", facecolors="#bbbbbb", edgecolors="k"))

        d = self._depth = fig.add_axes((0.87, 0.37, 0.07, 0.50))
        d.set_title("depth [m]", fontsize=SMALL, pad=2)
        d.set_xlim(-STRIP_S, 0.08 * STRIP_S)  # room for the marker at t = 0
        d.set_xticks([-STRIP_S, 0.0])
        d.set_xlabel("t [s]", fontsize=SMALL, labelpad=1)
        d.set_ylim(DEPTH_HALF, -DEPTH_HALF)
        d.yaxis.tick_right()
        d.tick_params(labelsize=SMALL - 1)
        d.grid(True, lw=0.4, alpha=0.5)
        self._depth_center = np.inf
        self._z_trail = self.animate(d.plot([], [], color=VEHICLE, lw=1.0)[0])
        self._z_ref = self.animate(d.plot([], [], color=REFERENCE, lw=1.0, ls="--")[0])
        self._z_now = self.animate(d.plot([], [], "o", color="#f2c500", mec="k", ms=5)[0])

        g = fig.add_axes((0.08, 0.07, 0.90, 0.18))
        labels = [f"T{j + 1}" for j in range(len(self._horizontal))]
        self._gauges = DeadBandGauges(self, g, labels, self._limit, vertical=True)
        self.restart(cfg)

    def restart(self, config: dict[str, Any]) -> None:
        self._history.clear()
        self._center[:] = np.inf  # recentre on the new episode
        self._depth_center = np.inf
        obs = config["observation"]
        self._scales = np.array([obs["position_scale"]] * 3 + [obs["yaw_scale"]], float)
        dz = config["thrusters"]["dead_zone"]
        on = 1.0 if dz["enabled"] else 0.0
        lo, hi = np.asarray(dz["delta_l"], float) * on, np.asarray(dz["delta_r"], float) * on
        nominal = " (nominal: drawn per episode)" if dz.get("randomize") else ""
        title = ("outline: command u, fill: thrust T, shaded: dead zone [delta_l, delta_r]"
                 f"{nominal}, red dot: inside it")
        self._gauges.set_band(lo, hi, title)

    def record(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        self._history.append(np.r_[info["time"], info["pose"], info["pose_ref"]])

    def update(self, obs: np.ndarray, info: dict[str, Any]) -> None:
        pose, ref = np.asarray(info["pose"], float), np.asarray(info["pose_ref"], float)
        past = np.asarray(self._history)
        self._trail.set_data(past[:, 2], past[:, 1])
        self._ref_trail.set_data(past[:, 6], past[:, 5])
        # Preview: body-frame pose errors at the look-ahead times, back to the world frame.
        errors = np.asarray(obs[12 : 12 + 4 * self._preview], float).reshape(-1, 4) * self._scales
        ahead = world(errors[:, :2], pose)
        self._ahead.set_data(np.r_[ref[1], ahead[:, 0]], np.r_[ref[0], ahead[:, 1]])
        self._body.set_xy(world(HULL, pose))
        # The external force -d (B.1: d enters as a load) in the horizontal plane, from the hull's centre.
        force = -np.asarray(info["disturbance"][:2], float)
        size = float(np.hypot(*force))
        arrow = force / size * log_length(size, self._limit, 4 * ARROW) if size > 0 else force
        east, north = rotate(arrow[None, :], pose[3])[0, ::-1]  # body (fwd, stbd) to the plot's (east, north)
        self._external.set_offsets([[pose[1], pose[0]]])
        self._external.set_UVC([east], [north])
        self._ghost.set_xy(world(HULL, ref))
        if "measured_state" in info:
            self._measured.set_xy(world(HULL, np.asarray(info["measured_state"][:4], float)))
        self._measured.set_visible("measured_state" in info)
        self._body.set_visible(True)
        self._ghost.set_visible(True)
        moved = False
        for k, values in ((0, [pose[1], ref[1], *ahead[:, 0]]), (1, [pose[0], ref[0], *ahead[:, 1]])):
            center = follow(self._center[k], MAP_HALF, values, margin=0.7)
            if center is not None:
                self._center[k] = center
                moved = True
        if moved:
            self._map.set_xlim(self._center[0] - MAP_HALF, self._center[0] + MAP_HALF)
            self._map.set_ylim(self._center[1] - MAP_HALF, self._center[1] + MAP_HALF)

        recent = past[-self._strip :]
        self._z_trail.set_data(recent[:, 0] - info["time"], recent[:, 3])
        self._z_ref.set_data(recent[:, 0] - info["time"], recent[:, 7])
        self._z_now.set_data([0.0], [pose[2]])
        depths = [pose[2], ref[2], *(pose[2] + errors[:, 2])]
        center = follow(self._depth_center, DEPTH_HALF, depths, margin=0.3)
        if center is not None:
            self._depth_center = center
            self._depth.set_ylim(center + DEPTH_HALF, center - DEPTH_HALF)
            moved = True
        if moved:
            self.invalidate()

        u, thrust = np.asarray(info["thrust_command"], float), np.asarray(info["thrust_applied"], float)
        h = self._h
        for arrows, value in ((self._commanded, u[h]), (self._applied, thrust[h])):
            vec = self._direction[h] * log_length(value, self._limit, ARROW)[:, None]
            arrows.set_UVC(vec[:, 1], vec[:, 0])
        band = in_dead_band(u, thrust)
        size = np.where(self._horizontal, 12.0, 15.0 + 25.0 * np.abs(log_length(u, self._limit, 4.0)))
        color = np.where(thrust > 0, "#3182bd", np.where(thrust < 0, "#fd8d3c", "#dddddd"))
        self._thrusters.set_sizes(size)
        self._thrusters.set_facecolors(np.where(self._horizontal, "#777777", color))
        self._thrusters.set_edgecolors(np.where(band, ALERT, "k"))
        self._thrusters.set_linewidths(np.where(band, 2.0, 0.6))
        self._gauges.update(u, thrust)
        e = np.r_[ref[:3] - pose[:3], (ref[3] - pose[3] + np.pi) % (2 * np.pi) - np.pi]
        self._readout.update(info["time"], np.hypot(e[0], e[1]), e[2], np.degrees(e[3]), band.sum())
