# Sourced by the README's commands: picks the Python to install into and sets PY.
#   - an active virtual environment ($VIRTUAL_ENV) or conda env ($CONDA_PREFIX): that one;
#   - otherwise a project-local .venv, created on first use (a stock Debian/Ubuntu
#     python3 refuses pip installs outside a venv, PEP 668).
# `install_project EXTRAS` then installs the package editable (built by maturin in
# release mode) with uv when it is on PATH, else with pip.

if [ -n "${VIRTUAL_ENV:-}" ] && [ -x "$VIRTUAL_ENV/bin/python" ]; then
  PY="$VIRTUAL_ENV/bin/python"
elif [ -n "${CONDA_PREFIX:-}" ] && [ -x "$CONDA_PREFIX/bin/python" ]; then
  PY="$CONDA_PREFIX/bin/python"
else
  if [ ! -x .venv/bin/python ]; then
    base=${PYTHON:-python3}
    command -v "$base" >/dev/null 2>&1 || { echo "error: no $base on PATH (Python >= 3.10 is needed)" >&2; exit 1; }
    echo "creating the project's virtual environment .venv with $("$base" --version 2>&1)" >&2
    if command -v uv >/dev/null 2>&1; then
      uv venv --quiet --seed --python "$base" .venv
    elif ! "$base" -m venv .venv; then
      rm -rf .venv
      echo "error: '$base -m venv' failed; on Debian/Ubuntu install it with: sudo apt-get install python3-venv" >&2
      exit 1
    fi
  fi
  PY="$PWD/.venv/bin/python"
fi
"$PY" -c 'import sys; sys.exit(sys.version_info < (3, 10))' || { echo "error: $PY is older than Python 3.10" >&2; exit 1; }
export MATURIN_NO_INSTALL_RUST=1

install_project() {
  if command -v uv >/dev/null 2>&1; then
    uv pip install --quiet --python "$PY" -e ".[$1]"
  else
    "$PY" -m pip install --quiet --disable-pip-version-check -e ".[$1]"
  fi
}
