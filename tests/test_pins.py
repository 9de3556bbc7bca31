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

from tests.pin_tables import pinned_values

PINS = Path(__file__).parent / "data" / "pins" / "reproduce_quick_seed1.json"


def _compare(path: str, expected, actual, problems: list[str]) -> None:
    if isinstance(expected, dict) and isinstance(actual, dict):
        if set(expected) != set(actual):
            problems.append(f"{path}: keys {sorted(set(expected) ^ set(actual))} differ")
        for k in expected:
            if k in actual:
                _compare(f"{path}.{k}", expected[k], actual[k], problems)
    elif isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            problems.append(f"{path}: {len(actual)} values, pinned {len(expected)}")
            return
        for i, (e, a) in enumerate(zip(expected, actual, strict=True)):
            _compare(f"{path}[{i}]", e, a, problems)
    elif isinstance(expected, float) and isinstance(actual, float):
        same = (math.isnan(expected) and math.isnan(actual)) or expected == actual
        if not same:
            problems.append(f"{path}: {actual!r}, pinned {expected!r}")
    elif expected != actual:
        problems.append(f"{path}: {actual!r}, pinned {expected!r}")


@pytest.mark.slow
@pytest.mark.pin
def test_reproduce_quick_tables_are_pinned(quick_study):
    expected = json.loads(PINS.read_text(encoding="utf-8"))
    actual = json.loads(json.dumps(pinned_values(quick_study)))
    problems: list[str] = []
    _compare("", expected, actual, problems)
    assert not problems, f"{len(problems)} pinned value(s) changed:\n" + "\n".join(problems[:40])
