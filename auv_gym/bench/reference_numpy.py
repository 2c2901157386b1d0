"""A batched NumPy implementation of the same REMUS physics as the Rust core (the
benchmark's G1 baseline): N vehicles, RK4 at the physics step, dead zone and the
sinusoidal disturbance, vectorized over the batch. Written from EQUATIONS.md A.1-A.3.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class NumpyRemusBatch:
    """N copies of the plant described by a resolved ``AUVDepth-v0`` config."""

    def __init__(self, config: dict[str, Any], num_envs: int) -> None:
        p = {k: v * config["uncertainty"]["scale"][k] for k, v in config["plant"].items() if k != "coriolis"}
        self.p = p
        self.coriolis = bool(config["plant"]["coriolis"])
        mass = np.array(
            [
                [p["mass"] - p["x_udot"], 0.0, 0.0],
                [0.0, p["mass"] - p["z_wdot"], -p["z_qdot"]],
                [0.0, -p["z_qdot"], p["iy"] - p["m_qdot"]],
            ]
        )
        self.mass_inv = np.linalg.inv(mass)
        self.dt = float(config["physics_dt"])
        self.substeps = int(round(config["control_dt"] / self.dt))
        self.scale = np.array(config["action"]["scale"], dtype=np.float64)
        self.b_minus = np.array(config["dead_zone"]["b_minus"], dtype=np.float64)
        self.b_plus = np.array(config["dead_zone"]["b_plus"], dtype=np.float64)
        d = config["disturbance"]
        self.amp = np.array(d["amplitude"], dtype=np.float64) if d["kind"] == "sinusoid" else np.zeros(3)
        self.freq = float(d["frequency"])
        self.phase = np.array(d["phase"], dtype=np.float64)
        init = config["initial"]
        self.state = np.tile(
            [0.0, config["reference"]["depth"] + init["depth_offset"], init["pitch"], init["surge"], init["heave"], init["pitch_rate"]],
            (num_envs, 1),
        ).astype(np.float64)
        self.steps = 0

    def derivative(self, s: np.ndarray, force: np.ndarray) -> np.ndarray:
        p = self.p
        th, u, w, q = s[:, 2], s[:, 3], s[:, 4], s[:, 5]
        c, sn = np.cos(th), np.sin(th)
        damping = np.stack(
            [
                -p["x_uu"] * np.abs(u) * u,
                -p["z_ww"] * np.abs(w) * w - p["z_qq"] * np.abs(q) * q - p["z_uw"] * u * w - p["z_uq"] * u * q,
                -p["m_ww"] * np.abs(w) * w - p["m_qq"] * np.abs(q) * q - p["m_uw"] * u * w - p["m_uq"] * u * q,
            ],
            axis=1,
        )
        rhs = force - damping
        if self.coriolis:
            rhs[:, 0] += (p["x_wq"] - p["mass"]) * w * q + p["x_qq"] * q * q
            rhs[:, 1] += p["mass"] * u * q
        acc = rhs @ self.mass_inv.T
        return np.stack([u * c + w * sn, -u * sn + w * c, q, acc[:, 0], acc[:, 1], acc[:, 2]], axis=1)

    def step(self, actions: np.ndarray) -> np.ndarray:
        """One agent step for every vehicle; returns the new states."""
        tau = np.clip(actions, -1.0, 1.0) * self.scale
        applied = tau - np.clip(tau, self.b_minus, self.b_plus)
        h = self.dt
        s = self.state
        for _ in range(self.substeps):
            force = applied + self.amp * np.sin(self.freq * (self.steps * h) + self.phase)
            k1 = self.derivative(s, force)
            k2 = self.derivative(s + 0.5 * h * k1, force)
            k3 = self.derivative(s + 0.5 * h * k2, force)
            k4 = self.derivative(s + h * k3, force)
            s = s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            self.steps += 1
        self.state = s
        return s
