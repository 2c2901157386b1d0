"""The comparison's cases x policies on Ray workers (``training.compare --ray``).

Each task gets a policy spec string (``"ct"``, ``"label=dir1,dir2"``), which of its
runs to play, a chunk of the suite's cases (plain data: id, scenario, seed, config)
and, for a learned policy, the run folder's files it loads (run.json, the model and
its VecNormalize statistics, read on the driver and shipped with the task), so a
worker needs no shared filesystem and builds the policy and every env itself; no env
object is pickled. The results are assembled exactly as the serial loop
(``training.evaluation.compare.evaluate``) assembles them, so ``results.json`` and
``per_case.csv`` are the same (tested bit for bit).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.suite import Case, Suite
from training.agents.algorithms import model_files
from training.distributed.session import cluster_cpus, ray_session
from training.evaluation.policies import ClassicalPolicy, LearnedPolicy, parse_policy
from training.evaluation.results import METRICS, policy_result
from training.evaluation.rollout import case_metrics, run_case


def _run_files(run_dir: Path, best: bool) -> dict[str, bytes]:
    """The files of a run folder that ``LearnedPolicy(label, folder, best)`` reads, by
    relative path (the model ``model_files`` picks, its statistics, run.json)."""
    run_dir = Path(run_dir)
    model, stats = model_files(run_dir, best)
    paths = [run_dir / "run.json", model] + ([stats] if stats is not None else [])
    return {str(p.relative_to(run_dir)): p.read_bytes() for p in paths}


def run_chunk(spec: str, member: int, files: dict[str, bytes] | None, best: bool, cases: list[Case],
              env_id: str, keep_traces: bool) -> list[tuple[dict[str, float], Any]]:
    """(metrics, trace or None) of policy ``spec`` (its ``member``-th run) on ``cases``,
    built and run in this process; the body of the Ray task."""
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # classical policies need no torch
        pass
    label, dirs = parse_policy(spec)
    with tempfile.TemporaryDirectory(prefix="policy-") as scratch:
        if not dirs:
            policy: Any = ClassicalPolicy(label)
        else:
            folder = Path(scratch) / Path(dirs[member]).name
            for rel, data in (files or {}).items():
                (folder / rel).parent.mkdir(parents=True, exist_ok=True)
                (folder / rel).write_bytes(data)
            policy = LearnedPolicy(label, folder, best)
        out = []
        for case in cases:
            trace = run_case(policy, case, env_id)
            out.append((case_metrics(trace), trace if keep_traces else None))
    return out


def evaluate_ray(suite: Suite, specs: list[str], best: bool = True, address: str | None = None,
                 num_cpus: int | None = None, chunks: int | None = None) -> dict[str, Any]:
    """``training.evaluation.compare.evaluate`` on Ray: the same per-policy results. Each policy
    run's cases are split into ``chunks`` tasks (default: the cluster's CPUs), one CPU each."""
    with ray_session(address, num_cpus) as ray:
        task = ray.remote(num_cpus=1)(run_chunk)
        n_chunks = max(1, min(len(suite.cases), chunks or cluster_cpus(ray)))
        size = math.ceil(len(suite.cases) / n_chunks)
        parts = [list(suite.cases[i:i + size]) for i in range(0, len(suite.cases), size)]
        pending: dict[str, list[list[Any]]] = {}
        for spec in specs:
            label, dirs = parse_policy(spec)
            members = range(len(dirs)) if dirs else range(1)
            pending[spec] = []
            for k in members:
                files = ray.put(_run_files(Path(dirs[k]), best)) if dirs else None  # once per run
                pending[spec].append([task.remote(spec, k, files, best, part, suite.env_id, k == 0)
                                      for part in parts])
        results: dict[str, Any] = {}
        for spec in specs:
            label, dirs = parse_policy(spec)
            oracle = bool(ClassicalPolicy(label).oracle) if not dirs else False
            per_seed = []
            traces: dict[str, Any] = {}
            for k, refs in enumerate(pending[spec]):
                rows = [row for chunk in ray.get(refs) for row in chunk]
                if k == 0:
                    traces = {case.id: trace for case, (_, trace) in zip(suite.cases, rows)}
                per_seed.append({m: np.array([r[m] for r, _ in rows]) for m in METRICS})
            results[label] = policy_result(dirs, oracle, per_seed, traces)
    return results
