"""Kill and resume: a training run killed with SIGKILL at random moments, every other
kill aimed at a crash-safe write in progress, and resumed with ``--resume``
each time reaches its target, its final model loads, and its evaluation history has
every evaluation of the schedule exactly once. ``AUV_KILLS`` sets the number of kills
(CI: 4; RELIABILITY.md has the long run)."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]
KILLS = int(os.environ.get("AUV_KILLS", "4"))
# Each start trains for at most ~1.2 s (about 450 steps) before its kill.
TARGET, N_ENVS, EVAL_FREQ, CHECKPOINT_FREQ = 512 * (KILLS + 2), 2, 128, 256
ARGS = ["--env", "AUVDepth-v0", "--timesteps", str(TARGET), "--eval-cases", "1",
        "--eval-freq", str(EVAL_FREQ), "--checkpoint-freq", str(CHECKPOINT_FREQ),
        "--params", f"n_envs={N_ENVS}", "n_steps=64", "batch_size=64", "n_epochs=1"]


def _start(run: Path, first: bool) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "training.train", *(["--out", str(run), *ARGS] if first else ["--resume", str(run)])]
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    return subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _mtime(path: Path) -> float | None:
    try:
        return path.stat().st_mtime_ns
    except OSError:
        return None


def _partials(run: Path) -> list[Path]:
    """What a write in progress (or a kill during one) leaves: temporary files and staging folders."""
    return [p for d in (run, run / "resume", run / "best") if d.is_dir() for p in d.glob(".*.partial*")]


def _finished(run: Path) -> bool:
    try:
        return "wall_time_s" in json.loads((run / "run.json").read_text())
    except (OSError, ValueError):
        return False


def test_a_run_killed_at_random_moments_resumes_to_its_target(tmp_path):
    kills_wanted = KILLS
    run, rng = tmp_path / "run", random.Random(5)
    kills = starts = in_write = 0
    while not _finished(run):
        first = not (run / "run.json").exists()
        before = _mtime(run / "run.json")
        proc = _start(run, first)
        starts += 1
        assert starts < kills_wanted + 20, "the run never finishes"
        if kills < kills_wanted:
            # Kill anywhere in training: it starts when run.json is (re)written, after
            # the imports.
            deadline = time.monotonic() + 60
            while _mtime(run / "run.json") == before and proc.poll() is None and time.monotonic() < deadline:
                time.sleep(0.05)
            if kills % 2:
                # Aimed: the moment a resume point or a crash-safe file is being written.
                deadline = time.monotonic() + 10
                while not _partials(run) and proc.poll() is None and time.monotonic() < deadline:
                    time.sleep(0.002)
            else:
                time.sleep(rng.uniform(0.0, 1.2))
            if proc.poll() is None:
                proc.send_signal(signal.SIGKILL)
                proc.wait()
                proc.stderr.close()
                kills += 1
                in_write += bool(_partials(run))
                continue
        _, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err.decode()[-3000:]
    assert kills == kills_wanted
    print(f"{kills} kills, {in_write} of them mid-write (a temporary file or staging folder left behind)")

    from stable_baselines3 import PPO

    record = json.loads((run / "run.json").read_text())
    assert record["format_version"] == 1
    assert record["completed_timesteps"] >= TARGET
    model = PPO.load(str(run / "model.zip"), device="cpu")
    assert model.num_timesteps == record["completed_timesteps"]
    with np.load(run / "evaluations.npz") as data:
        steps = list(data["timesteps"])
    step = EVAL_FREQ // N_ENVS * N_ENVS
    assert steps == list(range(step, record["completed_timesteps"] + 1, step)), "a gap or a duplicate"
    assert (run / "best" / "best_model.zip").exists()
    pointer = json.loads((run / "resume.json").read_text())
    assert (run / pointer["point"] / "model.zip").exists()
    assert not _partials(run), "a temporary file was left behind"
    lines = (run / "monitor.csv").read_text().splitlines()
    assert lines[0].startswith("#") and lines[1] == "r,l,t"
    assert all(len(line.split(",")) == 3 for line in lines[2:]), "a line cut by a kill stayed"


def test_a_corrupt_newest_point_falls_back_to_the_one_before(tmp_path):
    run = tmp_path / "run"
    proc = _start(run, True)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err.decode()[-3000:]
    pointer = json.loads((run / "resume.json").read_text())
    assert pointer["previous"], pointer
    (run / pointer["point"] / "model.zip").write_bytes(b"not a zip")
    record = json.loads((run / "run.json").read_text())
    record.pop("wall_time_s")
    (run / "run.json").write_text(json.dumps(record))
    from training.agents.train import train

    with pytest.warns(UserWarning, match=r"cannot resume from .*model.zip"):
        train(run, resume=True, timesteps=256)


def test_a_run_folder_of_a_newer_format_is_refused(tmp_path):
    from training.agents.resume import read_run

    (tmp_path / "run.json").write_text(json.dumps({"format_version": 9}))
    with pytest.raises(RuntimeError, match=r"format version 9.*0 to 1"):
        read_run(tmp_path)
    (tmp_path / "run.json").write_text(json.dumps({"env_id": "AUVDepth-v0"}))
    assert read_run(tmp_path)["env_id"] == "AUVDepth-v0"  # format 0


def test_a_suite_of_a_newer_format_is_refused_and_shipped_ones_are_format_zero():
    from auv_gym.errors import ConfigError
    from auv_gym.suite import SUITES_DIR, load_suite, parse_suite

    shipped = json.loads((SUITES_DIR / "depth-val-v1.json").read_text())
    assert "format_version" not in shipped  # version 0: loads byte for byte as before
    assert load_suite("depth-val-v1").checksum == shipped["checksum"]
    with pytest.raises(ConfigError, match=r"format version 2.*0 to 1") as err:
        parse_suite({**shipped, "format_version": 2})
    assert err.value.field == "format_version"
    assert parse_suite({**shipped, "format_version": 1}).cases == load_suite("depth-val-v1").cases


def test_a_journal_cut_mid_record_resumes_with_a_warning(tmp_path):
    optuna = pytest.importorskip("optuna")
    from training.tuning.study import open_storage

    path = tmp_path / "study.journal"
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name="s", storage=open_storage(path))
    study.optimize(lambda t: t.suggest_float("a", 0, 1), n_trials=4)
    data = path.read_bytes()
    path.write_bytes(data[:-9])  # a kill in the middle of the last record
    with pytest.warns(UserWarning, match="study.journal: dropped an incomplete last record"):
        storage = open_storage(path)
    resumed = optuna.load_study(study_name="s", storage=storage)
    resumed.optimize(lambda t: t.suggest_float("a", 0, 1), n_trials=2)
    states = [t.state.name for t in resumed.trials]
    assert states.count("COMPLETE") == 5 and len(states) == 6, states
    assert path.read_bytes().endswith(b"\n")
