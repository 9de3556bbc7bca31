"""The commanded poses written in a plan file (``x_mm .. gamma_deg``), for any plan.

A plan of ``campaign plan`` commands the loading-sphere pose of each direction; a plan of
``campaign correct`` commands corrected poses. The tools that need the commanded pose (frame
rotation of a platform sensor, the limit sheet, the next correction, the virtual bench) read it
from these columns rather than recomputing it from ``phi_deg``/``psi_deg``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hexaload.io import read_numeric_csv
from hexaload.model.rotations import rotation_zxz

__all__ = ["POSE_COLUMNS", "read_plan_poses"]

POSE_COLUMNS = ("x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg")


def read_plan_poses(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Commanded poses of a plan CSV.

    Returns
    -------
    p : ndarray, shape (N, 3)
        Platform centre, mm.
    R : ndarray, shape (N, 3, 3)
        ``Rz(alpha) Rx(beta) Rz(gamma)`` of the ZXZ angles (deg in the file).
    """
    cols = read_numeric_csv(Path(path), POSE_COLUMNS)
    p = np.stack([cols["x_mm"], cols["y_mm"], cols["z_mm"]], axis=-1)
    R = rotation_zxz(*(np.deg2rad(cols[c]) for c in POSE_COLUMNS[3:]))
    return p, R
