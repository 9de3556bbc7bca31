"""Imported once by the fork server of a local worker pool (its preload list,
``hexaload.execution.local.FORKSERVER_PRELOAD``), never by the library itself.

One evaluation of the baseline design loads the compiled index kernel from numba's disk cache
(or compiles it, the first time in an environment), so every worker forked afterwards starts
with the kernel in memory instead of loading it at its first task. Any failure here is left to
the workers' first call, where it is reported as a task's error.
"""

from __future__ import annotations

import contextlib

with contextlib.suppress(Exception):
    import numpy as np

    from hexaload.model.design import BUILTIN_DESIGNS, Rig
    from hexaload.model.indices import compute_indices

    compute_indices(np.asarray(BUILTIN_DESIGNS["baseline"], dtype=float), Rig())
