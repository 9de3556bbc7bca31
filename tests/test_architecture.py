"""The package's architecture, checked: layers without upward imports (import-linter), curated
package faces whose ``__all__`` is importable, and a library that never chooses a matplotlib
backend (only the command line does)."""

from __future__ import annotations

import importlib
import pkgutil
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
