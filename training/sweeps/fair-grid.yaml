# The fair study of training.pipeline (--budget full --seeds 5) as a sweep: PPO gain
# scheduling over the strongest tuned classical controller of each env, 5 seeds,
# 300 k steps each, with the tuned hyperparameters of hyperparams/ppo.yml
# (<env>-residual-gains entries, picked up by training.train for residual_mode gains).
#
#   python -m training.sweep training/sweeps/fair-grid.yaml --out runs/sweeps/fair
#   python -m training.compare --suite depth-test-v2 --out runs/sweeps/fair/compare --policy ct-aftc-tuned \
#       --policy "PPO gains=runs/sweeps/fair/auv-ppo-gains-s0,...,runs/sweeps/fair/auv-ppo-gains-s4"
name: fair-grid
seeds: [0, 1, 2, 3, 4]
defaults:
  algo: ppo
  residual_mode: gains
  timesteps: 300000
  eval_cases: 16
  eval_freq: 50000
  report_freq: 75000
variants:
  auv-ppo-gains:
    env_id: AUVDepth-v1
    base: ct-aftc-tuned
  rov-ppo-gains:
    env_id: ROVPositioning-v1
    base: afsmc-tuned
