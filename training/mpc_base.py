from training.commands import alias

alias(__name__, "training.analysis.mpc_base")
