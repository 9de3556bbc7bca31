"""The index registry declares every index that compute_indices returns, once."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hexaload.model import Indices, compute_indices
from hexaload.model.registry import INDICES, IndexSpec, index_values
from hexaload.model.vocabulary import (
    INDEX_LABELS,
    INDEX_NAMES,
    INDEX_SENSES,
    INDEX_UNITS,
    OBJECTIVES,
    STUDY_INDEX_NAMES,
)
from tests.conftest import random_designs

#: Fields of Indices that describe the WSI limit rather than being indices.
LIMIT_FIELDS = {"limit", "limit_azimuth_deg", "limit_leg", "limit_pair"}


def test_every_index_field_is_declared_once():
    fields = [f.name for f in dataclasses.fields(Indices) if f.name not in LIMIT_FIELDS]
    assert sorted(fields) == sorted(INDICES)
    assert tuple(INDICES) == INDEX_NAMES + STUDY_INDEX_NAMES
    assert tuple(INDICES)[: len(OBJECTIVES)] == OBJECTIVES


def test_the_papers_indices_keep_the_vocabulary():
    for name in INDEX_NAMES:
        spec = INDICES[name]
        assert (spec.unit, spec.label, spec.sense) == (INDEX_UNITS[name], INDEX_LABELS[name], INDEX_SENSES[name])


def test_entries_are_complete():
    for name, spec in INDICES.items():
        assert spec.name == name
        assert spec.sense in ("max", "min")
        assert spec.label and spec.short_label and spec.description and spec.accuracy
        assert (spec.abs_accuracy is None) != (spec.rel_accuracy is None)
        assert (spec.abs_accuracy or spec.rel_accuracy) > 0


def test_index_values_reads_each_index_of_a_batch(rng):
    X = random_designs(rng, 6).reshape(2, 3, 5)
    res = compute_indices(X)
    values = index_values(res)
    assert list(values) == list(INDICES)
    for name, v in values.items():
        assert v.shape == (2, 3) and v.dtype == float
        np.testing.assert_array_equal(v, getattr(res, name))
    some = index_values(res, ["gli", "home_height_mm"])
    assert list(some) == ["gli", "home_height_mm"]
    with pytest.raises(ValueError, match="names must be among wsi_deg.*got 'gsi'"):
        index_values(res, ["gsi"])


def test_a_spec_needs_one_accuracy_and_a_sense():
    with pytest.raises(ValueError, match="sense must be 'max' or 'min', got 'up'"):
        IndexSpec("x", "", "x", "x", "up", "d", "a", 1.0, None, lambda r: r.gli)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="exactly one of abs_accuracy and rel_accuracy"):
        IndexSpec("x", "", "x", "x", "max", "d", "a", 1.0, 1.0, lambda r: r.gli)
