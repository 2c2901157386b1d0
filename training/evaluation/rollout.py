"""One episode of a policy on a suite case (:func:`run_case`, the same episode for every
policy), its per-case metrics (:func:`case_metrics`, scored on the benchmark's
objective whatever reward the policy was trained on), and their means over a suite
(:func:`suite_means`, what the tuner and the model selection read)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from auv_gym.metrics import tracking_metrics
from auv_gym.registry import spec
from auv_gym.suite import Case, Suite
from training.evaluation.policies import Policy

STEADY_HOLD_S = 4.0
"""Samples this long after the latest reference change count as steady state."""
SUCCESS_ERROR_M = 0.1
"""Success: no termination and |e| <= this over the last 2 s (and, under tracking-v2,
|attitude| within the objective's ``attitude_limit`` throughout)."""


@dataclass(frozen=True)
class Objective:
    """The benchmark objective an env pays (its ``reward`` section, tracking-v1 or -v2)."""

    kind: str
    tv_weight: float
    effort_weight: float
    effort_scale: np.ndarray
    attitude_weight: float = 0.0
    """tracking-v2: the attitude IAE's weight [m/rad] (0 under tracking-v1)."""
    attitude_limit: float = np.inf
    """tracking-v2: the success bound on |attitude| [rad] (none under tracking-v1)."""
    termination_rate: float = 0.0
    """What a terminated episode is charged per second it had left [m]: the envelope's
    error bound (plus attitude_weight x attitude_limit under tracking-v2), as the core's
    reward charges it."""
    episode_time: float = np.inf
    """The episode's length [s]."""


@dataclass
class Trace:
    """One episode of a policy on a case, sampled at the agent rate.

    ``value``/``reference`` are the tracked quantity: depth for the AUV, the
    distance from the origin for the ROV (the tracking error is then the position
    error norm, ``error``); ``yaw_error`` is zero for the AUV, ``attitude`` (the pitch)
    zero for the ROV.
    """

    time: np.ndarray
    value: np.ndarray
    reference: np.ndarray
    error: np.ndarray
    yaw_error: np.ndarray
    tau: np.ndarray
    """Per agent step, the force the benchmark's effort integrates (the env spec's
    ``effort_key``: commanded in v0, applied after saturation and dead zone in v1)."""
    command_tv: np.ndarray
    """Per agent step, its share of the benchmark's total variation (the spec's ``tv_key``)."""
    dead_band: np.ndarray
    rewards: np.ndarray
    termination: str | None
    dt: float
    objective: Objective | None = None
    """The env's benchmark objective, if it pays one."""
    saturated: np.ndarray | None = None
    """Per agent step, the share of actuator channels whose command was at or beyond its
    limit at the step's last physics step (None without limits)."""
    attitude: np.ndarray | None = None
    """Per agent step, the attitude (the AUV's pitch [rad]; zeros for the ROV)."""


def run_case(policy: Policy, case: Case, env_id: str) -> Trace:
    """One episode of ``policy`` on ``case`` (the same episode for every policy)."""
    env = case.make_env(env_id, **policy.env_kwargs)
    obs, info = env.reset(seed=case.seed)
    policy.bind(env.action_space)
    policy.start()
    rows: dict[str, list[Any]] = {k: [] for k in ("time", "value", "ref", "err", "yaw", "att", "tau", "tv", "band",
                                                  "reward")}
    termination = None
    dt = env.unwrapped.control_dt
    env_spec = spec(env_id)
    tracking = env_spec.tracking
    # The benchmark's weights, from the case's env without the policy's keywords: a
    # policy trained on other reward weights is still scored on the same objective.
    objective = _benchmark_weights(case, env_id)
    limits = _command_limits(env.unwrapped.config)
    saturated: list[float] = []
    while True:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
        rows["time"].append(info["time"])
        tracked = tracking(info)
        rows["value"].append(tracked.value)
        rows["ref"].append(tracked.reference)
        rows["err"].append(tracked.error)
        rows["yaw"].append(tracked.angle_error)
        rows["att"].append(tracked.attitude)
        rows["tau"].append(info[env_spec.effort_key])
        rows["tv"].append(info[env_spec.tv_key])
        rows["band"].append(info["dead_band_fraction"])
        if limits is not None:
            key, limit = limits
            saturated.append(float((np.abs(info[key]) >= limit * (1 - 1e-12)).mean()))
        rows["reward"].append(reward)
        if terminated or truncated:
            termination = info["termination"]
            break
    env.close()
    return Trace(
        time=np.array(rows["time"]), value=np.array(rows["value"]), reference=np.array(rows["ref"]),
        error=np.array(rows["err"]), yaw_error=np.array(rows["yaw"]), tau=np.array(rows["tau"]), command_tv=np.array(rows["tv"]), dead_band=np.array(rows["band"]),
        rewards=np.array(rows["reward"]), termination=termination, dt=dt, objective=objective,
        saturated=np.array(saturated) if limits is not None else None, attitude=np.array(rows["att"]),
    )


def _command_limits(cfg: dict[str, Any]) -> tuple[str, np.ndarray] | None:
    """The info key of the command the actuator limits clip, and the limits (None without)."""
    if "saturation" in cfg:
        return ("tau_command", np.asarray(cfg["saturation"]["limit"], float)) if cfg["saturation"]["enabled"] else None
    if "thrusters" in cfg:
        t = cfg["thrusters"]
        return ("thrust_command", np.full(8, float(t["command_limit"]))) if t["saturate"] else None
    return None


def _benchmark_weights(case: Case, env_id: str) -> Objective | None:
    key = (env_id, json.dumps([case.scenario, case.config], sort_keys=True, default=str))
    if key not in _WEIGHTS:
        env = case.make_env(env_id)
        _WEIGHTS[key] = _objective_weights(env.unwrapped.config)
        env.close()
    return _WEIGHTS[key]


_WEIGHTS: dict[tuple[str, str], Objective | None] = {}


def _objective_weights(cfg: dict[str, Any]) -> Objective | None:
    """The benchmark objective of a resolved env config: its kind, weights and effort
    scale (the actuator limits where they apply), as the core uses them."""
    reward = cfg.get("reward", {})
    kind = reward.get("kind")
    if kind not in ("tracking-v1", "tracking-v2"):
        return None
    if "saturation" in cfg:
        scale = cfg["saturation"]["limit"] if cfg["saturation"]["enabled"] else cfg["action"]["scale"]
    else:
        t = cfg["thrusters"]
        scale = [t["command_limit"] if t["saturate"] else cfg["action"]["thruster_scale"]] * 8
    w = reward["tracking"]
    v2 = kind == "tracking-v2"
    envelope = cfg["envelope"]
    # The core's error bound: the depth envelope, or the position envelope plus pi (yaw).
    bound = envelope["max_depth_error"] if "max_depth_error" in envelope else envelope["max_position_error"] + np.pi
    rate = bound + (w["attitude_weight"] * w["attitude_limit"] if v2 else 0.0)
    return Objective(kind, w["tv_weight"], w["effort_weight"], np.asarray(scale, float),
                     w["attitude_weight"] if v2 else 0.0, w["attitude_limit"] if v2 else np.inf,
                     rate, float(cfg["episode_time"]))


def case_metrics(trace: Trace) -> dict[str, float]:
    """The comparison's metrics of one episode (see the report's definitions)."""
    e = trace.error
    t = trace.time
    changes = np.flatnonzero(np.abs(np.diff(trace.reference, prepend=trace.reference[0])) > 1e-12)
    first_change = t[changes[0]] if changes.size else np.inf
    # Steady state: at least STEADY_HOLD_S after the latest reference change (t = 0 counts).
    last_change = np.zeros_like(t)
    for k in changes:
        last_change[k:] = t[k]
    steady = (t - last_change) >= STEADY_HOLD_S
    transient = t < first_change
    tm = tracking_metrics(t[transient], e[transient], trace.dt, steady_window=(0.0, np.inf))
    full = tracking_metrics(t, e, trace.dt, steady_window=(0.0, np.inf))
    tail = t >= t[-1] - 2.0
    terminated = trace.termination is not None
    saturated = float(trace.saturated.mean()) if trace.saturated is not None and trace.saturated.size else 0.0
    iae_yaw = float(np.abs(trace.yaw_error).sum() * trace.dt)
    attitude = np.abs(trace.attitude) if trace.attitude is not None else np.zeros_like(t)
    iae_attitude = float(attitude.sum() * trace.dt)
    max_attitude = float(attitude.max()) if attitude.size else 0.0
    objective = float("nan")
    attitude_ok = True
    attitude_cost = 0.0  # tracking-v2's weighted attitude IAE (0 under tracking-v1)
    if (o := trace.objective) is not None:
        attitude_cost = o.attitude_weight * iae_attitude
        normalized = float(((trace.tau / o.effort_scale) ** 2).sum() * trace.dt)
        # A terminated episode is charged the time it had left, as the reward charges it,
        # so that ending early never lowers J.
        charge = o.termination_rate * max(o.episode_time - float(t[-1]), 0.0) if terminated else 0.0
        objective = (full.iae + iae_yaw + attitude_cost + o.tv_weight * float(trace.command_tv.sum())
                     + o.effort_weight * normalized + charge)
        attitude_ok = max_attitude <= o.attitude_limit
    return {
        "objective": objective,
        "iae": full.iae,
        "ise": full.ise,
        "itae": full.itae,
        "rmse": full.rmse,
        "max_steady_error": float(np.abs(e[steady]).max()) if steady.any() else float("nan"),
        "settling_time": tm.settling_time,
        "overshoot": tm.overshoot,
        "effort": float((trace.tau**2).sum() * trace.dt),
        "total_variation": float(trace.command_tv.sum()),
        "dead_band_fraction": float(trace.dead_band.mean()),
        "saturation_fraction": saturated,
        "success": float((not terminated) and np.abs(e[tail]).max() <= SUCCESS_ERROR_M and attitude_ok),
        "return": float(trace.rewards.sum()),
        "iae_yaw": iae_yaw,
        "iae_attitude": iae_attitude,
        "max_attitude": max_attitude,
        "attitude_cost": attitude_cost,
        "attitude_violation": float(not attitude_ok),
        "terminated": float(terminated),
    }


def suite_means(policy: Policy, suite: Suite, cases: int | None) -> dict[str, float]:
    """The mean metrics the score reads, over the suite's first ``cases`` cases
    (``tracking``: IAE plus yaw IAE, plus the weighted attitude IAE under tracking-v2)."""
    rows = [case_metrics(run_case(policy, case, suite.env_id)) for case in suite.cases[:cases]]
    keys = ("iae", "iae_yaw", "total_variation", "success", "terminated", "objective", "attitude_cost")
    out = {k: float(np.mean([r[k] for r in rows])) for k in keys}
    out["tracking"] = out["iae"] + out["iae_yaw"] + out.pop("attitude_cost")
    return out
