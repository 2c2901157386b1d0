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

# Realistic conditions (the v3 suites): the same untuned starting point.
AUVDepth-v2: *auv_ppo
AUVDepth-v2-residual: *auv_residual
ROVPositioning-v2: *rov_ppo
ROVPositioning-v2-residual: *auv_residual

# --- tuned: AUVDepth-v1-residual-gains
AUVDepth-v1-residual-gains:
  learning_rate: 3.210577849550394e-05
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.0002726349171289782
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-3.8628427271098777)
  env_kwargs:
    reward:
      tracking: {tv_weight: 7.053763390632226e-06, effort_weight: 0.0019849129104771157}
    residual: {gain_range: 8.0}
  provenance: {study: AUVDepth-v1/ppo/gains/ct-aftc-tuned, suite: depth-val-v2, base: ct-aftc-tuned, trial: 2, score: 1.0294,
    trials: 11, timesteps_per_trial: 200000, seed: 0, date: '2026-12-15', command: python -m training.tune --env AUVDepth-v1
      --algo ppo --residual-mode gains --base ct-aftc-tuned --trials 11 --timesteps 200000 --startup 5 --seed 0}
# --- end: AUVDepth-v1-residual-gains

# --- tuned: ROVPositioning-v1-residual-gains
ROVPositioning-v1-residual-gains:
  learning_rate: 3.210577849550394e-05
  n_steps: 512
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.0002726349171289782
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-3.8628427271098777)
  env_kwargs:
    reward:
      tracking: {tv_weight: 7.053763390632226e-06, effort_weight: 0.0019849129104771157}
    residual: {gain_range: 8.0}
  provenance: {study: ROVPositioning-v1/ppo/gains/afsmc-tuned, suite: rov-val-v2, base: afsmc-tuned, trial: 2, score: 1.0391,
    trials: 7, timesteps_per_trial: 200000, seed: 0, date: '2026-12-15', command: python -m training.tune --env ROVPositioning-v1
      --algo ppo --residual-mode gains --base afsmc-tuned --trials 7 --timesteps 200000 --startup 5 --seed 0}
# --- end: ROVPositioning-v1-residual-gains
