"""Training and evaluation sweeps on Ray (the ``sweep`` extra, which CI installs):
a 2 x 2 grid into run folders the comparison takes, a retried trial, a trial whose
worker process dies retried from its checkpoint, an interrupted
sweep resumed with ``Tuner.restore``, the Optuna search through ``OptunaSearch``, and
the parallel comparison against the serial one, all with tiny budgets on 2 CPUs."""

from __future__ import annotations

import csv
import json
import os
import signal
from pathlib import Path

import pytest

# One worker runs every Ray test (test-all.sh distributes by group): one embedded Ray
# cluster on the machine, not one per pytest worker competing for its 2 CPUs.
pytestmark = pytest.mark.xdist_group("ray")

pytest.importorskip("stable_baselines3")  # the train extra
ray = pytest.importorskip("ray")  # the sweep extra; skip only where it is absent
pytest.importorskip("ray.tune")

# Quiet and light: no usage reporting, no log deduplication, no warning about frequent
# experiment snapshots (tiny budgets checkpoint every few seconds).
for key, value in {"RAY_USAGE_STATS_ENABLED": "0", "RAY_DEDUP_LOGS": "0",
                   "TUNE_WARN_EXCESSIVE_EXPERIMENT_CHECKPOINT_SYNC_THRESHOLD_S": "0"}.items():
    os.environ.setdefault(key, value)

from ray.tune import Callback  # noqa: E402

from training.distributed import sweep  # noqa: E402

TINY = {"env_id": "AUVDepth-v1", "base": "ct-aftc-tuned", "timesteps": 512, "eval_cases": 1, "eval_freq": 512,
        "report_freq": 1024}


@pytest.fixture(scope="module")
def cluster():
    """One embedded Ray for the module (2 CPUs at most); the code under test finds it
    running and leaves it so."""
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, object_store_memory=100 * 1024**2)
    yield ray
    ray.shutdown()


def _fails_once(marker: Path, trial: str):
    """``sweep.trainable``, except that trial ``trial`` raises the first time it runs."""

    def flaky(config):
        if sweep.run_name(config["variant"], config["seed"]) == trial and not marker.exists():
            marker.write_text("failed once")
            raise RuntimeError("a trial failing once")
        sweep.trainable(config)

    return flaky


def _worker_dies_once(marker: Path, trial: str):
    """``sweep.trainable``, except that the worker process running trial ``trial`` exits
    (``os._exit``: no exception, no cleanup, as a killed or crashed worker) at its second
    report, once: the first report's checkpoint has reached Tune by then (a function
    trainable's report returns only after the driver took the result)."""

    def dying(config):
        from ray import tune

        if sweep.run_name(config["variant"], config["seed"]) == trial and not marker.exists():
            report, calls = tune.report, []

            def report_then_die(*args, **kwargs):
                calls.append(1)
                if len(calls) == 2:
                    marker.write_text(str(os.getpid()))
                    os._exit(1)
                report(*args, **kwargs)

            tune.report = report_then_die  # the process dies with the patch
        sweep.trainable(config)

    return dying


@pytest.fixture(scope="module")
def grid(cluster, tmp_path_factory):
    """A 2 x 2 sweep (variants gains and force x seeds 0 and 1), one trial failing once."""
    out = tmp_path_factory.mktemp("grid")
    spec = {"name": "grid", "seeds": [0, 1], "defaults": TINY,
            "variants": {"gains": {"residual_mode": "gains"}, "force": {"residual_mode": "force"}}}
    marker = out / "failed-once"
    rows = sweep.run_sweep(spec, out, verbose=0, max_failures=1, trainable_fn=_fails_once(marker, "gains-s1"))
    return out, rows, marker


