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

from hexaload.model.design import Design, Rig, check_design_array, check_rig_arrays, leg_sizes_nest
from hexaload.model.vocabulary import RIG_PARAMETER_NAMES, RIG_VECTOR_PARAMETERS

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
    rig_values : ndarray, shape (..., 26)
        Each design's numeric rig parameters in SPEC units (mm, deg, N, kg, m/s²), columns in
        the order of :data:`~hexaload.model.vocabulary.RIG_PARAMETER_NAMES` (a derived default
        is NaN here and resolved in the fields below); see :meth:`rig_value`.
    barrel_length : ndarray, shape (...)
        Barrel length c, mm (SPEC §11; the default 0.9 l_min resolved).
    barrel_radius, rod_radius, loading_rod_radius : ndarray, shape (...)
        Capsule radii of barrels, rods and the loading rod, mm (0: a line).
    leg_clearance : ndarray, shape (...)
        Smallest feasible clearance between two bodies, mm (a condition only when
        :attr:`has_body`).
    has_body : ndarray of bool, shape (...)
        Any diameter of barrel, rod or loading rod is set: interference is a feasibility
        condition (SPEC §11.1).
    fits : ndarray of bool, shape (...)
        The leg bodies fit the design: ``barrel_length < l_min`` and the diameters nest
        (:func:`~hexaload.model.design.leg_size_problem`). A design that does not fit has no
        feasible pose.
    gravity : ndarray, shape (..., 3)
        Gravity in the base frame, m/s².
    moving_mass : ndarray, shape (...)
        kg.
    moving_com : ndarray, shape (..., 3)
        Centre of mass of the moving mass in the platform frame from P, mm.
    barrel_mass, rod_mass : ndarray, shape (...)
        kg, per leg.
    barrel_com, rod_com : ndarray, shape (...)
        mm from B_i along the leg / from A_i back along the leg (defaults resolved).
    force_sense : str
        ``test_force_sense`` of the rig (``"push"``, ``"pull"`` or ``"both"``), one for the batch.
    leg_model : str
        ``leg_model`` of the rig (``"rigidity"`` or ``"hydraulic"``, SPEC §11.3), one for the
        batch; its parameters are in :attr:`rig_values` (:meth:`rig_value`).
    designs : ndarray, shape (..., 5)
        The design vectors (SPEC units).
    rig : Rig
        The rig the mechanism was built from: its ``loading_side`` applies to every design,
        and its numeric values to every design whose value was not given per design.
    symmetric : bool
        The joints have the SPEC's threefold and mirror symmetry (True when built by
        :func:`mechanism` from the layout, False from measured joints); set False for perturbed
        joints (e.g. a tolerance study) so that index searches cover the full circle. Loads can
        break the symmetry too: :meth:`symmetric_designs`.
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
    barrel_length: np.ndarray
    barrel_radius: np.ndarray
    rod_radius: np.ndarray
    loading_rod_radius: np.ndarray
    leg_clearance: np.ndarray
    has_body: np.ndarray
    fits: np.ndarray
    gravity: np.ndarray
    moving_mass: np.ndarray
    moving_com: np.ndarray
    barrel_mass: np.ndarray
    barrel_com: np.ndarray
    rod_mass: np.ndarray
    rod_com: np.ndarray
    force_sense: str = "push"
    leg_model: str = "rigidity"
    symmetric: bool = True

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading shape of the design batch (``()`` for a single design)."""
        return self.platform_radius.shape

    def symmetric_designs(self) -> np.ndarray:
        """Which designs have the threefold and mirror symmetry of SPEC §1 in their joints and
        their loads (boolean, shape (...)): :attr:`symmetric` joints, and no mass or a gravity
        along e_z with the moving mass's centre on the platform axis."""
        g, c = self.gravity, self.moving_com
        vertical = (g[..., 0] == 0) & (g[..., 1] == 0)
        on_axis = (self.moving_mass == 0) | ((c[..., 0] == 0) & (c[..., 1] == 0))
        return np.asarray(self.symmetric & (~self.has_mass | (vertical & on_axis)))

    @property
    def has_mass(self) -> np.ndarray:
        """Any mass is set (boolean, shape (...)): gravity enters the statics (SPEC §11.2)."""
        return (self.moving_mass > 0) | (self.barrel_mass > 0) | (self.rod_mass > 0)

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
    defaults = rig.numeric_values()
    values = {k: per_design[k] if k in per_design else np.full(shape, defaults[k]) for k in RIG_PARAMETER_NAMES}
    rod, th1, th2, ratio, stroke = (x[..., j] for j in range(5))
    R = values["base_radius"]
    r = ratio * R
    b = joint_circle(R, base_joint_angles(np.deg2rad(th2)))
    a = joint_circle(r, platform_joint_angles(np.deg2rad(th1)))
    l_min = stroke + values["dead_length"]
    l_max = l_min + stroke
    l_home = l_min + values["home_fraction"] * stroke
    # the home height and Q of the nominal layout (SPEC §1), also for measured joints (§12)
    d2 = np.sum((a[..., 0, :2] - b[..., 0, :2]) ** 2, axis=-1)
    with np.errstate(invalid="ignore"):
        h = np.where(l_home**2 >= d2, np.sqrt(np.maximum(l_home**2 - d2, 0.0)), np.nan)
    sign = 1.0 if rig.loading_side == "outboard" else -1.0
    zeros = np.zeros_like(h)
    q = np.stack([zeros, zeros, h + sign * rod], axis=-1)
    symmetric = True
    if rig.joints is not None:
        bj, aj = rig.joints.arrays()
        b = np.array(np.broadcast_to(bj, shape + (6, 3)))
        a = np.array(np.broadcast_to(aj, shape + (6, 3)))
        symmetric = False
    # the physical rig (SPEC §11): derived defaults, and whether the bodies fit the design
    barrel = np.where(np.isnan(values["barrel_length"]), 0.9 * l_min, values["barrel_length"])
    barrel_com = np.where(np.isnan(values["barrel_com"]), 0.5 * barrel, values["barrel_com"])
    rod_com = np.where(np.isnan(values["rod_com"]), 0.5 * stroke, values["rod_com"])
    Db, Dp, dr = values["barrel_diameter"], values["bore_diameter"], values["rod_diameter"]
    nested = leg_sizes_nest(Db, Dp, dr)
    vector = {v: np.stack([values[c] for c in comps], axis=-1) for v, comps in RIG_VECTOR_PARAMETERS.items()}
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
        barrel_length=arr(barrel),
        barrel_radius=arr(0.5 * Db),
        rod_radius=arr(0.5 * dr),
        loading_rod_radius=arr(0.5 * values["loading_rod_diameter"]),
        leg_clearance=values["leg_clearance"],
        has_body=arr((Db > 0) | (dr > 0) | (values["loading_rod_diameter"] > 0)),
        fits=arr((barrel < l_min) & nested),
        gravity=vector["gravity"],
        moving_mass=values["moving_mass"],
        moving_com=vector["moving_com"],
        barrel_mass=values["barrel_mass"],
        barrel_com=arr(barrel_com),
        rod_mass=values["rod_mass"],
        rod_com=arr(rod_com),
        force_sense=rig.test_force_sense,
        leg_model=rig.leg_model,
        symmetric=symmetric,
    )
