# The v0 study's training grid (training.pipeline --study v0 --budget quick) as a sweep: residual PPO
# over ct-aftc-dzc and PPO from scratch on AUVDepth-v0, 3 seeds, 300 k steps each.
#
#   python -m training.sweep training/sweeps/v0-grid.yaml --out runs/sweeps/v0-grid
#   python -m training.compare --out runs/sweeps/v0-grid/compare --policy ct-aftc-dzc \
#       --policy "PPO residual=runs/sweeps/v0-grid/residual-s0,runs/sweeps/v0-grid/residual-s1,runs/sweeps/v0-grid/residual-s2" \
#       --policy "PPO scratch=runs/sweeps/v0-grid/scratch-s0,runs/sweeps/v0-grid/scratch-s1,runs/sweeps/v0-grid/scratch-s2"
name: v0-grid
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
