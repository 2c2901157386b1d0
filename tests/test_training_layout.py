"""The layout of ``training/`` by role: no import cycle among the modules of ``auv_gym``
and ``training`` (lazy imports inside functions included), no private name of a
training module used from another module, every command listed by
``python -m training --help`` and still run under its old module name, and at most
six Python files directly in ``training/`` besides ``__init__``, ``__main__`` and the
shims."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

from training.commands import COMMANDS

ROOT = Path(__file__).resolve().parents[1]
TRAINING = ROOT / "training"
MAX_TOP_LEVEL_MODULES = 6


def module_files(root: Path, packages: tuple[str, ...]) -> dict[str, Path]:
    """Module name -> source file of every module of ``packages`` under ``root``
    (a ``.pyi`` stands for a compiled extension module: a leaf of the graph)."""
    out: dict[str, Path] = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py*")):
            if path.suffix not in (".py", ".pyi") or "__pycache__" in path.parts:
                continue
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out.setdefault(".".join(parts), path)
    return out


def shim_target(path: Path) -> str | None:
    """The module a shim stands for: a file whose code is only
    ``from training.commands import alias`` and ``alias(__name__, "<module>")``."""
    body = ast.parse(path.read_text()).body
    if len(body) != 2 or not isinstance(body[0], ast.ImportFrom) or not isinstance(body[1], ast.Expr):
        return None
    call = body[1].value
    if (body[0].module, [a.name for a in body[0].names]) != ("training.commands", ["alias"]):
        return None
    if not (isinstance(call, ast.Call) and isinstance(call.func, ast.Name) and call.func.id == "alias"):
        return None
    target = call.args[1] if len(call.args) == 2 else None
    return target.value if isinstance(target, ast.Constant) and isinstance(target.value, str) else None


def imported_modules(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The modules of ``modules`` that module ``name`` imports anywhere in its source:
    ``from pkg import sub`` imports the submodule ``pkg.sub``, ``from pkg import attr``
    the package ``pkg``."""

    def known(dotted: str) -> str | None:
        while dotted and dotted not in modules:
            dotted = dotted.rpartition(".")[0]
        return dotted or None

    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(m for a in node.names if (m := known(a.name)))
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*anchor, *([node.module] if node.module else [])])
            for alias in node.names:
                target = f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else known(base)
                if target:
                    found.add(target)
    found.discard(name)
    return found


def import_graph(root: Path, packages: tuple[str, ...]) -> dict[str, set[str]]:
    """Module -> the modules it imports; an import of a shim counts as one of its target."""
    modules = module_files(root, packages)
    shims = {m: t for m, p in modules.items() if p.suffix == ".py" and (t := shim_target(p))}
    return {m: {shims.get(d, d) for d in imported_modules(m, p, modules)} for m, p in modules.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan's algorithm,
    iterative): every import cycle lies inside one of them."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_the_cycle_check_finds_lazy_and_submodule_cycles(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from pkg.sub import b\n")
    (pkg / "sub" / "b.py").write_text("def f():\n    from pkg import c  # lazy\n")
    (pkg / "c.py").write_text("import pkg.a\n")
    (pkg / "leaf.py").write_text("from pkg import a\n")
    (pkg / "shimmed.py").write_text('from training.commands import alias\n\nalias(__name__, "pkg.leaf")\n')
    (pkg / "d.py").write_text("from pkg import shimmed\n")
    graph = import_graph(tmp_path, ("pkg",))
    assert graph["pkg.a"] == {"pkg.sub.b"} and graph["pkg.d"] == {"pkg.leaf"}
    assert cycles(graph) == [["pkg.a", "pkg.c", "pkg.sub.b"]]
    (pkg / "c.py").write_text("import json\n")
    assert cycles(import_graph(tmp_path, ("pkg",))) == []


def test_no_import_cycle_among_the_modules_of_auv_gym_and_training():
    graph = import_graph(ROOT, ("auv_gym", "training"))
    assert "training.distributed.tune" in graph and "auv_gym.registry" in graph
    assert cycles(graph) == []


