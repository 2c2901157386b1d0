#!/usr/bin/env bash
# Sets up everything (the package with its test and train extras, built in release
# mode by maturin) and runs every test: Rust lints and unit tests, then pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
export MATURIN_NO_INSTALL_RUST=1
python3 -m pip install --quiet -e ".[test,train]"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
cargo test --quiet
python3 -m pytest
