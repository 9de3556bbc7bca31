"""GSI's quadrature against the dense reference at the documented accuracy, on a cap where a
shorter Gauss rule misses it.

Over the paper's design box LSI varies so smoothly over the cap that 3 Gauss-Legendre nodes in
``1 - cos psi`` already agree with 12 to about 5e-9 (measured on 400 random designs), far inside
the documented relative accuracy of 1e-5 (:data:`hexaload.model.registry.INDICES`), so the
dense-reference tests of the built-in designs (``tests/test_indices.py``) cannot tell the rules
apart. On a wide cap (a rig with joint limits of 89°/179°, no singularity threshold and no dead
length: the search cap of 89° binds) LSI varies faster: 3 nodes miss the dense reference by
1.3e-4, 4 nodes by 3e-6, while the 12 of the default settings are within 1.3e-6 (the
reference's own midpoint error: it falls to 3.3e-7 with 800 rows, and the Gauss rule has
converged to rounding by 8 nodes).
"""

from __future__ import annotations

import numpy as np
import pytest

from hexaload.model import Rig, compute_indices
from hexaload.model.indices import IndexSettings
from hexaload.model.registry import INDICES
from tests.test_indices import reference_gsi_gli

#: A design and rig with a wide cap (WSI = the 89° search cap).
WIDE_CAP_DESIGN = np.array([76.5, 30.2, 60.3, 1.0, 1248.9])
WIDE_CAP_RIG = Rig(u_joint_max=89.0, s_joint_max=179.0, psi_search_max=89.0, min_inverse_condition=0.0, dead_length=0.0)


@pytest.fixture(scope="module")
def wide_cap():
    res = compute_indices(WIDE_CAP_DESIGN, WIDE_CAP_RIG)
    gsi_ref, _ = reference_gsi_gli(WIDE_CAP_DESIGN, WIDE_CAP_RIG, float(res.wsi_deg))
    return res, gsi_ref


def test_gsi_meets_its_documented_accuracy_on_a_wide_cap(wide_cap):
    res, gsi_ref = wide_cap
    assert float(res.wsi_deg) == pytest.approx(89.0)
    accuracy = INDICES["gsi_kn_per_um"].rel_accuracy
    assert accuracy == 1e-5
    assert abs(float(res.gsi_kn_per_um) / gsi_ref - 1.0) < accuracy


@pytest.mark.parametrize(("nodes", "misses"), [(2, True), (3, True), (12, False), (24, False)])
def test_the_wide_cap_tells_a_short_gauss_rule_from_the_default(wide_cap, nodes, misses):
    """The case has the power to catch a shorter rule: 2 or 3 nodes miss the accuracy, 12 and 24 meet it."""
    _, gsi_ref = wide_cap
    res = compute_indices(WIDE_CAP_DESIGN, WIDE_CAP_RIG, IndexSettings(gsi_nodes=nodes))
    error = abs(float(res.gsi_kn_per_um) / gsi_ref - 1.0)
    assert bool(error > INDICES["gsi_kn_per_um"].rel_accuracy) == misses, error