def _private_uses(path: Path, modules: dict[str, Path]) -> list[str]:
    """``from training.x import _name`` and ``mod._name`` where ``mod`` is a training
    module imported into ``path``."""
    tree = ast.parse(path.read_text())
    aliases: set[str] = set()
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("training"):
            for a in node.names:
                if f"{node.module}.{a.name}" in modules:
                    aliases.add(a.asname or a.name)
                elif a.name.startswith("_"):
                    out.append(f"{path.name}:{node.lineno}: {node.module}.{a.name}")
        elif isinstance(node, ast.Import):
            aliases.update(a.asname or a.name.split(".")[0] for a in node.names if a.name.startswith("training"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            base = node.value
            while isinstance(base, ast.Attribute):
                base = base.value
            if isinstance(base, ast.Name) and base.id in aliases:
                out.append(f"{path.name}:{node.lineno}: {ast.unparse(node)}")
    return out


def test_no_private_name_of_a_training_module_is_used_elsewhere():
    modules = module_files(ROOT, ("training",))
    sources = [p for p in modules.values() if p.suffix == ".py"] + sorted((ROOT / "tests").glob("*.py"))
    assert [use for path in sources for use in _private_uses(path, modules)] == []


def test_the_private_name_check_sees_both_forms(tmp_path):
    modules = module_files(ROOT, ("training",))
    user = tmp_path / "user.py"
    user.write_text("from training.tuning import study\nfrom training.agents.resume import _x\nstudy._open()\n")
    assert len(_private_uses(user, modules)) == 2


def test_no_module_imports_a_shim():
    """Code inside the packages names the modules themselves; the old names are for users."""
    modules = module_files(ROOT, ("auv_gym", "training"))
    shims = {m for m, p in modules.items() if p.suffix == ".py" and shim_target(p)}
    assert shims, "the old command names are shims"
    users = {m: sorted(imported_modules(m, p, modules) & shims) for m, p in modules.items()}
    assert {m: s for m, s in users.items() if s} == {}


def test_training_holds_at_most_six_modules_besides_init_main_and_the_shims():
    files = sorted(p for p in TRAINING.glob("*.py") if p.name not in ("__init__.py", "__main__.py"))
    shims = {p.stem: shim_target(p) for p in files if shim_target(p)}
    modules = [p.name for p in files if p.stem not in shims]
    assert len(modules) <= MAX_TOP_LEVEL_MODULES, modules
    by_name = {c.name: c.module for c in COMMANDS}
    assert all(by_name.get(name) == target for name, target in shims.items()), shims
    assert all(len(p.read_text().strip().splitlines()) <= 3 for p in files if p.stem in shims)


def test_every_module_with_a_main_is_a_listed_command():
    modules = module_files(ROOT, ("training",))
    mains = set()
    for name, path in modules.items():
        tree = ast.parse(path.read_text())
        if any(isinstance(n, ast.FunctionDef) and n.name == "main" for n in tree.body) and name != "training.__main__":
            mains.add(name)
    assert mains == {c.module for c in COMMANDS}


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c.name)
def test_a_command_imports_and_runs_under_its_old_name(command, capsys):
    old = importlib.import_module(f"training.{command.name}")
    assert old is importlib.import_module(command.module), "the shim is the module itself"
    assert callable(old.main)
    from training.__main__ import main

    with pytest.raises(SystemExit) as exit_:
        main([command.name, "--help"])
    assert exit_.value.code == 0 and "usage:" in capsys.readouterr().out
    run = subprocess.run([sys.executable, "-m", f"training.{command.name}", "--help"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120, check=False)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith("usage: ")


def test_python_m_training_help_lists_every_command():
    run = subprocess.run([sys.executable, "-m", "training", "--help"], cwd=ROOT, capture_output=True, text=True,
                         timeout=60, check=False)
    assert run.returncode == 0, run.stderr
    listed = [line.split()[0] for line in run.stdout.splitlines() if line.startswith("  ") and line.strip()]
    assert listed == [c.name for c in COMMANDS]
    assert all(len(line) <= 120 for line in run.stdout.splitlines())
    bare = subprocess.run([sys.executable, "-m", "training"], cwd=ROOT, capture_output=True, text=True, timeout=60,
                          check=False)
    assert bare.returncode == 2 and "commands:" in bare.stderr
