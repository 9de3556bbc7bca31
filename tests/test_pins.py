"""Regression pins: the tables of ``hexaload reproduce --quick --seed 1`` are exactly those of
the reference run recorded in ``tests/data/pins/reproduce_quick_seed1.json``.

These guard the headline numbers against an unintended change (a refactoring, a dependency
update); they are not correctness tests (those check the mechanics and the algorithms against
hand computations and references). Regenerate the pin file only when an issue asks for new
numbers: ``python tests/pin_tables.py RUN_DIR tests/data/pins/reproduce_quick_seed1.json``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from tests.pin_tables import PLATFORM_KEY, pinned_values, platform_record

PINS = Path(__file__).parent / "data" / "pins" / "reproduce_quick_seed1.json"


#: Across platforms (another BLAS kernel for another CPU) the study's numbers agree to rounding:
#: measured 2e-10 relative at most (a hold-out residual mean of 5e-6 N), 3e-14 elsewhere,
#: between an AVX-512 and an AVX2 machine. On the pin file's own platform the test is exact.
CROSS_PLATFORM_RTOL = 1e-9


def _compare(path: str, expected, actual, problems: list[str], rtol: float = 0.0) -> None:
    if isinstance(expected, dict) and isinstance(actual, dict):
        if set(expected) != set(actual):
            problems.append(f"{path}: keys {sorted(set(expected) ^ set(actual))} differ")
        for k in expected:
            if k in actual:
                _compare(f"{path}.{k}", expected[k], actual[k], problems, rtol)
    elif isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            problems.append(f"{path}: {len(actual)} values, pinned {len(expected)}")
            return
        for i, (e, a) in enumerate(zip(expected, actual, strict=True)):
            _compare(f"{path}[{i}]", e, a, problems, rtol)
    elif isinstance(expected, float) and isinstance(actual, float):
        same = (math.isnan(expected) and math.isnan(actual)) or expected == actual
        same = same or abs(actual - expected) <= rtol * abs(expected)
        if not same:
            problems.append(f"{path}: {actual!r}, pinned {expected!r}")
    elif expected != actual:
        problems.append(f"{path}: {actual!r}, pinned {expected!r}")


@pytest.mark.slow
@pytest.mark.pin
def test_reproduce_quick_tables_are_pinned(quick_study):
    expected = json.loads(PINS.read_text(encoding="utf-8"))
    made_on = expected.pop(PLATFORM_KEY)
    rtol = 0.0 if made_on == platform_record() else CROSS_PLATFORM_RTOL
    actual = json.loads(json.dumps(pinned_values(quick_study)))
    problems: list[str] = []
    _compare("", expected, actual, problems, rtol)
    where = "exactly (the pins' platform)" if rtol == 0 else f"to {rtol:g} relative (pins made on {made_on})"
    assert not problems, f"{len(problems)} pinned value(s) changed, compared {where}:\n" + "\n".join(problems[:40])


def test_pin_comparison_is_exact_on_the_pins_platform_and_to_rounding_elsewhere():
    problems: list[str] = []
    _compare("", {"a": [1.0, 2.0]}, {"a": [1.0, 2.0 * (1 + 1e-15)]}, problems)
    assert problems == [f".a[1]: {2.0 * (1 + 1e-15)!r}, pinned 2.0"]
    problems = []
    _compare("", {"a": [1.0, 2.0], "b": "x"}, {"a": [1.0, 2.0 * (1 + 1e-12)], "b": "x"}, problems, CROSS_PLATFORM_RTOL)
    assert problems == []
    _compare("", {"a": [2.0], "b": "x"}, {"a": [2.0 * (1 + 1e-8)], "b": "y"}, problems, CROSS_PLATFORM_RTOL)
    assert len(problems) == 2
