# The main job's training grid (training.pipeline --budget quick) as a sweep: residual PPO
# over ct-aftc-dzc and PPO from scratch on AUVDepth-v0, 3 seeds, 300 k steps each.
#
#   python -m training.sweep training/sweeps/main-grid.yaml --out runs/sweeps/main-grid
#   python -m training.compare --out runs/sweeps/main-grid/compare --policy ct-aftc-dzc \
#       --policy "PPO residual=runs/sweeps/main-grid/residual-s0,runs/sweeps/main-grid/residual-s1,runs/sweeps/main-grid/residual-s2" \
#       --policy "PPO scratch=runs/sweeps/main-grid/scratch-s0,runs/sweeps/main-grid/scratch-s1,runs/sweeps/main-grid/scratch-s2"
name: main-grid
seeds: 3                  # 0, 1, 2
defaults:
  env_id: AUVDepth-v0
  algo: ppo
  timesteps: 300000
  eval_cases: 8
  eval_freq: 50000
  report_freq: 75000      # the pipeline's checkpoint interval (a quarter of the budget)
variants:
  residual:
    base: ct-aftc-dzc
  scratch:
    base: null
