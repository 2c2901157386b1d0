"""The README commands' Python selection (scripts/python-env.sh), run in temporary
folders: an active venv is used as it is; without one a project-local .venv is
created once and reused; a python3 without venv support fails with the Debian hint;
installs go through pip when uv is absent."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "python-env.sh"


def run(project: Path, body: str, **env: str) -> subprocess.CompletedProcess[str]:
    base = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "CONDA_PREFIX", "PYTHON")}
    # A PATH with the basic tools but without uv, so the pip fallback is what runs.
    tools = project / "tools"
    tools.mkdir(exist_ok=True)
    for name in ("bash", "rm", "dirname", "cat", "echo"):
        found = shutil.which(name)
        if found and not (tools / name).exists():
            (tools / name).symlink_to(found)
    base["PATH"] = str(tools)
    return subprocess.run(
        ["bash", "-c", f"set -euo pipefail; source {SCRIPT}; {body}"],
        cwd=project, env={**base, **env}, capture_output=True, text=True, timeout=120,
    )


def fake_python(folder: Path, venv_works: bool = True) -> Path:
    """A python3 stand-in: passes the version check, records pip calls, and can refuse venv."""
    folder.mkdir(parents=True, exist_ok=True)
    exe = folder / "python3"
    exe.write_text(
        "#!/bin/bash\n"
        'if [ "$1" = "-c" ]; then exit 0; fi\n'
        'if [ "$1 $2" = "-m venv" ]; then\n'
        + ('  mkdir -p "$3/bin" && ln -s "$0" "$3/bin/python"; exit 0\n' if venv_works else "  exit 1\n")
        + "fi\n"
        f'echo "$@" >> "{folder}/calls"\n'
    )
    exe.chmod(exe.stat().st_mode | stat.S_IEXEC)
    return exe


def test_without_an_active_venv_a_project_venv_is_created_once_and_reused(tmp_path):
    first = run(tmp_path, 'echo "PY=$PY"', PYTHON=sys.executable)
    assert first.returncode == 0, first.stderr
    assert f"PY={tmp_path}/.venv/bin/python" in first.stdout
    assert "creating the project's virtual environment" in first.stderr
    assert (tmp_path / ".venv" / "bin" / "python").exists()
    assert (tmp_path / ".venv" / "pyvenv.cfg").exists()
    again = run(tmp_path, 'echo "PY=$PY"', PYTHON=sys.executable)
    assert again.returncode == 0 and f"PY={tmp_path}/.venv/bin/python" in again.stdout
    assert "creating" not in again.stderr


def test_an_active_venv_is_used_and_no_project_venv_is_made(tmp_path):
    active = tmp_path / "active"
    fake_python(active / "bin").rename(active / "bin" / "python")
    out = run(tmp_path, 'echo "PY=$PY"; install_project test,train', VIRTUAL_ENV=str(active))
    assert out.returncode == 0, out.stderr
    assert f"PY={active}/bin/python" in out.stdout
    assert not (tmp_path / ".venv").exists()
    calls = (active / "bin" / "calls").read_text()
    assert "-m pip install" in calls and "-e .[test,train]" in calls


def test_a_python_without_venv_support_fails_with_the_debian_hint(tmp_path):
    broken = fake_python(tmp_path / "broken", venv_works=False)
    out = run(tmp_path, 'echo "PY=$PY"', PYTHON=str(broken))
    assert out.returncode == 1
    assert "apt-get install python3-venv" in out.stderr
    assert not (tmp_path / ".venv").exists(), "a half-made .venv must not be left behind"


def test_a_missing_python_is_named(tmp_path):
    out = run(tmp_path, "true", PYTHON="python3.99-does-not-exist")
    assert out.returncode == 1 and "no python3.99-does-not-exist on PATH" in out.stderr


@pytest.mark.parametrize("script", ["main.sh", "test-all.sh"])
def test_the_readme_commands_source_the_selection(script):
    text = (SCRIPT.parent / script).read_text()
    assert "source scripts/python-env.sh" in text and "install_project" in text
    assert "pip install" not in text, "installs must go through install_project"
