"""What trains an agent: ``train`` (one run folder), ``algorithms`` (PPO, SAC, TQC by
name, loading a run's model), ``hyperparameters`` (the YAML entries of
``training/hyperparams/``) and ``resume`` (the state ``--resume`` continues from)."""
