"""Figures of the Paper A reproduction, laid out like the paper's Figures 5-8."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from auv_gym.baselines import PAPER_A_LABELS


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def example_figure(run: dict[str, np.ndarray], k: int, name: str, path: Path) -> None:
    """(a) depth response, (b) tau1..tau3, then y_f and/or tau_f when the example has them."""
    plt = _pyplot()
    has_aftc = "aftc" in name
    has_dzc = "dzc" in name
    panels = 2 + int(has_aftc) + int(has_dzc)
    fig, axes = plt.subplots(panels, 1, figsize=(7.5, 2.3 * panels + 0.6), sharex=True)
    t = run["time"]
    ax = axes[0]
    ax.plot(t, run["depth"], label="z")
    ax.plot(t, run["depth_ref"], "--", label="$z_d$")
    ax.set_ylabel("depth [m]")
    ax.invert_yaxis()
    ax.legend(loc="upper right")
    ax.set_title("(a) depth response")
    ax = axes[1]
    for i, unit in enumerate(["N", "N", "N m"]):
        ax.plot(t, run[f"tau{i + 1}"], lw=0.8, label=f"$\\tau_{i + 1}$ [{unit}]")
    ax.set_ylabel("command")
    ax.set_yscale("symlog", linthresh=10.0)
    ax.legend(loc="upper right", ncol=3)
    ax.set_title("(b) control input (symmetric log scale)")
    row = 2
    letter = "c"
    if has_aftc:
        ax = axes[row]
        ax.plot(t, run["y_f"])
        ax.set_ylabel("$y_f$ [m]")
        ax.set_title(f"({letter}) trajectory compensator output")
        row += 1
        letter = "d"
    if has_dzc:
        ax = axes[row]
        for i in range(3):
            ax.plot(t, run[f"tau_f{i + 1}"], lw=0.8, label=f"$\\tau_{{f{i + 1}}}$")
        ax.set_ylabel("$\\tau_f$")
        ax.legend(loc="upper right", ncol=3)
        ax.set_title(f"({letter}) dead-zone compensation")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"Paper A, {PAPER_A_LABELS[name]} (Fig. {k + 4} layout)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def comparison_figure(runs: dict[str, dict[str, np.ndarray]], path: Path) -> None:
    """Depth error of all four examples, full run and steady state."""
    plt = _pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.6))
    for name, run in runs.items():
        e = run["depth_ref"] - run["depth"]
        a.plot(run["time"], e, label=PAPER_A_LABELS[name])
        late = run["time"] >= run["time"][-1] / 2
        b.plot(run["time"][late], e[late] * 1e3, lw=0.9)
    a.set_xlabel("time [s]")
    a.set_ylabel("$z_d - z$ [m]")
    a.set_title("depth error")
    a.legend()
    b.set_xlabel("time [s]")
    b.set_ylabel("$z_d - z$ [mm]")
    b.set_title("steady state (second half)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
