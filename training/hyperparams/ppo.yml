# PPO hyperparameters in rl-zoo3's schema, keyed by env id. "<env id>-residual"
# holds the overrides for residual agents (a base controller under the policy).
# Tune only on the validation suites (depth-val-v1 for v0, depth-val-v2 for v1).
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

# The fair benchmark: the same starting point, untuned (tune on depth-val-v2 only).
AUVDepth-v1: *auv_ppo
AUVDepth-v1-residual: *auv_residual
