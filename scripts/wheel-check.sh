#!/usr/bin/env bash
# Builds the package's wheel into dist/ and checks that it installs and runs without a
# Rust toolchain: a fresh venv holding only the wheel and its dependencies, cargo off
# PATH, then scripts/wheel_smoke.py (every env; suite cases; two classical controllers
# compared; no torch) and the golden traces of the paper scenarios and the suites' first
# cases, against the hashes recorded on this repository's glibc (the wheel links the
# system libm, so on another glibc the last bits may differ: README, "Install from a wheel").
#
# The wheel is abi3 (one wheel for CPython >= 3.10). Its manylinux tag is the oldest the
# build honestly claims: maturin audits the extension's versioned glibc symbols and
# refuses a tag they exceed (here libm's GLIBC_2.35 symbols: manylinux_2_35). Set
# AUV_WHEEL_COMPATIBILITY to ask for another tag (a lower one needs an older build host
# or maturin's zig linker, which links an older libm).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/python-env.sh
tag=${AUV_WHEEL_COMPATIBILITY:-manylinux_2_35}
rm -rf dist
MATURIN_PEP517_ARGS="--compatibility $tag" "$PY" -m pip wheel --quiet --disable-pip-version-check --no-deps -w dist .
wheel=$(ls dist/auv_gym-*.whl)
echo "built $wheel ($(du -k "$wheel" | cut -f1) KiB)"

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
base=$("$PY" -c 'import sys; print(getattr(sys, "_base_executable", sys.executable))')
"$base" -m venv "$work/venv"
"$work/venv/bin/python" -m pip install --quiet --disable-pip-version-check "$wheel" pytest
# Outside the checkout, so `import auv_gym` can only find the wheel; cargo off PATH.
cp scripts/wheel_smoke.py tests/test_golden.py "$work/"
mkdir -p "$work/golden" && cp tests/golden/traces.json "$work/golden/"
clean_path="$work/venv/bin:/usr/bin:/bin"
(cd "$work" && env -u VIRTUAL_ENV PATH="$clean_path" python wheel_smoke.py)
(cd "$work" && env -u VIRTUAL_ENV PATH="$clean_path" python -m pytest -q -p no:cacheprovider -p no:warnings test_golden.py \
    -k "paper or case1 or case2 or 000")
echo "wheel check passed: $wheel"
