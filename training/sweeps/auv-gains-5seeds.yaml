# Five seeds of residual PPO in gains mode on the strongest AUV baseline (ct-aftc-tuned),
# on the fair benchmark (AUVDepth-v1), beside the same agent in force mode:
#
#   python -m training.sweep training/sweeps/auv-gains-5seeds.yaml --out runs/sweeps/auv-gains-5seeds
#   python -m training.compare --suite depth-test-v2 --out runs/sweeps/auv-gains-5seeds/compare \
#       --policy ct-aftc-tuned \
#       --policy "PPO gains=runs/sweeps/auv-gains-5seeds/gains-s0,runs/sweeps/auv-gains-5seeds/gains-s1,..."
#
# 10 trials of 300 k steps: on 2 CPUs two run at a time; on a cluster, as many as it has CPUs.
name: auv-gains-5seeds
seeds: [0, 1, 2, 3, 4]
defaults:
  env_id: AUVDepth-v1
  algo: ppo
  base: ct-aftc-tuned
  timesteps: 300000
  eval_cases: 8          # of the env's validation suite (depth-val-v2)
  eval_freq: 50000
  report_freq: 50000     # a Tune report with a checkpoint of the run folder
variants:
  gains:
    residual_mode: gains
  force:
    residual_mode: force
