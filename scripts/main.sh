#!/usr/bin/env bash
# Sets up everything and runs the main job: reproduce Papers A and B, then the fair
# benchmark: train the best learned variant of each env (PPO gain scheduling over the
# strongest tuned classical controller) for three seeds at a reduced budget, compare
# them with every classical controller, the tuned presets and the oracle on the v2
# test suites and write the reports (runs/main/compare_fair*/report.md), then every
# classical controller on the v3 condition suites (runs/main/conditions_v3/) and the
# hindsight bound on 12 v3 test cases per -v2 env (runs/main/bound_v3/).
# About 6 to 7 minutes on 2 CPU cores from a fresh clone once torch is cached (371 s,
# 375 s, 395 s and 428 s measured on 2026-12-15).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/python-env.sh
install_project train
"$PY" -m auv_gym.papers a --out runs/main/paper_a --csv-every 10
"$PY" -m auv_gym.papers b --out runs/main/paper_b
"$PY" -m training.pipeline --budget quick --seeds 3 --out runs/main
