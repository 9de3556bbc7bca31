"""The package's architecture, checked: layers without upward imports (import-linter), no import
cycle among the modules of a package (grimp), curated package faces whose ``__all__`` is
importable, and a library that never chooses a matplotlib backend (only the command line does)."""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import hexaload

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("io", "model", "surrogate", "optimisation", "runs", "plotting", "studies", "campaign", "explorer", "cli")


def test_layers_contract_is_kept():
    """import-linter's layers contract of pyproject.toml, with no exception listed."""
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "1 kept, 0 broken" in proc.stdout
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert "ignore_imports" not in text


def package_cycles(root: str = "hexaload") -> list[list[str]]:
    """The import cycles among the modules of each package of ``root`` (sorted lists of modules).

    For every package, its own ``__init__`` and its direct children are the nodes (a
    subpackage stands for all its modules); an edge is any import of one by another, at module
    level or deferred inside a function (grimp records both). A strongly connected component of
    more than one node is a cycle. The layers contract already forbids cycles between layers;
    this finds those inside one package (``scheduler`` ↔ ``local``).
    """
    import grimp

    graph = grimp.build_graph(root, cache_dir=None)
    cycles = []
    for package in sorted(m for m in graph.modules if graph.find_children(m)):
        children = graph.find_children(package)

        def node(module: str, package=package) -> str | None:
            if module == package:
                return package
            if not module.startswith(package + "."):
                return None
            return package + "." + module[len(package) + 1 :].split(".")[0]

        edges: dict[str, set[str]] = {n: set() for n in (package, *children)}
        for child in children:
            for module in (child, *graph.find_descendants(child)):
                for imported in graph.find_modules_directly_imported_by(module):
                    target = node(imported)
                    if target is not None and target != child:
                        edges[child].add(target)
        for imported in graph.find_modules_directly_imported_by(package):
            target = node(imported)
            if target is not None and target != package:
                edges[package].add(target)
        cycles += [sorted(c) for c in _strong_components(edges) if len(c) > 1]
    return cycles


def _strong_components(edges: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components (iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    for start in sorted(edges):
        if start in index:
            continue
        work = [(start, iter(sorted(edges[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(edges.get(w, ())))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                out.append(comp)
    return out


def test_no_import_cycle_inside_a_package():
    """No two modules of a package import each other, directly or around a loop (deferred imports count)."""
    assert package_cycles("hexaload") == []


def _cycles_of_copy(tmp_path: Path, plant: dict[str, str]) -> list[list[str]]:
    """:func:`package_cycles` of a copy of the package tree with the files ``plant`` added."""
    src = tmp_path / "src"
    shutil.copytree(ROOT / "src" / "hexaload", src / "hexaload", ignore=shutil.ignore_patterns("__pycache__"))
    for rel, text in plant.items():
        (src / "hexaload" / rel).write_text(text, encoding="utf-8")
    code = (
        "import json, sys\n"
        f"sys.path[:0] = [{str(src)!r}, {str(ROOT)!r}]\n"
        "import hexaload\n"
        f"assert hexaload.__file__.startswith({str(src)!r}), hexaload.__file__\n"
        "from tests.test_architecture import package_cycles\n"
        "print(json.dumps(package_cycles('hexaload')))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env,
                          timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_a_planted_cycle_is_found(tmp_path):
    """The check sees a cycle planted in a copy: one import at module level, one deferred."""
    cycles = _cycles_of_copy(tmp_path, {
        "io/_planted_a.py": "def f():\n    from hexaload.io import _planted_b\n\n    return _planted_b\n",
        "io/_planted_b.py": "import hexaload.io._planted_a\n",
        "runs/_planted_c.py": "from hexaload.runs import steps\n",  # one direction only: no cycle
    })
    assert cycles == [["hexaload.io._planted_a", "hexaload.io._planted_b"]]


def test_a_planted_cycle_through_a_package_face_is_found(tmp_path):
    """A module that imports its package's face, which imports the module: a cycle too."""
    text = (ROOT / "src" / "hexaload" / "execution" / "__init__.py").read_text(encoding="utf-8")
    cycles = _cycles_of_copy(tmp_path, {
        "execution/__init__.py": text + "\nfrom hexaload.execution import _planted\n",
        "execution/_planted.py": "def f():\n    from hexaload.execution import Scheduler\n\n    return Scheduler\n",
    })
    assert cycles == [["hexaload.execution", "hexaload.execution._planted"]]


@pytest.mark.parametrize("name", PACKAGES)
def test_package_face_is_documented_and_its_all_importable(name):
    mod = importlib.import_module(f"hexaload.{name}")
    assert mod.__doc__ and len(mod.__doc__.strip().splitlines()) >= 3, f"hexaload.{name} has no API map"
    for symbol in getattr(mod, "__all__", ()):
        assert hasattr(mod, symbol) or getattr(mod, symbol, None) is not None, f"hexaload.{name}.{symbol}"
    namespace: dict = {}
    exec(f"from hexaload.{name} import *", namespace)  # noqa: S102 - the star import users would write
    assert set(getattr(mod, "__all__", ())) <= set(namespace)


def _library_modules():
    for info in pkgutil.walk_packages(hexaload.__path__, "hexaload."):
        if info.name.startswith("hexaload.cli"):
            continue
        yield info.name


def test_library_never_selects_a_matplotlib_backend():
    """No library module calls ``matplotlib.use``; importing all of them leaves pyplot unloaded."""
    offenders = []
    for path in (ROOT / "src" / "hexaload").rglob("*.py"):
        if "cli" in path.relative_to(ROOT / "src" / "hexaload").parts:
            continue
        if "matplotlib.use(" in path.read_text(encoding="utf-8"):
            offenders.append(str(path))
    assert not offenders
    code = (
        "import importlib, sys\n"
        f"for m in {list(_library_modules())!r}: importlib.import_module(m)\n"
        "print('matplotlib.pyplot' in sys.modules)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "False"


def test_figures_keep_the_callers_backend_and_are_closed_after_saving(tmp_path):
    import matplotlib

    matplotlib.use("svg", force=True)  # a backend the library must leave alone
    try:
        import matplotlib.pyplot as plt
        import numpy as np

        from hexaload.io import save_figure
        from hexaload.plotting.fronts import fronts_figure

        F = np.array([[20.0, 1.1, 3.0], [22.0, 1.0, 3.2]])
        fig = fronts_figure([F], F.mean(axis=0)[None, :], ["run"], ["gsi"])
        assert matplotlib.get_backend().lower() == "svg"
        assert plt.fignum_exists(fig.number)
        save_figure(fig, tmp_path / "fronts.png")
        assert (tmp_path / "fronts.png").stat().st_size > 0
        assert not plt.fignum_exists(fig.number)
    finally:
        matplotlib.use("Agg", force=True)


def test_cli_selects_agg_once_at_start_up(tmp_path):
    code = (
        "import os, sys\n"
        "os.environ['MPLBACKEND'] = 'svg'\n"
        "from hexaload.cli.main import main\n"
        "rc = main(['rig', 'show'])\n"
        "import matplotlib\n"
        "print(rc, matplotlib.get_backend())\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1].lower() == "0 agg"
