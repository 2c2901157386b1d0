#!/usr/bin/env bash
# Sets up everything (the package with its test, train and sweep extras, built in release
# mode by maturin) and runs every test: Rust lints and unit tests, then pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/python-env.sh
install_project test,train,sweep
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
cargo test --quiet
"$PY" -m pytest
