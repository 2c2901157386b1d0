"""Independent NumPy reference of the AUVDepth-v0 plant (REMUS, vertical plane).

Written from ``EQUATIONS.md`` parts A.1-A.3 and the environment's documented
semantics only, independently of the Rust code under ``rust/``, so that the Rust
trajectory can be checked against a second implementation.

State ``s = [x, z, theta, u, w, q]`` (NED, z down, pitch nose-up), ``v = [u, w, q]``::

    eta' = J(theta) v:  x' = u cos(theta) + w sin(theta)
                        z' = -u sin(theta) + w cos(theta)
                        theta' = q
    M v' = tau_applied + tau_d - D(v) v + c(v)

    M = [[m - X_udot, 0, 0], [0, m - Z_wdot, -Z_qdot], [0, -Z_qdot, I_y - M_qdot]]   (M_wdot = Z_qdot)
    D(v) v = [-X_uu|u|u,
              -Z_ww|w|w - Z_qq|q|q - Z_uw u w - Z_uq u q,
              -M_ww|w|w - M_qq|q|q - M_uw u w - M_uq u q]
    c(v) = [(X_wq - m) w q + X_qq q^2, m u q, 0]     (only when plant.coriolis)

The simulated coefficients are ``plant[name] * uncertainty.scale[name]``. Each agent
step holds ``tau_applied`` (action clipped to [-1, 1], times ``action.scale``,
optionally saturated, then the dead zone ``tau - clip(tau, b-, b+)``) over
``control_dt / physics_dt`` classical RK4 steps; the disturbance is evaluated at the
start time ``k * physics_dt`` of physics step ``k`` and held through the RK4 stages.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

COEFFICIENTS = (
    "mass", "iy", "x_udot", "z_wdot", "z_qdot", "m_qdot", "x_uu", "z_ww", "z_qq",
    "z_uw", "z_uq", "m_ww", "m_qq", "m_uw", "m_uq", "x_wq", "x_qq",
)  # fmt: skip


@dataclass(frozen=True)
class Plant:
    """Plant coefficients (already multiplied by the uncertainty scales)."""

    mass: float
    iy: float
    x_udot: float
    z_wdot: float
    z_qdot: float
    m_qdot: float
    x_uu: float
    z_ww: float
    z_qq: float
    z_uw: float
    z_uq: float
    m_ww: float
    m_qq: float
    m_uw: float
    m_uq: float
    x_wq: float
    x_qq: float
    coriolis: bool = True

    @classmethod
    def from_config(cls, config: dict[str, Any]) -> Plant:
        plant, scale = config["plant"], config["uncertainty"]["scale"]
        values = {name: float(plant[name]) * float(scale[name]) for name in COEFFICIENTS}
        return cls(**values, coriolis=bool(plant["coriolis"]))

    def mass_matrix(self) -> np.ndarray:
        m = self.mass
        return np.array(
            [
                [m - self.x_udot, 0.0, 0.0],
                [0.0, m - self.z_wdot, -self.z_qdot],
                [0.0, -self.z_qdot, self.iy - self.m_qdot],
            ]
        )

    def damping_force(self, v: np.ndarray) -> np.ndarray:
        """D(v) v (a resistive force, subtracted in the dynamics)."""
        u, w, q = v
        return np.array(
            [
                -self.x_uu * abs(u) * u,
                -self.z_ww * abs(w) * w - self.z_qq * abs(q) * q - self.z_uw * u * w - self.z_uq * u * q,
                -self.m_ww * abs(w) * w - self.m_qq * abs(q) * q - self.m_uw * u * w - self.m_uq * u * q,
            ]
        )

    def coriolis_force(self, v: np.ndarray) -> np.ndarray:
        """c(v), the rigid-body Coriolis terms the design model drops (zero when off)."""
        if not self.coriolis:
            return np.zeros(3)
        u, w, q = v
        m = self.mass
        return np.array([(self.x_wq - m) * w * q + self.x_qq * q * q, m * u * q, 0.0])

    def derivative(self, s: np.ndarray, force: np.ndarray) -> np.ndarray:
        """ds/dt for the total external force ``force = tau_applied + tau_d``."""
        theta = s[2]
        v = s[3:6]
        u, w, q = v
        c, sn = np.cos(theta), np.sin(theta)
        eta_dot = np.array([u * c + w * sn, -u * sn + w * c, q])
        v_dot = np.linalg.solve(self.mass_matrix(), force - self.damping_force(v) + self.coriolis_force(v))
        return np.concatenate([eta_dot, v_dot])

    def rk4_step(self, s: np.ndarray, force: np.ndarray, h: float) -> np.ndarray:
        """One classical RK4 step with ``force`` held constant."""
        k1 = self.derivative(s, force)
        k2 = self.derivative(s + 0.5 * h * k1, force)
        k3 = self.derivative(s + 0.5 * h * k2, force)
        k4 = self.derivative(s + h * k3, force)
        return s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def kinetic_energy(self, s: np.ndarray) -> float:
        v = np.asarray(s)[3:6]
        return 0.5 * float(v @ self.mass_matrix() @ v)


def dead_zone(tau: np.ndarray, b_minus: np.ndarray, b_plus: np.ndarray) -> np.ndarray:
    """Unit-slope asymmetric dead zone, ``tau - clip(tau, b-, b+)``."""
    tau = np.asarray(tau, dtype=float)
    return tau - np.clip(tau, b_minus, b_plus)


def applied_force(config: dict[str, Any], action: np.ndarray) -> np.ndarray:
    """tau_applied for a normalized action: clip, scale, saturate (optional), dead zone."""
    tau = np.clip(np.asarray(action, dtype=float), -1.0, 1.0) * np.asarray(config["action"]["scale"], float)
    sat = config["saturation"]
    if sat["enabled"]:
        limit = np.asarray(sat["limit"], dtype=float)
        tau = np.clip(tau, -limit, limit)
    dz = config["dead_zone"]
    return dead_zone(tau, np.asarray(dz["b_minus"], float), np.asarray(dz["b_plus"], float))


def disturbance(config: dict[str, Any], t: float) -> np.ndarray:
    """tau_d(t) for the deterministic kinds ("none", "sinusoid")."""
    d = config["disturbance"]
    if d["kind"] == "none":
        return np.zeros(3)
    if d["kind"] == "sinusoid":
        amp = np.asarray(d["amplitude"], dtype=float)
        phase = np.asarray(d["phase"], dtype=float)
        return amp * np.sin(float(d["frequency"]) * t + phase)
    raise ValueError(f"reference implements only 'none' and 'sinusoid', not {d['kind']!r}")


def simulate(config: dict[str, Any], s0: np.ndarray, actions: np.ndarray) -> dict[str, np.ndarray]:
    """Roll the plant out open loop from ``s0`` at time 0.

    Returns ``state`` (N, 6) after each agent step, ``tau_applied`` (N, 3),
    ``disturbance`` (N, 3, the mean over the physics steps of each agent step)
    and ``time`` (N,).
    """
    plant = Plant.from_config(config)
    dt = float(config["physics_dt"])
    n_sub = int(round(float(config["control_dt"]) / dt))
    s = np.array(s0, dtype=float)
    k = 0
    states, taus, dists, times = [], [], [], []
    for action in np.asarray(actions, dtype=float):
        tau = applied_force(config, action)
        d_sum = np.zeros(3)
        for _ in range(n_sub):
            tau_d = disturbance(config, k * dt)
            d_sum += tau_d
            s = plant.rk4_step(s, tau + tau_d, dt)
            k += 1
        states.append(s.copy())
        taus.append(tau)
        dists.append(d_sum / n_sub)
        times.append(k * dt)
    return {
        "state": np.array(states),
        "tau_applied": np.array(taus),
        "disturbance": np.array(dists),
        "time": np.array(times),
    }