def test_grid_ends_with_a_row_a_checkpoint_and_a_run_folder_per_trial(grid):
    out, rows, _ = grid
    assert sorted(r["trial"] for r in rows) == ["force-s0", "force-s1", "gains-s0", "gains-s1"]
    assert all(r["status"] == "done" for r in rows), rows
    with (out / "sweep.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == 4
    for r in rows:
        assert r["timesteps"] >= TINY["timesteps"]
        assert {"model.zip", "vecnormalize.pkl", "run.json"} <= {p.name for p in Path(r["checkpoint"]).iterdir()}
        run = json.loads((Path(r["run_dir"]) / "run.json").read_text())
        assert Path(r["run_dir"]) == out / r["trial"]
        assert run["seed"] == r["seed"] and run["residual_mode"] == r["variant"] and run["base"] == "ct-aftc-tuned"
        assert run["completed_timesteps"] == r["timesteps"]
        assert (Path(r["run_dir"]) / "best" / "best_model.zip").exists()


def test_a_trial_trains_the_model_training_train_trains(grid, tmp_path):
    import torch
    from stable_baselines3 import PPO

    from training.agents.train import train

    out, _, _ = grid
    direct = train(tmp_path / "direct", env_id="AUVDepth-v1", base="ct-aftc-tuned", residual_mode="force", seed=1,
                   timesteps=TINY["timesteps"], eval_cases=1, eval_freq=TINY["eval_freq"], checkpoint_freq=1024)
    a, b = (PPO.load(str(d / "model.zip"), device="cpu").policy.parameters() for d in (direct, out / "force-s1"))
    assert all(torch.equal(x, y) for x, y in zip(a, b))


def test_a_trial_that_fails_once_is_retried(grid):
    out, rows, marker = grid
    assert marker.exists()  # gains-s1 raised once ...
    assert next(r for r in rows if r["trial"] == "gains-s1")["status"] == "done"  # ... and was run again


def test_a_trial_whose_worker_dies_is_retried_from_its_last_checkpoint(cluster, tmp_path):
    spec = {"name": "dies", "seeds": [0], "defaults": {**TINY, "timesteps": 2048, "eval_freq": 2048, "report_freq": 512},
            "variants": {"gains": {"residual_mode": "gains"}}}
    marker = tmp_path / "died"
    rows = sweep.run_sweep(spec, tmp_path, verbose=0, max_failures=1, trainable_fn=_worker_dies_once(marker, "gains-s0"))
    assert marker.exists()  # the worker exited at its second report ...
    with pytest.raises(ProcessLookupError):
        os.kill(int(marker.read_text()), 0)  # ... and is gone
    assert [(r["trial"], r["status"]) for r in rows] == [("gains-s0", "done")]  # retried, listed once
    with (tmp_path / "ray" / "dies" / "gains-s0" / "progress.csv").open() as fh:
        steps = [int(row["timesteps"]) for row in csv.DictReader(fh)]
    # 512 reached Tune before the death and is not trained again: the retry continued from it.
    assert steps.count(512) == 1 and steps[-1] >= 2048, steps
    run = json.loads((tmp_path / "gains-s0" / "run.json").read_text())
    assert run["completed_timesteps"] >= 2048


def test_compare_takes_the_sweep_run_folders_and_ray_gives_the_serial_output(grid, tmp_path):
    from training.evaluation import compare

    out, _, _ = grid
    argv = ["--suite", "depth-test-v2", "--limit", "2", "--policy", "ct-aftc-tuned",
            "--policy", f"gains={out / 'gains-s0'},{out / 'gains-s1'}", "--policy", f"force={out / 'force-s0'}"]
    assert compare.main(argv + ["--out", str(tmp_path / "serial")]) == 0
    assert compare.main(argv + ["--out", str(tmp_path / "ray"), "--ray"]) == 0
    for name in ("results.json", "per_case.csv"):
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "serial" / name).read_bytes(), name
    results = json.loads((tmp_path / "ray" / "results.json").read_text())
    assert results["cases"] == 2 and len(results["policies"]["gains"]["per_seed"]) == 2


class _InterruptOnce(Callback):
    """A Tune callback that interrupts the sweep (SIGUSR1, which Tune handles like
    Ctrl+C: it saves the experiment state and returns) at the first checkpoint of the
    trial ``trial``, once (the marker file outlives the pickled callback)."""

    def __init__(self, marker: Path, trial: str) -> None:
        self.marker, self.trial = marker, trial

    def on_checkpoint(self, iteration, trials, trial, checkpoint, **info):
        if sweep.trial_name(trial) == self.trial and not self.marker.exists():
            self.marker.write_text("interrupted")
            os.kill(os.getpid(), signal.SIGUSR1)


