"""Training, evaluation and tuning on top of ``auv_gym``, by role (not part of the wheel):

- ``agents/``: train one agent (``train``), the algorithms, the hyperparameters, the resume state;
- ``evaluation/``: policies, rollouts and metrics, statistics, the comparison and its report, videos;
- ``tuning/``: the tuning score and search spaces, the RL tuner (``tune``), the classical one;
- ``analysis/``: headroom, the IAE-TV frontier, the table of variants;
- ``distributed/``: Ray (the ``sweep`` extra): starting it, the sweep, the Ray tuner and comparison;
- ``pipeline`` (the main job), ``export`` (policies for the Rust core), ``make_suite`` (suites);
- data: ``hyperparams/`` (the YAML entries), ``sweeps/`` (sweep files), ``pretrained/`` (shipped runs).

``python -m training --help`` lists the commands (``training.commands``); each also runs
as ``python -m training.<command>``, through a shim where its module moved.
"""
