"""A pure-Python ``AUVDepth-v0`` look-alike (the benchmark's G4 baseline): the same
paper-scenario physics, observation layout and reward in plain Python floats."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class PythonDepthEnv(gym.Env):
    """Paper-scenario depth env written in Python (no NumPy in the physics loop)."""

    metadata = {"render_modes": []}

    def __init__(self, config: dict[str, Any]) -> None:
        self.cfg = config
        self.p = {k: v * config["uncertainty"]["scale"][k] for k, v in config["plant"].items() if k != "coriolis"}
        self.coriolis = bool(config["plant"]["coriolis"])
        p = self.p
        m11, m22, m23, m33 = p["mass"] - p["x_udot"], p["mass"] - p["z_wdot"], -p["z_qdot"], p["iy"] - p["m_qdot"]
        det = m22 * m33 - m23 * m23
        self.inv = (1.0 / m11, m33 / det, -m23 / det, m22 / det)
        self.dt = config["physics_dt"]
        self.substeps = int(round(config["control_dt"] / self.dt))
        n_obs = 9 + len(config["observation"]["preview"])
        clip = np.float32(config["observation"]["clip"])
        self.observation_space = spaces.Box(-clip, clip, (n_obs,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)

    def _deriv(self, s, f):
        p, (i11, i22, i23, i33) = self.p, self.inv
        _, _, th, u, w, q = s
        d1 = -p["x_uu"] * abs(u) * u
        d2 = -p["z_ww"] * abs(w) * w - p["z_qq"] * abs(q) * q - p["z_uw"] * u * w - p["z_uq"] * u * q
        d3 = -p["m_ww"] * abs(w) * w - p["m_qq"] * abs(q) * q - p["m_uw"] * u * w - p["m_uq"] * u * q
        r1, r2, r3 = f[0] - d1, f[1] - d2, f[2] - d3
        if self.coriolis:
            r1 += (p["x_wq"] - p["mass"]) * w * q + p["x_qq"] * q * q
            r2 += p["mass"] * u * q
        c, sn = math.cos(th), math.sin(th)
        return (u * c + w * sn, -u * sn + w * c, q, i11 * r1, i22 * r2 + i23 * r3, i23 * r2 + i33 * r3)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        i = self.cfg["initial"]
        self.s = (0.0, self.cfg["reference"]["depth"] + i["depth_offset"], i["pitch"], i["surge"], i["heave"], i["pitch_rate"])
        self.k = 0
        self.prev = (0.0, 0.0, 0.0)
        return self._obs(), {}

    def _obs(self):
        o, s = self.cfg["observation"], self.s
        z_ref = self.cfg["reference"]["depth"]
        zdot = -s[3] * math.sin(s[2]) + s[4] * math.cos(s[2])
        e = (z_ref - s[1]) / o["depth_scale"]
        vals = [e, -zdot / o["depth_rate_scale"], s[2] / o["pitch_scale"], s[5] / o["pitch_rate_scale"],
                (s[3] - self.cfg["reference"]["surge_speed"]) / o["surge_scale"], s[4] / o["heave_scale"]]
        vals += [e] * len(o["preview"]) + list(self.prev)
        c = o["clip"]
        return np.array([min(max(v, -c), c) for v in vals], dtype=np.float32)

    def step(self, action):
        a = [min(max(float(x), -1.0), 1.0) for x in action]
        dz = self.cfg["dead_zone"]
        tau = [a[i] * self.cfg["action"]["scale"][i] for i in range(3)]
        applied = [t - min(max(t, dz["b_minus"][i]), dz["b_plus"][i]) for i, t in enumerate(tau)]
        d = self.cfg["disturbance"]
        h, s = self.dt, self.s
        for _ in range(self.substeps):
            t = self.k * h
            f = [applied[i] + d["amplitude"][i] * math.sin(d["frequency"] * t + d["phase"][i]) for i in range(3)]
            k1 = self._deriv(s, f)
            k2 = self._deriv([x + 0.5 * h * k for x, k in zip(s, k1)], f)
            k3 = self._deriv([x + 0.5 * h * k for x, k in zip(s, k2)], f)
            k4 = self._deriv([x + h * k for x, k in zip(s, k3)], f)
            s = [x + h / 6.0 * (p1 + 2 * p2 + 2 * p3 + p4) for x, p1, p2, p3, p4 in zip(s, k1, k2, k3, k4)]
            self.k += 1
        self.s = s
        r = self.cfg["reward"]
        z_ref = self.cfg["reference"]["depth"]
        e = z_ref - s[1]
        reward = 1.0 - r["depth_weight"] * min(abs(e) / r["depth_scale"], 1.0)
        reward -= r["precision_weight"] * (1.0 - math.exp(-((e / r["precision_scale"]) ** 2)))
        reward -= r["pitch_weight"] * min(abs(s[2]) / r["pitch_scale"], 1.0)
        reward -= r["surge_weight"] * min(abs(s[3] - self.cfg["reference"]["surge_speed"]) / r["surge_scale"], 1.0)
        reward -= r["effort_weight"] * sum(x * x for x in a) / 3.0
        reward -= r["rate_weight"] * sum((x - y) ** 2 for x, y in zip(a, self.prev)) / 12.0
        self.prev = tuple(a)
        truncated = self.k * h >= self.cfg["episode_time"] - 1e-9
        info = {"time": self.k * h, "depth": s[1], "state": np.array(s)}
        return self._obs(), reward, False, truncated, info


class NoopEnv(gym.Env):
    """Does nothing, with the spaces of ``AUVDepth-v0``: the Python floor of G3."""

    metadata = {"render_modes": []}

    def __init__(self, obs_dim: int = 12) -> None:
        self.observation_space = spaces.Box(-5.0, 5.0, (obs_dim,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self._obs = np.zeros(obs_dim, dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self._obs.copy(), {}

    def step(self, action):
        return self._obs.copy(), 0.0, False, False, {}