def test_an_interrupted_sweep_resumes_without_rerunning_finished_trials(cluster, tmp_path):
    spec = {"name": "resume", "seeds": [0, 1], "defaults": {**TINY, "timesteps": 2048, "eval_freq": 2048},
            "variants": {"gains": {"residual_mode": "gains"}}}
    marker = tmp_path / "interrupted"
    first = sweep.run_sweep(spec, tmp_path, verbose=0, max_concurrent=1,
                            callbacks=[_InterruptOnce(marker, "gains-s1")])
    assert marker.exists()
    assert {r["trial"]: r["status"] for r in first} == {"gains-s0": "done", "gains-s1": "unfinished"}
    progress = tmp_path / "ray" / "resume"
    finished = (progress / "gains-s0" / "progress.csv").read_text()
    model = (tmp_path / "gains-s0" / "model.zip").read_bytes()

    with pytest.raises(SystemExit, match="--resume"):
        sweep.run_sweep(spec, tmp_path, verbose=0)  # a second fresh start is refused
    again = sweep.run_sweep(spec, tmp_path, verbose=0, resume=True)
    assert all(r["status"] == "done" for r in again) and len(again) == 2
    assert (progress / "gains-s0" / "progress.csv").read_text() == finished  # not run again
    assert (tmp_path / "gains-s0" / "model.zip").read_bytes() == model
    with (progress / "gains-s1" / "progress.csv").open() as fh:
        steps = [int(row["timesteps"]) for row in csv.DictReader(fh)]
    assert steps.count(1024) == 1, steps  # continued from its checkpoint, not restarted
    run = json.loads((tmp_path / "gains-s1" / "run.json").read_text())
    assert run["completed_timesteps"] >= 2048 and run["seed"] == 1


def test_tune_runs_its_optuna_search_on_ray(cluster, tmp_path):
    import argparse
    import shutil

    import optuna

    from training.agents import hyperparameters
    from training.tuning import rl
    from training.tuning.study import open_study, trial_attrs

    yml = tmp_path / "ppo.yml"
    shutil.copy(hyperparameters.default_file("ppo"), yml)
    # --startup 2: no trial is stopped early (the median rule waits for 2 others).
    assert rl.main(["--ray", "--jobs", "2", "--trials", "2", "--timesteps", "512", "--cases", "1", "--startup", "2",
                    "--out", str(tmp_path), "--write", "--hyperparams", str(yml)]) == 0
    study = open_study(argparse.Namespace(
        storage=str(tmp_path / "study.journal"), study=None, env="AUVDepth-v1", algo="ppo", residual_mode="gains",
        base="ct-aftc-tuned", seed=0, startup=2, timesteps=512))
    trials = study.trials
    assert len(trials) == 2 and all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    assert {t.params["n_steps"] for t in trials} <= {128, 256, 512} and "tv_weight" in trials[0].params
    for t in trials:
        attrs = trial_attrs(t, tmp_path)  # from the run folder Tune brought back
        assert attrs["scores"]["tracking"] > 0 and isinstance(attrs["env_kwargs"], dict)
        assert (Path(attrs["run_dir"]) / "run.json").exists()
        run = json.loads((Path(attrs["run_dir"]) / "run.json").read_text())
        assert run["seed"] == t.number and run["hyperparams"]["learning_rate"] == t.params["learning_rate"]
    assert "# --- tuned: AUVDepth-v1-residual-gains" in yml.read_text()


def _timeless(value):
    """A bound report without its wall times (which differ between runs)."""
    if isinstance(value, dict):
        return {k: _timeless(v) for k, v in value.items() if "seconds" not in k}
    if isinstance(value, list):
        return [_timeless(v) for v in value]
    return value


def test_the_bound_on_ray_gives_the_serial_rows(cluster, tmp_path):
    from training.analysis import bound

    argv = ["--env", "AUVDepth-v2", "--suite", "depth-val-v3", "--cases", "2", "--causal",
            "--planner", json.dumps({"horizon": 20, "samples": 2, "refine_passes": 1, "refine_samples": 2})]
    assert bound.main(argv + ["--out", str(tmp_path / "serial.md")]) == 0
    assert bound.main(argv + ["--out", str(tmp_path / "ray.md"), "--ray"]) == 0
    serial, on_ray = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("serial", "ray"))
    assert _timeless(on_ray) == _timeless(serial) and len(serial["cases"]) == 2
    assert [r["seed"] for r in on_ray["cases"]] == [r["seed"] for r in serial["cases"]]
