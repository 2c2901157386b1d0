"""The Optuna study of ``training.tune`` (TPE sampler, median pruner) in its storage, a
journal file or an RDB URL, so a search resumes and several workers, or the Ray
tuner, share it."""

from __future__ import annotations

import argparse
import json
import zlib
from pathlib import Path
from typing import Any

from training.agents import hyperparameters


def open_storage(path: str | Path | None) -> Any:
    """The study's storage: an RDB URL (``sqlite:///...``) as Optuna opens it, a journal
    file otherwise (its folder created), in memory for None."""
    import optuna

    if path is None:
        return None
    if "://" in str(path):
        return optuna.storages.get_storage(str(path))
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    repair_journal(Path(path))
    return JournalStorage(JournalFileBackend(str(path)))


def repair_journal(path: Path) -> int:
    """Drops a last line that a kill cut short from the Optuna journal ``path`` (with a
    warning naming the file); returns the bytes dropped. Optuna reads such a file but
    then fails obscurely, and would append new records to the broken line. The trial
    whose record was cut stays RUNNING, as any trial of a killed search does."""
    import warnings

    from optuna.storages.journal import JournalFileSymlinkLock

    if not path.exists():
        return 0
    # Under Optuna's own write lock: a worker sharing the journal may be mid-record.
    lock = JournalFileSymlinkLock(str(path))
    lock.acquire()
    try:
        data = path.read_bytes()
        if not data or data.endswith(b"\n"):
            return 0
        keep = data.rfind(b"\n") + 1
        with open(path, "r+b") as fh:
            fh.truncate(keep)
    finally:
        lock.release()
    warnings.warn(f"{path}: dropped an incomplete last record ({len(data) - keep} bytes) left by an "
                  "interrupted write; the search resumes from the records before it", stacklevel=2)
    return len(data) - keep


def study_name(args: argparse.Namespace) -> str:
    """``--study``, or ``env/algo/mode/base``."""
    return args.study or f"{args.env}/{args.algo}/{args.residual_mode}/{args.base}"


def sampler_seed(args: argparse.Namespace, offset: int = 0) -> int:
    """The TPE sampler's seed: ``--seed`` plus ``offset`` (a worker's, or the trials a
    resumed Ray search has done), plus a number drawn from the study's name, so two
    studies (two envs, algorithms or modes) do not draw the same startup trials. With
    ``--shared-seed`` the name is left out: every study seeded alike, as the tuned
    entries of ``training/hyperparams`` from before 2026-12-25 were."""
    own = 0 if getattr(args, "shared_seed", False) else zlib.crc32(study_name(args).encode())
    return (args.seed + offset + own) % 2**32


def open_study(args: argparse.Namespace, worker: int = 0) -> Any:
    """The study of ``training.tune``'s parsed arguments, created where it does not exist
    yet; ``worker`` offsets the sampler's seed."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna.create_study(
        study_name=study_name(args), storage=open_storage(args.storage), load_if_exists=True,
        direction="minimize",
        # Each worker its own sampler stream: with one seed they would draw the same trials.
        sampler=optuna.samplers.TPESampler(seed=sampler_seed(args, 1000 * worker), n_startup_trials=args.startup),
        pruner=optuna.pruners.MedianPruner(n_startup_trials=args.startup, n_warmup_steps=args.timesteps // 3),
    )


def trial_n_envs(args: argparse.Namespace) -> int:
    """The number of training envs of the study's trials (their YAML entry's ``n_envs``)."""
    params = hyperparameters.load(args.env, True, hyperparameters.default_file(args.algo), args.residual_mode)
    return int(params["n_envs"])


TRIAL_ATTRS = "tuning.json"
"""A trial's run folder keeps its attributes here (run folder, env keywords, scores): the
Ray path's only record of them, the serial path's copy of its Optuna user attributes."""


def trial_attrs(trial: Any, out: Path | str) -> dict[str, Any]:
    """A finished trial's attributes: its Optuna user attributes, over what its run
    folder ``OUT/trial-<number>`` keeps in ``tuning.json`` (all a Ray trial has)."""
    path = Path(out) / f"trial-{trial.number}" / TRIAL_ATTRS
    stored = json.loads(path.read_text()) if path.is_file() else {}
    return {**stored, **trial.user_attrs}
