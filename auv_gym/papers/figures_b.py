"""Figures of the Paper B reproduction, laid out like the paper's Figures 4-6."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from auv_gym.baselines import PAPER_B_LABELS
from auv_gym.papers.figures_a import _pyplot

UNITS = {"x": "m", "y": "m", "z": "m", "psi": "rad"}


def pose_figure(runs: dict[str, dict[str, np.ndarray]], path: Path, title: str) -> None:
    """Left column: pose responses per axis with the reference; right: the control signals."""
    plt = _pyplot()
    fig, axes = plt.subplots(4, 2, figsize=(11, 9), sharex=True)
    for row, axis in enumerate(("x", "y", "z", "psi")):
        ref_drawn = False
        for name, run in runs.items():
            t = run["time"]
            if not ref_drawn:
                axes[row, 0].plot(t, run[f"{axis}_ref"], "k--", lw=1, label="reference")
                ref_drawn = True
            axes[row, 0].plot(t, run[axis], lw=1.1, label=PAPER_B_LABELS[name])
            axes[row, 1].plot(t, run[f"base_{axis}"], lw=0.7, label=PAPER_B_LABELS[name])
        axes[row, 0].set_ylabel(f"{axis} [{UNITS[axis]}]")
        axes[row, 1].set_ylabel(f"$\\bar\\tau_{{{axis}}}$ [{'N m' if axis == 'psi' else 'N'}]")
    axes[0, 0].legend(fontsize=8)
    axes[0, 1].legend(fontsize=8)
    axes[0, 0].set_title("pose responses")
    axes[0, 1].set_title("control signals (controller output, inertial frame)")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"Paper B, {title}")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def xy_figure(runs: dict[str, dict[str, np.ndarray]], path: Path) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 5.5))
    first = next(iter(runs.values()))
    ax.plot(first["x_ref"], first["y_ref"], "k--", lw=1, label="reference")
    for name, run in runs.items():
        ax.plot(run["x"], run["y"], lw=1.1, label=PAPER_B_LABELS[name])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    ax.set_title("Case 2: path in the horizontal plane")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def yaw_figure(runs: dict[str, dict[str, np.ndarray]], path: Path, phi: float) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 3.8))
    t = next(iter(runs.values()))["time"]
    ax.fill_between(t, -phi, phi, color="0.9", label=f"boundary layer ±φ = ±{phi}")
    for name, run in runs.items():
        e = (run["psi"] - run["psi_ref"] + np.pi) % (2 * np.pi) - np.pi
        ax.plot(run["time"], e, lw=0.9, label=PAPER_B_LABELS[name])
    ax.set_ylim(-3 * phi, 3 * phi)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("$\\psi - \\psi_d$ [rad]")
    ax.set_title("Case 2: yaw error (clipped to ±3φ)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
