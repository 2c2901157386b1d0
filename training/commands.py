"""The commands of ``python -m training <command>``, each the ``main`` of one module.

Every command also runs under its own module name, ``python -m training.<command>``
(what the README, RESULTS.md and the provenance strings name): where the module lives
in a subpackage, ``training/<command>.py`` is a shim, one call of :func:`alias`.
"""

from __future__ import annotations

import importlib
import sys
from dataclasses import dataclass
from types import ModuleType


@dataclass(frozen=True)
class Command:
    name: str
    module: str
    """The module whose ``main(argv)`` runs it."""
    summary: str
    """Its line in ``python -m training --help``."""


COMMANDS: tuple[Command, ...] = (
    # In the order of a study: run it, train, evaluate, tune, analyse, scale out, ship.
    Command("pipeline", "training.pipeline",
            "the main job: train the learned variants for several seeds, compare them on the test suites"),
    Command("train", "training.agents.train",
            "train one agent (PPO, SAC or TQC), from scratch or residual on a classical controller"),
    Command("compare", "training.evaluation.compare",
            "every policy on the same cases of a suite: report, bootstrap intervals, the claim"),
    Command("video", "training.evaluation.video",
            "a video of a classical controller or a trained run on one case"),
    Command("tune", "training.tuning.rl",
            "Optuna search of an agent's hyperparameters on a validation suite (--ray: on Ray Tune)"),
    Command("tune_classical", "training.tuning.classical",
            "Optuna search of a classical controller's gains: the -tuned presets"),
    Command("tune_mpc", "training.tuning.mpc",
            "a grid of the MPC base's planner settings on a validation suite: the mpc-realistic-tuned preset"),
    Command("headroom", "training.analysis.headroom",
            "what a learned correction could gain: hindsight gains, a scripted schedule"),
    Command("bound", "training.analysis.bound",
            "the hindsight bound of each case: a sampling planner that knows the future, replayed in the env"),
    Command("mpc_base", "training.analysis.mpc_base",
            "the MPC base against the strongest classical controller on a test suite, read against the bound"),
    Command("frontier", "training.analysis.frontier",
            "the IAE-TV plot of tuned classical gains against learned runs"),
    Command("variants", "training.analysis.variants",
            "the table of learned runs scored against their base on the validation suite"),
    Command("conditions", "training.analysis.conditions",
            "classical controllers under each realistic condition (lag, sensing, events, sea) and all together"),
    Command("condition_suites", "training.analysis.condition_suites",
            "every classical controller on the v3 condition suites of a -v2 env: a table per condition"),
    Command("severity", "training.analysis.severity",
            "severity curves: J against each condition's strength, per classical controller"),
    Command("sweep", "training.distributed.sweep",
            "a grid of seeds x variants of train as Ray Tune trials, here or on a cluster"),
    Command("export", "training.export",
            "a trained actor as safetensors + JSON and ONNX, for the Rust core"),
    Command("make_suite", "training.make_suite",
            "generate a benchmark suite's explicit cases from the randomized ranges"),
)


def find(name: str) -> Command | None:
    """The command called ``name`` (``make-suite`` and ``make_suite`` alike)."""
    name = name.replace("-", "_")
    return next((c for c in COMMANDS if c.name == name), None)


def alias(name: str, target: str) -> None:
    """Make the shim module ``name`` stand for the module ``target``: imported, the shim
    becomes that module itself in ``sys.modules`` (every name of it, private ones and
    module attributes included, works under the old path); run as a script
    (``python -m training.<command>``), it runs the target's ``main``."""
    module: ModuleType = importlib.import_module(target)
    if name == "__main__":
        raise SystemExit(module.main())
    sys.modules[name] = module
