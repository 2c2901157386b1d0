"""Paper B, Case 1 (regulation) and Case 2 (waypoints) for the SMC and the AFSMC:
CSV series, figures laid out like the paper's Figures 4-6 and ``metrics.json``."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from auv_gym.baselines import PAPER_B_CONTROLLERS, PAPER_B_LABELS, simulate_rov

AXES = ("x", "y", "z", "psi")
CASES = {"case1": "Case 1: regulation to [2.5, 2, 0, pi/2]", "case2": "Case 2: five waypoints, yaw held at 0"}
PHI = 0.05


def run_cases(duration_scale: float = 1.0) -> dict[str, dict[str, dict[str, np.ndarray]]]:
    """``{case: {controller: arrays}}`` at 1 kHz, seed 0."""
    from auv_gym import default_config

    out: dict[str, dict[str, dict[str, np.ndarray]]] = {}
    for case in CASES:
        duration = default_config("ROVPositioning-v0", case)["episode_time"] * duration_scale
        out[case] = {c: simulate_rov(c, scenario=case, seed=0, duration=duration) for c in PAPER_B_CONTROLLERS}
    return out


def run_metrics(run: dict[str, np.ndarray]) -> dict[str, float]:
    t = run["time"]
    dt = float(t[1] - t[0]) if t.size > 1 else 0.001
    tail = t >= t[-1] - 10.0
    m: dict[str, float] = {}
    for axis in AXES:
        e = run[f"{axis}_ref"] - run[axis]
        if axis == "psi":
            e = (e + np.pi) % (2 * np.pi) - np.pi
        m[f"max_error_last_10s_{axis}"] = float(np.abs(e[tail]).max())
        m[f"iae_{axis}"] = float(np.abs(e).sum() * dt)
    m["total_variation"] = float(run["command_change"].sum())
    m["dead_band_fraction"] = float(run["channels_in_band"].mean() / 8.0)
    return m


def write_csv(path: Path, run: dict[str, np.ndarray], every: int) -> None:
    keys = ["time", *AXES, "vx", "vy", "vz", "wz", *(f"{a}_ref" for a in AXES), *(f"tau_{a}" for a in AXES),
            *(f"base_{a}" for a in AXES), *(f"fuzzy_{a}" for a in AXES), *(f"u{j}" for j in range(1, 9)),
            *(f"thrust{j}" for j in range(1, 9)), *(f"disturbance_{a}" for a in AXES)]
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys)
        for row in zip(*(run[k][::every] for k in keys)):
            w.writerow(f"{v:.9g}" for v in row)


def reproduce(out: Path, csv_every: int = 10, duration_scale: float = 1.0) -> str:
    """Run both cases for both controllers and write every artefact into ``out``."""
    from auv_gym.papers import figures_b

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = run_cases(duration_scale)
    metrics = {case: {c: run_metrics(r) for c, r in per.items()} for case, per in runs.items()}
    for case, per in runs.items():
        for c, run in per.items():
            write_csv(out / f"{case}_{c}.csv", run, max(1, csv_every))
    figures_b.pose_figure(runs["case1"], out / "fig4_case1_pose_and_control.png", CASES["case1"])
    figures_b.pose_figure(runs["case2"], out / "fig5a_case2_pose_and_control.png", CASES["case2"])
    figures_b.xy_figure(runs["case2"], out / "fig5b_case2_xy_path.png")
    figures_b.yaw_figure(runs["case2"], out / "fig6_case2_yaw.png", PHI)
    (out / "metrics.json").write_text(json.dumps({"settings": {"seed": 0, "physics_dt_s": 0.001,
                                                               "controller_period_s": 0.002}, "cases": metrics}, indent=2))
    lines = ["# Paper B: SMC vs AFSMC, max |error| over the last 10 s", "",
             "| case | controller | x [mm] | y [mm] | z [mm] | psi [rad] | TV [units] | in dead band [%] |",
             "|---|---|---|---|---|---|---|---|"]
    for case, per in metrics.items():
        for c, m in per.items():
            lines.append(
                f"| {case} | {PAPER_B_LABELS[c]} | {m['max_error_last_10s_x'] * 1e3:.1f} | {m['max_error_last_10s_y'] * 1e3:.1f} "
                f"| {m['max_error_last_10s_z'] * 1e3:.1f} | {m['max_error_last_10s_psi']:.4f} | {m['total_variation']:.0f} "
                f"| {m['dead_band_fraction'] * 100:.1f} |"
            )
    report = "\n".join(lines) + "\n"
    (out / "metrics.md").write_text(report)
    return report
