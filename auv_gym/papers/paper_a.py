"""Paper A, Examples 1-4 on the paper scenario: CSV series, figures laid out like
the paper's Figures 5-8, ``metrics.json`` and a markdown table."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.baselines import PAPER_A_CONTROLLERS, PAPER_A_LABELS, simulate_base
from auv_gym.metrics import control_metrics, tracking_metrics

WIDE_DEAD_ZONE = {"b_minus": [-6.0, -6.0, -2.5], "b_plus": [5.0, 5.0, 2.0]}
NARROW_DEAD_ZONE = {"b_minus": [-2.5, -2.5, -1.2], "b_plus": [2.0, 2.0, 1.0]}

CSV_COLUMNS = (
    "time x depth depth_ref pitch u w q tau1 tau2 tau3 tau_applied1 tau_applied2 tau_applied3 "
    "tau_ct1 tau_ct2 tau_ct3 y_f tau_f1 tau_f2 tau_f3 b_minus_hat1 b_minus_hat2 b_minus_hat3 "
    "b_plus_hat1 b_plus_hat2 b_plus_hat3 disturbance1 disturbance2 disturbance3"
).split()


def run_examples(
    kappa: float | None = None, dead_zone: str = "narrow", duration: float = 20.0
) -> dict[str, dict[str, np.ndarray]]:
    """The four controllers on the paper scenario, keyed by controller name."""
    config = example_config(kappa, dead_zone)
    return {c: simulate_base(c, scenario="paper", seed=0, duration=duration, **config) for c in PAPER_A_CONTROLLERS}


def example_config(kappa: float | None = None, dead_zone: str = "narrow") -> dict[str, Any]:
    """The ``make`` keywords of the reproduction's paper scenario (dead zone, kappa)."""
    config: dict[str, Any] = {"dead_zone": WIDE_DEAD_ZONE if dead_zone == "wide" else NARROW_DEAD_ZONE}
    if kappa is not None:
        config["controller"] = {"dead_zone": {"kappa": kappa}}
    return config


def example_metrics(run: dict[str, np.ndarray], dead_zone: str, duration: float) -> dict[str, float]:
    """Tracking and control metrics of one run (1 kHz samples)."""
    dt = float(run["time"][1] - run["time"][0]) if run["time"].size > 1 else 0.001
    window = (10.0, 20.0) if duration >= 20.0 else (duration / 2, duration)
    error = run["depth_ref"] - run["depth"]
    tm = tracking_metrics(run["time"], error, dt, steady_window=window)
    tau = np.stack([run["tau1"], run["tau2"], run["tau3"]], axis=1)
    zone = WIDE_DEAD_ZONE if dead_zone == "wide" else NARROW_DEAD_ZONE
    cm = control_metrics(tau, dt, np.array(zone["b_minus"]), np.array(zone["b_plus"]))
    out = {**tm.as_dict(), **cm.as_dict()}
    for i in range(3):
        out[f"b_minus_hat{i + 1}_final"] = float(run[f"b_minus_hat{i + 1}"][-1])
        out[f"b_plus_hat{i + 1}_final"] = float(run[f"b_plus_hat{i + 1}"][-1])
    return out


def write_csv(path: Path, run: dict[str, np.ndarray], every: int) -> None:
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(CSV_COLUMNS)
        columns = [run[c][::every] for c in CSV_COLUMNS]
        for row in zip(*columns):
            writer.writerow(f"{v:.9g}" for v in row)


def markdown_table(metrics: dict[str, dict[str, float]]) -> str:
    head = (
        "| example | max steady error (mm) | IAE (m s) | ISE (m² s) | ITAE (m s²) | settling (s) | overshoot (%) "
        "| effort (N² s) | TV (N) | in dead band (%) |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n"
    )
    rows = []
    for name, m in metrics.items():
        rows.append(
            f"| {PAPER_A_LABELS[name]} | {m['max_steady_error'] * 1e3:.2f} | {m['iae']:.3f} | {m['ise']:.3f} "
            f"| {m['itae']:.3f} | {m['settling_time']:.2f} | {m['overshoot']:.2f} | {m['effort']:.4g} "
            f"| {m['total_variation']:.0f} | {m['dead_band_fraction'] * 100:.1f} |"
        )
    return head + "\n".join(rows) + "\n"


def reproduce(
    out: Path, kappa: float | None = None, dead_zone: str = "narrow", duration: float = 20.0, csv_every: int = 1
) -> str:
    """Run Examples 1-4 and write every artefact into ``out``; returns the markdown report."""
    from auv_gym.papers import figures_a

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = run_examples(kappa=kappa, dead_zone=dead_zone, duration=duration)
    metrics = {name: example_metrics(run, dead_zone, duration) for name, run in runs.items()}
    for k, (name, run) in enumerate(runs.items(), start=1):
        write_csv(out / f"example{k}_{name}.csv", run, max(1, csv_every))
        figures_a.example_figure(run, k, name, out / f"fig{k + 4}_example{k}_{name}.png")
    figures_a.comparison_figure(runs, out / "depth_all_examples.png")
    settings = {
        "scenario": "paper",
        "dead_zone": dead_zone,
        "kappa": 0.2 if kappa is None else kappa,
        "duration_s": duration,
        "physics_dt_s": 0.001,
        "controller_period_s": 0.001,
    }
    (out / "metrics.json").write_text(json.dumps({"settings": settings, "examples": metrics}, indent=2))
    title = f"# Paper A, Examples 1-4 ({dead_zone} dead zone, kappa = {settings['kappa']})\n\n"
    report = title + markdown_table(metrics)
    (out / "metrics.md").write_text(report)
    return report
