#!/usr/bin/env bash
# Sets up everything (the package with its test, train and sweep extras, built in release
# mode by maturin) and runs every test: Rust lints and unit tests, pytest, then the wheel.
# Each stage prints its wall time; the README's "The two commands" lists typical costs.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
stage() {
  local t0=$SECONDS
  "$@"
  echo "test-all: '$*' took $((SECONDS - t0)) s (total $((SECONDS - start)) s)" >&2
}
source scripts/python-env.sh
stage install_project test,train,sweep
stage cargo fmt --all -- --check
stage cargo clippy --workspace --all-targets --quiet -- -D warnings
# Release, as the wheel ships: every Rust test runs in about a minute (the debug build
# took 400 s to run them at opt-level 1).
stage cargo test --release --quiet
# One pytest worker per core, at most 4 (each imports torch): 2321 tests took 229 s on
# 2 cores against 368 s in one process. The Ray tests share one worker (xdist_group).
stage "$PY" -m pytest -n auto --maxprocesses 4 --dist loadgroup
# The wheel: built, installed into a fresh venv without cargo on PATH, smoke-tested
# (scripts/wheel-check.sh, about 30 s after the build above).
stage bash scripts/wheel-check.sh
