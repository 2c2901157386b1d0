"""What tunes: ``objective`` (the score of a learned agent against its base), ``spaces``
(hyperparameter, problem-lever and controller-gain search spaces), ``study`` (the
Optuna study and its storage), and the two tuners: ``rl`` (``training.tune``, an
agent's hyperparameters) and ``classical`` (``training.tune_classical``, a
controller's gains, the ``-tuned`` presets)."""
