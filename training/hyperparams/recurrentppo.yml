# RecurrentPPO hyperparameters (sb3-contrib: PPO with an LSTM policy, MlpLstmPolicy) in
# rl-zoo3's schema, keyed by env id; "<env id>-residual" holds the overrides for residual
# agents. A recurrent policy can infer what one observation does not show (a delay, a
# drifting bias, a failed thruster) from the episode so far; an observation history
# (env_kwargs: {observation: {history: N}}, or --history N) is the feed-forward
# alternative. Untuned starting points, PPO's settings with a small LSTM. Tune only on
# the validation suites: python -m training.tune --env ID --algo recurrentppo ...
AUVDepth-v0: &auv_rppo
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: MlpLstmPolicy
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[64, 64], lstm_hidden_size=64)"

AUVDepth-v0-residual: &auv_residual
  # Start close to the base controller: a small initial exploration noise.
  policy_kwargs: "dict(net_arch=[64, 64], lstm_hidden_size=64, log_std_init=-2.0)"

AUVDepth-v1: *auv_rppo
AUVDepth-v1-residual: *auv_residual
AUVDepth-v2: *auv_rppo
AUVDepth-v2-residual: *auv_residual

# ROV episodes are 600 agent steps (30 s at 20 Hz).
ROVPositioning-v0: &rov_rppo
  <<: *auv_rppo
  n_steps: 512
ROVPositioning-v0-residual: *auv_residual
ROVPositioning-v1: *rov_rppo
ROVPositioning-v1-residual: *auv_residual
ROVPositioning-v2: *rov_rppo
ROVPositioning-v2-residual: *auv_residual
