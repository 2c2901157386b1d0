#!/usr/bin/env bash
# Sets up everything (the package with its test, train and sweep extras, built in release
# mode by maturin) and runs every test: Rust lints and unit tests, pytest, then the wheel.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/python-env.sh
install_project test,train,sweep
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
cargo test --quiet
# One pytest worker per core, at most 4 (each imports torch): 2321 tests took 229 s on
# 2 cores against 368 s in one process.
"$PY" -m pytest -n auto --maxprocesses 4
# The wheel: built, installed into a fresh venv without cargo on PATH, smoke-tested
# (scripts/wheel-check.sh, about 30 s after the build above).
bash scripts/wheel-check.sh
