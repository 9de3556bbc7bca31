"""Shared fixtures and hypothesis strategies."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from hexaload.model.design import GENE_BOUNDS

# One BLAS thread: tests are many small problems, and threaded BLAS on 2 cores only adds noise.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

settings.register_profile(
    "ci", max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
# run on purpose: HYPOTHESIS_PROFILE=long python -m pytest -q (new random examples each run)
settings.register_profile(
    "long", max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=False
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


#: The whole suite has at least this many tests (raise it with the suite); ``HEXALOAD_MIN_TESTS`` overrides.
MIN_TESTS = 600


def pytest_collection_finish(session):
    """Running the whole suite (no test paths or ``-k`` given), fail when fewer than
    :data:`MIN_TESTS` tests were collected: a test module that fails to import is not a pass."""
    args = session.config.invocation_params.args
    whole_suite = not any(not str(a).startswith("-") for a in args) and "-k" not in args
    floor = os.environ.get("HEXALOAD_MIN_TESTS") or (str(MIN_TESTS) if whole_suite else None)
    if floor and len(session.items) < int(floor):
        raise pytest.UsageError(
            f"only {len(session.items)} tests collected, expected at least {floor} (HEXALOAD_MIN_TESTS): "
            "a test module failed to import or was lost"
        )


def design_strategy():
    """Designs uniformly inside the paper's bounds (shape (5,))."""
    return st.tuples(*(st.floats(float(lo), float(hi)) for lo, hi in GENE_BOUNDS)).map(np.array)


@pytest.fixture
def rng():
    """A fixed-seed generator (seed 0 is a real seed)."""
    return np.random.default_rng(0)


def run_cli(*args, cwd):
    """``hexaload ARGS`` as a subprocess in ``cwd`` (the installed CLI, as a user runs it)."""
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-m", "hexaload.cli", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=900
    )


def random_designs(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` designs uniform in the paper's box."""
    lo, hi = GENE_BOUNDS[:, 0], GENE_BOUNDS[:, 1]
    return lo + rng.random((n, 5)) * (hi - lo)


@pytest.fixture(scope="session")
def small_surrogate_dir(tmp_path_factory):
    """A surrogate folder with eta.json, fitted on 150 full-model designs (a few seconds)."""
    from hexaload.model.design import GENE_NAMES
    from hexaload.model.evaluate import evaluate_designs
    from hexaload.model.vocabulary import OBJECTIVES
    from hexaload.surrogate.eta import write_eta_file
    from hexaload.surrogate.mars import MARS
    from hexaload.surrogate.surrogates import SurrogateSet

    folder = tmp_path_factory.mktemp("surrogate")
    X = random_designs(np.random.default_rng(0), 150)
    res = evaluate_designs(X)
    models, sens = {}, {}
    for o in OBJECTIVES:
        ok = np.isfinite(res[o])
        models[o] = MARS(degree=2).fit(X[ok], res[o][ok], feature_names=list(GENE_NAMES))
        sens[o.split("_")[0]] = models[o].importance("gcv")
    SurrogateSet(models, info={"test": True}).save(folder)
    write_eta_file(folder / "eta.json", sens)
    return folder


@pytest.fixture(scope="session")
def quick_study(tmp_path_factory):
    """``hexaload reproduce --quick --seed 1`` run once per session (about 20 s), as a user runs it."""
    out = tmp_path_factory.mktemp("quick") / "study"
    proc = run_cli("reproduce", "--out", out, "--quick", "--seed", 1, "-q", cwd=out.parent)
    assert proc.returncode == 0, proc.stderr
    return out


# ---- browser tests (tests/test_report_html.py, tests/test_explorer.py) ------------------------

#: Debian's chromium (``apt-get install -y chromium``; Playwright's browser download is not used).
CHROMIUM = "/usr/bin/chromium"
#: Headless, no sandbox (root in CI), and none of Chromium's background connections: the tests
#: abort every request that leaves the page's origin and fail if one is attempted.
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]


def chromium_context(playwright, profile_dir, *, width=1400, height=900):
    """One Debian-chromium browser with an empty profile folder (skip when chromium is absent)."""
    from pathlib import Path

    if not Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} not found: the browser tests need Debian's chromium (apt-get install -y chromium)")
    return playwright.chromium.launch_persistent_context(
        str(profile_dir), executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True,
        viewport={"width": width, "height": height},
    )


class PageWatch:
    """Console errors, page errors and requests that left the allowed origin, of one page."""

    def __init__(self, page, allowed_prefix: str):
        self.errors: list[str] = []
        self.external: list[str] = []
        page.on("console", lambda m: self.errors.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda e: self.errors.append(f"page error: {e}"))

        def route(r):
            if r.request.url.startswith(allowed_prefix):
                r.continue_()
            else:
                self.external.append(r.request.url)
                r.abort()

        page.route("**/*", route)
