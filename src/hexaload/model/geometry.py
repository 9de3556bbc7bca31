"""Joint layout, leg limits, home pose and specimen point (SPEC §1), batched over designs.

A :class:`Mechanism` bundles, for a batch of designs, every array the kinematics needs. Its
batch shape is the designs' leading shape; pose arrays passed to the model functions must
start with the same dimensions (the design batch leads, the pose batch follows), so one design
can be evaluated on a grid of poses and a batch of designs on a batch of grids without Python
loops. Every numeric rig parameter may differ design by design (``rig_arrays`` of
:func:`mechanism`, SPEC §5a); the mechanism then holds it as an array of the batch shape, and
every model function uses each design's own value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexaload.model.design import Design, Rig, check_design_array, check_rig_arrays
from hexaload.model.vocabulary import RIG_PARAMETER_NAMES

__all__ = [
    "Mechanism",
    "base_joint_angles",
    "joint_circle",
    "mechanism",
    "platform_joint_angles",
]


def base_joint_angles(theta_base) -> np.ndarray:
    """Angles of B_1..B_6 on the base circle (rad): ``120k -/+ theta_2/2``; shape ``(..., 6)``."""
    half = 0.5 * np.asarray(theta_base, dtype=float)[..., None]
    k = np.deg2rad(np.array([0.0, 0.0, 120.0, 120.0, 240.0, 240.0]))
    sign = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    return k + sign * half


def platform_joint_angles(theta_platform) -> np.ndarray:
    """Angles of A_1..A_6 on the platform circle (rad): ``120k -/+ (60deg - theta_1/2)``."""
    off = np.pi / 3 - 0.5 * np.asarray(theta_platform, dtype=float)[..., None]
    k = np.deg2rad(np.array([0.0, 0.0, 120.0, 120.0, 240.0, 240.0]))
    sign = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    return k + sign * off


def joint_circle(radius, angles) -> np.ndarray:
    """Points on a circle of ``radius`` in the plane z = 0 at ``angles``; shape ``(..., 6, 3)``."""
    radius = np.asarray(radius, dtype=float)[..., None]
    angles = np.asarray(angles, dtype=float)
    x = radius * np.cos(angles)
    y = radius * np.sin(angles)
    return np.stack([x, y, np.zeros_like(x)], axis=-1)


@dataclass(frozen=True, eq=False)
class Mechanism:
    """Everything the kinematics needs for a batch of designs (radians, mm, N).

    Attributes
    ----------
    base_joints : ndarray, shape (..., 6, 3)
        B_i in the fixed frame.
    platform_joints : ndarray, shape (..., 6, 3)
        A_i in the moving frame.
    platform_radius : ndarray, shape (...)
        r, used to normalise the Jacobian.
    l_min, l_max, l_home : ndarray, shape (...)
        Leg length limits and the common home leg length.
    home_height : ndarray, shape (...)
        z of the platform centre at home; NaN when the home leg length is shorter than the
        horizontal joint offset (no home pose exists).
    specimen_point : ndarray, shape (..., 3)
        Q, the centre of the specimen-side spherical joint.
    rod_length : ndarray, shape (...)
    rod_sign : float
        +1 for ``outboard`` (P = Q - L n), -1 for ``inboard`` (P = Q + L n); one value for the
        whole batch (``loading_side`` is a rig-wide choice).
    cos_u_max, cos_s_max : ndarray, shape (...)
        Cosines of the joint limits of each design.
    leg_rigidity, test_force, min_inverse_condition, psi_search_max : ndarray, shape (...)
        Each design's rig values (``psi_search_max`` in rad; the others in SPEC units).
    rig_values : ndarray, shape (..., 9)
        Each design's numeric rig parameters in SPEC units (mm, deg, N), columns in the order
        of :data:`~hexaload.model.vocabulary.RIG_PARAMETER_NAMES`; see :meth:`rig_value`.
    designs : ndarray, shape (..., 5)
        The design vectors (SPEC units).
    rig : Rig
        The rig the mechanism was built from: its ``loading_side`` applies to every design,
        and its numeric values to every design whose value was not given per design.
    symmetric : bool
        The joints have the SPEC's threefold and mirror symmetry (True when built by
        :func:`mechanism`); set False for perturbed joints (e.g. a tolerance study) so that
        index searches cover the full circle.
    """

    base_joints: np.ndarray
    platform_joints: np.ndarray
    platform_radius: np.ndarray
    l_min: np.ndarray
    l_max: np.ndarray
    l_home: np.ndarray
    home_height: np.ndarray
    specimen_point: np.ndarray
    rod_length: np.ndarray
    rod_sign: float
    cos_u_max: np.ndarray
    cos_s_max: np.ndarray
    leg_rigidity: np.ndarray
    test_force: np.ndarray
    min_inverse_condition: np.ndarray
    psi_search_max: np.ndarray
    rig_values: np.ndarray
    designs: np.ndarray
    rig: Rig
    symmetric: bool = True

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading shape of the design batch (``()`` for a single design)."""
        return self.platform_radius.shape

    @property
    def has_home(self) -> np.ndarray:
        """Whether a home pose exists (boolean, shape (...))."""
        return np.isfinite(self.home_height)

    def rig_value(self, name: str) -> np.ndarray:
        """Each design's value of the numeric rig parameter ``name`` (SPEC units), shape (...)."""
        if name not in RIG_PARAMETER_NAMES:
            raise ValueError(f"name must be one of {', '.join(RIG_PARAMETER_NAMES)}, got {name!r}")
        return self.rig_values[..., RIG_PARAMETER_NAMES.index(name)]

    @property
    def home_position(self) -> np.ndarray:
        """Platform centre at home, shape (..., 3)."""
        h = self.home_height
        z = np.zeros_like(h)
        return np.stack([z, z, h], axis=-1)

    def __getitem__(self, index) -> Mechanism:
        """Sub-batch of designs, e.g. ``mech[3]`` or ``mech[10:20]`` (any numpy index over the
        batch axes); every per-design array is indexed, so perturbed joints are kept."""
        return self._map(lambda a: a[index])

    def reshape(self, *shape) -> Mechanism:
        """The same designs with another batch shape."""
        shape = shape[0] if len(shape) == 1 and isinstance(shape[0], tuple) else shape
        nd = len(self.batch_shape)
        return self._map(lambda a: a.reshape(tuple(shape) + a.shape[nd:]))

    def _map(self, fn) -> Mechanism:
        import dataclasses

        nd = len(self.batch_shape)
        changes = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray) and v.shape[:nd] == self.batch_shape:
                changes[f.name] = np.asarray(fn(v))  # an integer index gives 0-d arrays, not scalars
        return dataclasses.replace(self, **changes)


