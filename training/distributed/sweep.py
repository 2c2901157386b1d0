"""A grid of training runs (seeds x variants) on Ray Tune, on this machine or a cluster:

    python -m training.sweep training/sweeps/auv-gains-5seeds.yaml --out runs/sweeps/auv-gains
    python -m training.sweep SWEEP.yaml --out runs/s --resume              # continue an interrupted sweep
    python -m training.sweep SWEEP.yaml --out runs/s --address auto --storage-path /nfs/sweeps   # a cluster

A sweep file names the seeds and the variants; each variant is a set of
``training.train`` arguments (``defaults`` apply to every variant):

    name: auv-gains-5seeds           # the Tune experiment: STORAGE_PATH/NAME
    seeds: [0, 1, 2, 3, 4]
    defaults: {env_id: AUVDepth-v1, algo: ppo, timesteps: 300000, eval_cases: 8}
    variants:
      gains: {base: ct-aftc-tuned, residual_mode: gains}
      force: {base: ct-aftc-tuned, residual_mode: force, overrides: {learning_rate: 1.0e-4}}

Variant keys: ``env_id``, ``algo``, ``base``, ``residual_mode``, ``env_kwargs``
(``gymnasium.make`` keywords), ``overrides`` (hyperparameters over the YAML entry),
``timesteps``, ``eval_suite``, ``eval_cases``, ``eval_freq``, ``checkpoint_freq`` and
``report_freq`` (timesteps between Tune reports, each with a checkpoint).

Every (variant, seed) is one trial of a function trainable with 1 CPU and one torch
thread; Ray runs as many at once as the cluster has CPUs (reusing the worker processes
between trials, which saves their imports; a trial's model is still bit for bit the one
``training.train`` trains with the same arguments, tested). Ray starts embedded here
(``--num-cpus``) unless ``--address`` or ``RAY_ADDRESS`` names a cluster. A trial
builds its envs itself from the plain dicts of its config (no env object is ever
pickled), trains in a scratch folder and reports every ``report_freq`` timesteps
through ``tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(run))``: the
run folder with its model, VecNormalize statistics and run.json, which is what
``training.train --resume`` continues from. A trial that fails is retried from its
latest checkpoint (``--max-failures``); ``--resume`` restores the sweep with
``Tuner.restore``: finished trials are kept, unfinished ones continue from their
checkpoints. Finished trials come back from Tune's storage as normal run folders
``OUT/<variant>-s<seed>`` (``python -m training.compare --policy "gains=OUT/gains-s0,..."``),
with one row per trial in ``OUT/sweep.csv`` and ``OUT/sweep.json``.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from auv_gym import registry
from training import atomic
from training.agents import hyperparameters
from training.agents.algorithms import ALGOS
from training.agents.resume import read_run, resumable

VARIANT_KEYS = {
    "env_id": "AUVDepth-v1",
    "algo": "ppo",
    "base": None,
    "residual_mode": None,
    "env_kwargs": {},
    "overrides": {},
    "timesteps": None,
    "eval_suite": None,
    "eval_cases": None,
    "eval_freq": 20_000,
    "checkpoint_freq": None,
    "report_freq": 50_000,
}
"""The keys of a variant and their defaults (``None`` timesteps: the YAML's
``n_timesteps``; ``None`` residual mode: the env's first; ``None`` checkpoint_freq:
``report_freq``)."""

ROW_KEYS = ("trial", "variant", "seed", "status", "timesteps", "eval_mean_reward", "best_eval_mean_reward",
            "wall_time_s", "run_dir", "checkpoint", "error")


# --------------------------------------------------------------------------- the sweep file


def load_sweep(path: Path | str | dict[str, Any]) -> dict[str, Any]:
    """The sweep file (or dict) with every variant resolved: ``{"name", "seeds",
    "variants": [{"name", **VARIANT_KEYS}, ...]}``; a ValueError names a bad key or value."""
    raw = yaml.safe_load(Path(path).read_text()) if not isinstance(path, dict) else dict(path)
    unknown = set(raw) - {"name", "seeds", "defaults", "variants"}
    if unknown:
        raise ValueError(f"sweep: unknown top-level keys {sorted(unknown)}")
    name = str(raw.get("name") or (Path(path).stem if not isinstance(path, dict) else "sweep"))
    seeds = raw.get("seeds", [0])
    if isinstance(seeds, int):
        seeds = list(range(seeds))
    if not seeds or len(set(seeds)) != len(seeds) or not all(isinstance(s, int) for s in seeds):
        raise ValueError(f"sweep: seeds must be distinct integers (or a count), got {seeds!r}")
    defaults = raw.get("defaults") or {}
    variants = raw.get("variants") or {}
    if not isinstance(variants, dict) or not variants:
        raise ValueError("sweep: 'variants' must map names to training arguments")
    resolved = [_variant(str(v), {**defaults, **(variants[v] or {})}) for v in variants]
    return {"name": name, "seeds": [int(s) for s in seeds], "variants": resolved}


def _variant(name: str, given: dict[str, Any]) -> dict[str, Any]:
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.+-]*", name):
        raise ValueError(f"sweep: variant name {name!r} must be a plain file name (letters, digits, _ . + -)")
    unknown = set(given) - set(VARIANT_KEYS)
    if unknown:
        raise ValueError(f"sweep: variant {name!r}: unknown keys {sorted(unknown)}; known: {sorted(VARIANT_KEYS)}")
    v = {"name": name, **VARIANT_KEYS, **given}
    spec = registry.spec(v["env_id"])
    if v["algo"] not in ALGOS:
        raise ValueError(f"sweep: variant {name!r}: unknown algo {v['algo']!r}; choose one of {list(ALGOS)}")
    v["residual_mode"] = v["residual_mode"] or next(iter(spec.residual_variants), "force")
    if v["base"] is not None:
        spec.residual(v["residual_mode"])  # a ConfigError names the env's modes
    overrides = dict(v["overrides"] or {})
    if isinstance(overrides.get("policy_kwargs"), str):  # the YAML files' dict(...) strings
        overrides.update(hyperparameters.parse_overrides([f"policy_kwargs={overrides['policy_kwargs']}"]))
    v["overrides"], v["env_kwargs"] = overrides, dict(v["env_kwargs"] or {})
    for key in ("timesteps", "eval_cases", "eval_freq", "checkpoint_freq", "report_freq"):
        if v[key] is not None:
            v[key] = int(v[key])
    v["checkpoint_freq"] = v["checkpoint_freq"] or v["report_freq"]
    return v


def run_name(variant: str, seed: int) -> str:
    """The run folder (and Tune trial) name of one (variant, seed)."""
    return f"{variant}-s{seed}"


# --------------------------------------------------------------------------- the trial


def trainable(config: dict[str, Any]) -> None:
    """One (variant, seed) trial: ``training.train`` into a scratch folder, reporting
    (and checkpointing the run folder) every ``report_freq`` timesteps; continues from
    the trial's latest checkpoint when Tune restores or retries it."""
    import torch
    from ray import tune

    from training.agents.train import train

    torch.set_num_threads(1)
    v, seed = config["variants"][config["variant"]], int(config["seed"])
    checkpoint = tune.get_checkpoint()
    with tempfile.TemporaryDirectory(prefix=f"{run_name(v['name'], seed)}-") as scratch:
        run = Path(scratch) / run_name(v["name"], seed)
        if checkpoint is not None:
            checkpoint.to_directory(str(run))
        resume = resumable(run)
        n_envs = int(_params(v)["n_envs"])
        report = _ReportCallback(run, max(1, v["report_freq"] // n_envs))
        common = {"eval_cases": v["eval_cases"], "eval_freq": v["eval_freq"],
                  "checkpoint_freq": v["checkpoint_freq"], "callback": report}
        if resume:
            train(run, resume=True, eval_suite=v["eval_suite"], **common)
        else:
            train(run, env_id=v["env_id"], base=v["base"], residual_mode=v["residual_mode"], seed=seed,
                  timesteps=v["timesteps"], algo=v["algo"], overrides=v["overrides"],
                  env_kwargs=v["env_kwargs"], eval_suite=v["eval_suite"], **common)
        tune.report({**run_metrics(run), "done": True}, checkpoint=tune.Checkpoint.from_directory(str(run)))


def _params(v: dict[str, Any]) -> dict[str, Any]:
    path = hyperparameters.default_file(v["algo"])
    return {**hyperparameters.load(v["env_id"], residual=v["base"] is not None, path=path, mode=v["residual_mode"]),
            **v["overrides"]}


def run_metrics(run: Path) -> dict[str, Any]:
    """What a trial reports: timesteps so far, the latest and the best validation mean
    reward (NaN before the first evaluation) and the wall time of a finished run."""
    record = read_run(run)
    out: dict[str, Any] = {"timesteps": int(record.get("completed_timesteps", 0)),
                           "eval_mean_reward": float("nan"), "best_eval_mean_reward": float("nan"),
                           "wall_time_s": float(record.get("wall_time_s", float("nan")))}
    if (run / "evaluations.npz").exists():
        with np.load(run / "evaluations.npz") as data:
            means = data["results"].mean(axis=1)
        if means.size:
            out["eval_mean_reward"], out["best_eval_mean_reward"] = float(means[-1]), float(means.max())
    return out


def _ReportCallback(run: Path, every: int):
    """An SB3 callback: every ``every`` calls, saves the state ``--resume`` continues
    from and reports it to Tune with the run folder as the checkpoint."""
    from ray import tune
    from stable_baselines3.common.callbacks import BaseCallback

    from training.agents.resume import save_progress

    class ReportCallback(BaseCallback):
        def _on_step(self) -> bool:
            if self.n_calls % every == 0:
                save_progress(self.model, run)
                tune.report({**run_metrics(run), "done": False},
                            checkpoint=tune.Checkpoint.from_directory(str(run)))
            return True

    return ReportCallback()


def trial_name(trial: Any) -> str:
    """Tune trial (and trial folder) names: ``<variant>-s<seed>``."""
    return run_name(trial.config["variant"], trial.config["seed"])


# --------------------------------------------------------------------------- the driver


def build_tuner(sweep: dict[str, Any], storage_path: Path | str, max_failures: int = 1, verbose: int = 1,
                callbacks: list[Any] | None = None, max_concurrent: int | None = None, resume: bool = False,
                trainable_fn: Any = None) -> Any:
    """The ``tune.Tuner`` of a loaded sweep (``Tuner.restore`` of its experiment
    folder ``storage_path/name`` with ``resume``). ``callbacks`` (Tune callbacks),
    ``max_concurrent`` and ``trainable_fn`` (a wrapper of :func:`trainable`) are for
    library use and tests."""
    from ray import tune

    from training.distributed.session import storage_uri

    fn = tune.with_resources(trainable_fn or trainable, {"cpu": 1})
    storage = storage_uri(storage_path)
    experiment = f"{storage.rstrip('/')}/{sweep['name']}"
    if resume:
        if not tune.Tuner.can_restore(experiment):
            raise SystemExit(f"nothing to resume at {experiment}")
        return tune.Tuner.restore(experiment, trainable=fn, resume_unfinished=True, resume_errored=True)
    if tune.Tuner.can_restore(experiment):
        raise SystemExit(f"{experiment} holds a sweep already: pass --resume to continue it, "
                         "or another --storage-path")
    return tune.Tuner(
        fn,
        # The grid is over names (the progress table shows them); each trial's config also
        # holds every variant's settings, so a restored sweep needs no sweep file.
        param_space={"variant": tune.grid_search([v["name"] for v in sweep["variants"]]),
                     "seed": tune.grid_search(sweep["seeds"]),
                     "variants": {v["name"]: v for v in sweep["variants"]}},
        tune_config=tune.TuneConfig(trial_name_creator=trial_name, trial_dirname_creator=trial_name,
                                    max_concurrent_trials=max_concurrent, reuse_actors=True),
        run_config=tune.RunConfig(
            name=sweep["name"], storage_path=storage, verbose=verbose, callbacks=callbacks,
            failure_config=tune.FailureConfig(max_failures=max_failures),
            checkpoint_config=tune.CheckpointConfig(num_to_keep=2),
        ),
    )


def collect(results: Any, out: Path) -> list[dict[str, Any]]:
    """Copies every finished trial's final checkpoint to ``out/<variant>-s<seed>`` (a
    normal run folder) and writes one row per trial to ``out/sweep.csv`` and ``sweep.json``."""
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for result in results:
        config, metrics = result.config, result.metrics or {}
        name = run_name(config["variant"], config["seed"])
        done = result.error is None and bool(metrics.get("done")) and result.checkpoint is not None
        row: dict[str, Any] = {"trial": name, "variant": config["variant"], "seed": config["seed"],
                               "status": "done" if done else ("error" if result.error else "unfinished"),
                               "run_dir": "", "checkpoint": result.checkpoint.path if result.checkpoint else "",
                               "error": "" if result.error is None else str(result.error).splitlines()[0][:300]}
        for key in ("timesteps", "eval_mean_reward", "best_eval_mean_reward", "wall_time_s"):
            row[key] = metrics.get(key, "")
        if done:
            target = out / name
            staging = out / f".{name}.incoming"
            shutil.rmtree(staging, ignore_errors=True)
            result.checkpoint.to_directory(str(staging))
            shutil.rmtree(target, ignore_errors=True)
            staging.rename(target)
            row["run_dir"] = str(target)
        rows.append(row)
    rows.sort(key=lambda r: (str(r["variant"]), int(r["seed"])))
    with atomic.atomic_path(out / "sweep.csv") as tmp, tmp.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, ROW_KEYS)
        writer.writeheader()
        writer.writerows(rows)
    atomic.write_text(out / "sweep.json", json.dumps(rows, indent=2, default=str))
    return rows


def run_sweep(sweep: dict[str, Any] | Path | str, out: Path, storage_path: Path | str | None = None,
              address: str | None = None, num_cpus: int | None = None, resume: bool = False,
              max_failures: int = 1, verbose: int = 1, **tuner_kwargs: Any) -> list[dict[str, Any]]:
    """Runs (or with ``resume`` continues) a sweep; returns the rows of ``out/sweep.csv``.
    ``storage_path`` defaults to ``out/ray``."""
    from training.distributed.session import ray_session

    sweep = sweep if isinstance(sweep, dict) and "variants" in sweep and isinstance(sweep["variants"], list) \
        else load_sweep(sweep)
    out = Path(out)
    storage = storage_path if storage_path is not None else out / "ray"
    with ray_session(address, num_cpus):
        tuner = build_tuner(sweep, storage, max_failures=max_failures, verbose=verbose, resume=resume,
                            **tuner_kwargs)
        results = tuner.fit()
        return collect(results, out)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.sweep", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("sweep", type=Path, help="the sweep file (YAML)")
    p.add_argument("--out", type=Path, default=None, help="run folders and sweep.csv (default: runs/sweeps/NAME)")
    p.add_argument("--storage-path", default=None,
                   help="Tune's storage (checkpoints, experiment state): a local folder, or on a cluster a shared "
                        "one (NFS) or a URI such as s3://bucket/sweeps (default: OUT/ray)")
    p.add_argument("--address", default=None,
                   help="a Ray cluster to join (default: RAY_ADDRESS, else Ray started here)")
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of the Ray started here (default: all)")
    p.add_argument("--resume", action="store_true", help="continue the interrupted sweep (Tuner.restore)")
    p.add_argument("--max-failures", type=int, default=1, help="retries of a failed trial, from its latest checkpoint")
    p.add_argument("--timesteps", type=int, default=None, help="override every variant's timesteps (smoke runs)")
    p.add_argument("--quiet", action="store_true", help="no Tune progress table")
    args = p.parse_args(argv)
    sweep = load_sweep(args.sweep)
    if args.timesteps is not None:
        for v in sweep["variants"]:
            v["timesteps"] = args.timesteps
    out = args.out or Path("runs/sweeps") / sweep["name"]
    rows = run_sweep(sweep, out, storage_path=args.storage_path, address=args.address, num_cpus=args.num_cpus,
                     resume=args.resume, max_failures=args.max_failures, verbose=0 if args.quiet else 1)
    width = max(len(r["trial"]) for r in rows)
    for r in rows:
        print(f"{r['trial']:<{width}}  {r['status']:<10}  {r['timesteps']!s:>9} steps  "
              f"best eval {r['best_eval_mean_reward']!s:>10}  {r['run_dir'] or r['error']}")
    bad = [r for r in rows if r["status"] != "done"]
    print(f"{len(rows) - len(bad)}/{len(rows)} trials done; run folders and sweep.csv in {out}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
