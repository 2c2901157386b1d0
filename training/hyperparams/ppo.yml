# PPO hyperparameters in rl-zoo3's schema, keyed by env id. "<env id>-residual"
# holds the overrides for residual agents (a base controller under the policy).
# Tune only on the validation suites (depth-val-v1 for v0, depth-val-v2 and
# rov-val-v2 for v1): python -m training.tune --env ID --algo ppo --residual-mode MODE
AUVDepth-v0: &auv_ppo
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: MlpPolicy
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
  policy_kwargs: "dict(net_arch=[64, 64])"

AUVDepth-v0-residual: &auv_residual
  # Start close to the base controller: a small initial exploration noise.
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-2.0)"

# The fair benchmark: the same starting point (training.tune writes tuned entries here).
AUVDepth-v1: *auv_ppo
AUVDepth-v1-residual: *auv_residual

# ROV episodes are 600 agent steps (30 s at 20 Hz).
ROVPositioning-v0: &rov_ppo
  <<: *auv_ppo
  n_steps: 512
ROVPositioning-v0-residual: *auv_residual
ROVPositioning-v1: *rov_ppo
ROVPositioning-v1-residual: *auv_residual
