# TQC (sb3-contrib) hyperparameters in rl-zoo3's schema, keyed by env id ("<env id>-residual":
# overrides for residual agents). Off-policy gradient steps dominate the cost on a
# CPU: about 10x PPO's wall time per environment step here, so budgets are smaller.
AUVDepth-v0: &auv_tqc
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  normalize: true
  learning_rate: !!float 3e-4
  buffer_size: 200000
  batch_size: 256
  learning_starts: 10000
  train_freq: 1
  gradient_steps: 2
  gamma: 0.99
  tau: 0.005
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(net_arch=[64, 64], n_critics=2, n_quantiles=25)"

AUVDepth-v0-residual: &auv_residual
  # Critic warm-up on the base controller's transitions (actions ~ N(0, 0.1^2)),
  # then a policy that starts at the base with a small std.
  warmup_noise: 0.1
  residual_log_std: -2.0

AUVDepth-v1: *auv_tqc
AUVDepth-v1-residual: *auv_residual
ROVPositioning-v0: *auv_tqc
ROVPositioning-v0-residual: *auv_residual
ROVPositioning-v1: *auv_tqc
ROVPositioning-v1-residual: *auv_residual
