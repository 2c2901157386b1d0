#!/usr/bin/env bash
# Sets up everything and runs the main job: reproduce Papers A and B, train residual
# PPO (over ct-aftc-dzc) and PPO from scratch on AUVDepth-v0 for three seeds, compare
# them with the classical controllers on the test suite and write the report
# (runs/main/compare/report.md). About 5 minutes on 2 CPU cores once torch is cached.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/python-env.sh
install_project train
"$PY" -m auv_gym.papers a --out runs/main/paper_a --csv-every 10
"$PY" -m auv_gym.papers b --out runs/main/paper_b
"$PY" -m training.pipeline --budget quick --seeds 3 --out runs/main
