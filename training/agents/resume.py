"""What ``training.train --resume`` continues from, and how a run folder survives a
kill at any moment.

Every checkpoint writes a *resume point*: ``resume/<timesteps>/`` with the model, its
VecNormalize statistics, the replay buffer (off-policy algorithms), the evaluation
histories (``evaluations.npz``, ``selection.json``) and ``best/`` as they were at that step. The folder is written under a
temporary name and renamed when complete; then ``resume.json`` (written atomically)
names it and the point before it. So a kill leaves the last complete point, and a
point that fails to load (a disk error) falls back to the one before, with a warning
naming the file. ``--resume`` restores that point, the evaluation history up to its
step (evaluations after it are redone, so the history has no duplicate) and its
``best/``; the callbacks keep their absolute schedule, so no evaluation is skipped.

Run folders of format 0 (before ``format_version`` in ``run.json``) have no resume
point: they resume from ``model.zip`` at the top, as before.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from training import atomic

RUN_FORMAT_VERSION = 1
POINTER = "resume.json"
POINTS = "resume"
SELECTION = "selection.json"
"""The run folder's evaluation rows (and ``best/``'s own row)."""


def read_rows(path: Path, upto: int | None = None) -> list[dict[str, Any]]:
    """The rows of a ``selection.json`` (those up to step ``upto``); none if it is missing."""
    try:
        rows = json.loads(Path(path).read_text())["rows"]
        for r in rows:  # the fields the selection reads, each a number
            int(r["timesteps"]), float(r["objective"]), float(r["success"])
        return [r for r in rows if upto is None or int(r["timesteps"]) <= upto]
    except FileNotFoundError:
        return []
    except (ValueError, KeyError, TypeError) as e:
        raise RuntimeError(f"{path}: not a selection history ({{'rows': [{{'timesteps': ..., ...}}]}}): "
                           f"{type(e).__name__}: {e}") from e


def write_rows(path: Path, rows: list[dict[str, Any]]) -> None:
    atomic.write_text(Path(path), json.dumps({"rows": rows}, indent=2))


def read_run(run_dir: Path) -> dict[str, Any]:
    """``run.json`` of a run folder, its format version checked (no key: version 0)."""
    path = Path(run_dir) / "run.json"
    record = json.loads(path.read_text())
    version = record.get("format_version", 0)
    if not isinstance(version, int) or version > RUN_FORMAT_VERSION:
        raise RuntimeError(
            f"{path}: run folder format version {version!r}, this auv-gym reads versions 0 to "
            f"{RUN_FORMAT_VERSION}; open it with the release that wrote it, or upgrade auv-gym"
        )
    return record


def write_run(run_dir: Path, record: dict[str, Any]) -> None:
    """``run.json``, crash-safe, with the current format version."""
    atomic.write_text(Path(run_dir) / "run.json", json.dumps({**record, "format_version": RUN_FORMAT_VERSION}, indent=2))


def save_state(model: Any, out: Path) -> None:
    """The model, its VecNormalize statistics, and for off-policy algorithms the replay
    buffer, each written crash-safe into ``out``."""
    from stable_baselines3.common.vec_env import VecNormalize

    with atomic.atomic_path(out / "model.zip") as tmp:
        model.save(str(tmp))
    venv = model.get_env()
    if isinstance(venv, VecNormalize):
        with atomic.atomic_path(out / "vecnormalize.pkl") as tmp:
            venv.save(str(tmp))
    if hasattr(model, "replay_buffer") and model.replay_buffer is not None:
        with atomic.atomic_path(out / "replay_buffer.pkl") as tmp:
            model.save_replay_buffer(str(tmp))


def save_progress(model: Any, out: Path) -> None:
    """A resume point at the model's current step (see the module docstring), and the
    timesteps done so far in ``run.json``."""
    n = int(model.num_timesteps)
    points = out / POINTS
    points.mkdir(exist_ok=True)
    staging = points / f".{n}.partial"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    save_state(model, staging)
    history = out / "evaluations.npz"
    with contextlib.suppress(OSError, ValueError, KeyError):
        _write_history(staging / "evaluations.npz", *_read_history(history, n))
    rows = read_rows(out / SELECTION, n)
    if rows:
        write_rows(staging / SELECTION, rows)
    if (out / "best").is_dir():
        shutil.copytree(out / "best", staging / "best")
    final = points / str(n)
    shutil.rmtree(final, ignore_errors=True)
    os.replace(staging, final)
    atomic.fsync_dir(points)
    pointer = _read_pointer(out)
    previous = pointer.get("point") if pointer.get("point") != f"{POINTS}/{n}" else pointer.get("previous")
    atomic.write_text(out / POINTER, json.dumps({
        "format_version": RUN_FORMAT_VERSION, "point": f"{POINTS}/{n}", "previous": previous,
        "completed_timesteps": n,
    }, indent=2))
    keep = {final.name, Path(previous).name if previous else None}
    for old in points.iterdir():
        if old.name not in keep:
            shutil.rmtree(old, ignore_errors=True)
    record = read_run(out)
    record["completed_timesteps"] = n
    write_run(out, record)


def _read_pointer(out: Path) -> dict[str, Any]:
    try:
        return json.loads((out / POINTER).read_text())
    except (OSError, ValueError):
        return {}


def resume_points(out: Path) -> list[Path]:
    """The folders a resume can start from, newest first: the resume points named by
    ``resume.json``, else (format 0) the run folder itself if it holds ``model.zip``."""
    pointer = _read_pointer(out)
    points = [out / p for p in (pointer.get("point"), pointer.get("previous")) if p]
    points = [p for p in points if (p / "model.zip").exists()]
    if not points and (out / "model.zip").exists():
        points = [out]
    return points


def clean_partials(out: Path) -> int:
    """Removes what a kill left half-written (temporary files and staging folders,
    ``.*.partial*``) in the run folder; returns how many."""
    stale = [p for folder in (out, out / POINTS, out / "best") if folder.is_dir() for p in folder.glob(".*.partial*")]
    for p in stale:
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
    return len(stale)


def resumable(out: Path) -> bool:
    """Whether ``out`` is a run folder ``--resume`` can continue."""
    return (out / "run.json").exists() and bool(resume_points(out))


def load_point(cls: Any, out: Path, venv_for: Any) -> tuple[Any, Path]:
    """The model of the newest resume point that loads (with ``venv_for(point)`` as
    its env), falling back to the one before with a warning; the error names every
    file tried."""
    tried = []
    for point in resume_points(out):
        try:
            return cls.load(str(point / "model.zip"), env=venv_for(point), device="cpu"), point
        except Exception as e:  # a corrupt zip or pickle raises many kinds
            tried.append(f"{point / 'model.zip'}: {type(e).__name__}: {e}")
            warnings.warn(f"cannot resume from {point / 'model.zip'} ({e}); trying the point before it", stacklevel=2)
    raise RuntimeError(f"{out}: no resume point loads" + ("; tried " + "; ".join(tried) if tried else ""))


def restore_point(point: Path | None, out: Path, upto: int) -> None:
    """Puts a resume point's evaluation history (up to step ``upto``) and ``best/``
    back in the run folder, so they agree with the model resumed; with ``point``
    None, removes them (a restart from step 0)."""
    if point == out:
        return
    history = None if point is None else point / "evaluations.npz"
    if history is not None and history.exists():
        _write_history(out / "evaluations.npz", *_read_history(history, upto))
    else:
        with contextlib.suppress(FileNotFoundError):
            (out / "evaluations.npz").unlink()
    rows = [] if point is None else read_rows(point / SELECTION, upto)
    if rows:
        write_rows(out / SELECTION, rows)
    else:
        with contextlib.suppress(FileNotFoundError):
            (out / SELECTION).unlink()
    shutil.rmtree(out / "best", ignore_errors=True)
    if point is not None and (point / "best").is_dir():
        shutil.copytree(point / "best", out / "best")


def _read_history(path: Path, upto: int):
    with np.load(path) as data:
        t, r, l = data["timesteps"], data["results"], data["ep_lengths"]
    keep = t <= upto
    return t[keep], r[keep], l[keep]


def _write_history(path: Path, timesteps, results, lengths) -> None:
    with atomic.atomic_path(path) as tmp:
        np.savez(tmp, timesteps=timesteps, results=results, ep_lengths=lengths)


def continue_evaluations(evaluation: Any, path: Path) -> None:
    """Give a resumed run's EvalCallback the evaluations so far, so
    ``evaluations.npz`` keeps its history (``best/`` is the model selection's)."""
    if not path.exists():
        return
    with np.load(path) as data:
        timesteps, results, lengths = data["timesteps"], data["results"], data["ep_lengths"]
    evaluation.evaluations_timesteps = [int(t) for t in timesteps]
    evaluation.evaluations_results = [list(r) for r in results]
    evaluation.evaluations_length = [list(r) for r in lengths]
    if len(results):
        evaluation.best_mean_reward = float(np.max(np.mean(results, axis=1)))


def save_for_resume(out: Path, every: int):
    """An SB3 callback: every ``every`` calls, :func:`save_progress`, so an interrupted
    run loses at most one checkpoint interval."""
    from stable_baselines3.common.callbacks import BaseCallback

    class SaveForResume(BaseCallback):
        def _on_step(self) -> bool:
            if self.n_calls % every == 0:
                save_progress(self.model, out)
            return True

    return SaveForResume()