_DEFAULT_RIG = Rig()


def mechanism(designs, rig: Rig | None = None, *, rig_arrays=None) -> Mechanism:
    """Build the :class:`Mechanism` of one design or a batch of designs.

    Parameters
    ----------
    designs : Design or array_like, shape (..., 5)
        Genes in SPEC units (mm, deg); validated by
        :func:`~hexaload.model.design.check_design_array`.
    rig : Rig, optional
        Rig parameters; the defaults of :class:`Rig` if omitted.
    rig_arrays : mapping of str to array_like, optional
        Numeric rig parameters that differ design by design (SPEC §5a), e.g.
        ``{"base_radius": r}`` with ``r`` broadcastable to the designs' batch shape, in the
        units of :class:`Rig`; they replace ``rig``'s value for those parameters. Keys among
        :data:`~hexaload.model.vocabulary.RIG_PARAMETER_NAMES`. Each design is then built
        exactly as if its values were set in a :class:`Rig`.

    Returns
    -------
    Mechanism
    """
    rig = _DEFAULT_RIG if rig is None else rig
    if isinstance(designs, Design):
        designs = designs.to_array()
    x = check_design_array(designs)
    shape = x.shape[:-1]
    per_design = check_rig_arrays(rig_arrays, shape)
    values = {k: per_design[k] if k in per_design else np.full(shape, getattr(rig, k)) for k in RIG_PARAMETER_NAMES}
    rod, th1, th2, ratio, stroke = (x[..., j] for j in range(5))
    R = values["base_radius"]
    r = ratio * R
    b = joint_circle(R, base_joint_angles(np.deg2rad(th2)))
    a = joint_circle(r, platform_joint_angles(np.deg2rad(th1)))
    l_min = stroke + values["dead_length"]
    l_max = l_min + stroke
    l_home = l_min + values["home_fraction"] * stroke
    d2 = np.sum((a[..., 0, :2] - b[..., 0, :2]) ** 2, axis=-1)
    with np.errstate(invalid="ignore"):
        h = np.where(l_home**2 >= d2, np.sqrt(np.maximum(l_home**2 - d2, 0.0)), np.nan)
    sign = 1.0 if rig.loading_side == "outboard" else -1.0
    zeros = np.zeros_like(h)
    q = np.stack([zeros, zeros, h + sign * rod], axis=-1)
    arr = np.asarray
    return Mechanism(
        base_joints=b,
        platform_joints=a,
        platform_radius=arr(r),
        l_min=arr(l_min),
        l_max=arr(l_max),
        l_home=arr(l_home),
        home_height=arr(h),
        specimen_point=q,
        rod_length=arr(rod),
        rod_sign=sign,
        cos_u_max=arr(np.cos(np.deg2rad(values["u_joint_max"]))),
        cos_s_max=arr(np.cos(np.deg2rad(values["s_joint_max"]))),
        leg_rigidity=values["leg_rigidity"],
        test_force=values["test_force"],
        min_inverse_condition=values["min_inverse_condition"],
        psi_search_max=arr(np.deg2rad(values["psi_search_max"])),
        rig_values=np.stack([values[k] for k in RIG_PARAMETER_NAMES], axis=-1),
        designs=x,
        rig=rig,
    )
