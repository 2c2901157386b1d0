from training.commands import alias

alias(__name__, "training.analysis.condition_suites")
