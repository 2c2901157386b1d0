"""Control-engineering metrics of a tracking run, shared by the paper
reproductions and the policy comparison.

Every integral is a rectangle sum over the samples (each sample closes a step of
length ``dt``), the rule the Rust check example uses too.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class TrackingMetrics:
    """Depth-tracking quality; errors are z_d - z in metres."""

    iae: float
    """Integral of |e| [m s]."""
    ise: float
    """Integral of e^2 [m^2 s]."""
    itae: float
    """Integral of t |e| [m s^2]."""
    rmse: float
    """Root-mean-square error [m]."""
    max_steady_error: float
    """max |e| over the steady window [m]."""
    settling_time: float
    """Last time |e| leaves the band (``band`` times the initial error, or ``band_floor``) [s]; NaN if it never settles."""
    overshoot: float
    """Largest excursion past the reference, opposite the initial error, as a percentage of the initial error."""

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class ControlMetrics:
    """Actuator usage."""

    effort: float
    """Integral of |tau|^2 [N^2 s]."""
    total_variation: float
    """sum_k |tau_k - tau_{k-1}|_1 over the samples, the first jump from rest excluded [N]."""
    dead_band_fraction: float
    """Share of samples and channels whose command sits inside the dead band."""
    saturation_fraction: float
    """Share of samples and channels at the saturation limit (0 without limits)."""

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def tracking_metrics(
    time: np.ndarray,
    error: np.ndarray,
    dt: float,
    steady_window: tuple[float, float] = (10.0, 20.0),
    band: float = 0.02,
    band_floor: float = 1e-3,
) -> TrackingMetrics:
    """Metrics of the error series ``error`` sampled at ``time`` every ``dt``."""
    t = np.asarray(time, dtype=np.float64)
    e = np.asarray(error, dtype=np.float64)
    a = np.abs(e)
    window = (t >= steady_window[0]) & (t <= steady_window[1])
    e0 = float(e[0]) if e.size else 0.0
    tol = max(band * abs(e0), band_floor)
    outside = np.flatnonzero(a > tol)
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == e.size - 1:
        settling = float("nan")
    else:
        settling = float(t[outside[-1] + 1])
    past = -np.sign(e0) * e if e0 != 0.0 else np.zeros_like(e)
    overshoot = float(max(past.max(initial=0.0), 0.0) / abs(e0) * 100.0) if e0 != 0.0 else 0.0
    return TrackingMetrics(
        iae=float(a.sum() * dt),
        ise=float((e * e).sum() * dt),
        itae=float((t * a).sum() * dt),
        rmse=float(np.sqrt(np.mean(e * e))) if e.size else 0.0,
        max_steady_error=float(a[window].max()) if window.any() else float("nan"),
        settling_time=settling,
        overshoot=overshoot,
    )


def control_metrics(
    tau: np.ndarray,
    dt: float,
    b_minus: np.ndarray,
    b_plus: np.ndarray,
    limit: np.ndarray | None = None,
) -> ControlMetrics:
    """Metrics of the command series ``tau`` (shape (n, 3))."""
    tau = np.asarray(tau, dtype=np.float64)
    in_band = (tau > np.asarray(b_minus)) & (tau < np.asarray(b_plus))
    saturated = np.zeros_like(in_band) if limit is None else np.abs(tau) >= np.asarray(limit) * (1 - 1e-12)
    return ControlMetrics(
        effort=float((tau * tau).sum() * dt),
        total_variation=float(np.abs(np.diff(tau, axis=0)).sum()),
        dead_band_fraction=float(in_band.mean()) if tau.size else 0.0,
        saturation_fraction=float(saturated.mean()) if tau.size else 0.0,
    )
