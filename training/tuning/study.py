"""The Optuna study of ``training.tune`` (TPE sampler, median pruner) in its storage, a
journal file or an RDB URL, so a search resumes and several workers, or the Ray
tuner, share it."""

from __future__ import annotations

import argparse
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
    return JournalStorage(JournalFileBackend(str(path)))


def study_name(args: argparse.Namespace) -> str:
    """``--study``, or ``env/algo/mode/base``."""
    return args.study or f"{args.env}/{args.algo}/{args.residual_mode}/{args.base}"


def open_study(args: argparse.Namespace, worker: int = 0) -> Any:
    """The study of ``training.tune``'s parsed arguments, created where it does not exist
    yet; ``worker`` offsets the sampler's seed."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna.create_study(
        study_name=study_name(args), storage=open_storage(args.storage), load_if_exists=True,
        direction="minimize",
        # Each worker its own sampler stream: with one seed they would draw the same trials.
        sampler=optuna.samplers.TPESampler(seed=args.seed + 1000 * worker, n_startup_trials=args.startup),
        pruner=optuna.pruners.MedianPruner(n_startup_trials=args.startup, n_warmup_steps=args.timesteps // 3),
    )


def trial_n_envs(args: argparse.Namespace) -> int:
    """The number of training envs of the study's trials (their YAML entry's ``n_envs``)."""
    params = hyperparameters.load(args.env, True, hyperparameters.default_file(args.algo), args.residual_mode)
    return int(params["n_envs"])
