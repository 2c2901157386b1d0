from training.commands import alias

alias(__name__, "training.tuning.mpc")
