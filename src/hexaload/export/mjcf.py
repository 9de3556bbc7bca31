"""The rig at a pose as a MuJoCo model (MJCF): a closed chain with the masses of SPEC §11.2.

Structure (names after :data:`hexaload.model.bodies.BODY_NAMES`)::

    worldbody
      geom base                          the base plate (visual)
      body legI/barrel  at B_I           frame: z = s_I (B_I -> A_I), x = e_z x s_I (horizontal)
        joint legI/u1  hinge, axis x     } a universal joint at B_I: both axes perpendicular
        joint legI/u2  hinge, axis y     } to the leg and to each other
        body legI/rod  at A_I (z = l_I)
          joint legI/slide  slide, axis z (range: the stroke left either way)
          site legI/A
      body platform  at P, axes R
        freejoint platform/free
        site Q, sites platform/A1..A6
    equality   connect legI/A: legI/rod (anchor its origin A_I) to platform
    actuator   motor legI/force on legI/slide, gear 1: the leg force in N, > 0 pushes the
               platform (the actuator in compression), as F_i of SPEC §11.2

Every body is placed at the pose, so ``qpos0`` (all joints 0, the free joint at P, R) is the
pose and the connect constraints hold there exactly.

Units are SI: lengths in metres (the model's mm divided by 1000), masses in kg, forces in N, moments
in N m, gravity in m/s² (``<option gravity>``, the rig's vector).

Masses and centres of mass are the rig's (SPEC §11.2): the barrel's ``barrel_mass`` at
``barrel_com`` from B_i along the leg, the rod's ``rod_mass`` at ``rod_com`` back from A_i, the
platform's ``moving_mass`` at ``moving_com`` (platform frame, from P). Inertias (about each
centre of mass, axes of the body frame; they do not enter the statics, only a simulation):

* barrel: a hollow cylinder of outer diameter ``barrel_diameter``, inner diameter
  ``bore_diameter`` (solid when 0) and length ``barrel_length``;
* rod: a solid cylinder of diameter ``rod_diameter`` and length ``stroke`` (the rod's travel,
  which carries its default centre of mass ``stroke / 2``);
* platform: a solid disc of the platform joint radius r and thickness r / 10.

A diameter of 0 gives a thin bar or disc. MuJoCo refuses a moving body without mass or
inertia, so every mass is at least :data:`MIN_MASS` (1e-6 kg) and every principal inertia at
least :data:`MIN_INERTIA` (1e-12 kg m²): a rig with zero masses becomes one whose 13 bodies
weigh 1.3e-5 kg together, whose weight (≤ 1.3e-4 N at 9.81 m/s²) changes the leg forces by
far less than the 1e-6 relative of the statics check (``tests/test_mujoco_statics.py``
measures it). Contacts are disabled (the interference check is hexaload's, SPEC §11.1); every
geom is visual only.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from hexaload.export.rig import RigPose, drawing_sizes, leg_frame
from hexaload.io.atomic import atomic_write_text

__all__ = ["MIN_INERTIA", "MIN_MASS", "MM_PER_M", "mjcf_model", "write_mjcf"]

#: Millimetres per metre: every length of the model (mm) is divided by it.
MM_PER_M = 1000.0
#: Smallest mass of a body, kg (a zero mass is raised to it: MuJoCo needs a mass).
MIN_MASS = 1e-6
#: Smallest principal moment of inertia, kg m².
MIN_INERTIA = 1e-12


def _num(x: float) -> str:
    """A float as the shortest text that reads back to the same double."""
    x = float(x)
    if x == 0.0:
        return "0"
    return repr(x)


def _vec(v) -> str:
    return " ".join(_num(x) for x in np.asarray(v, dtype=float).ravel())


def _cylinder_inertia(mass: float, outer_d: float, inner_d: float, length: float) -> np.ndarray:
    """Principal inertia (Ixx, Iyy, Izz) of a hollow cylinder about its centre, axis z (SI)."""
    a2 = (0.5 * outer_d) ** 2 + (0.5 * inner_d) ** 2
    transverse = mass * (3.0 * a2 + length**2) / 12.0
    return np.array([transverse, transverse, 0.5 * mass * a2])


def _inertial(parent: ET.Element, pos, mass: float, inertia: np.ndarray) -> ET.Element:
    return ET.SubElement(
        parent,
        "inertial",
        pos=_vec(pos),
        mass=_num(max(mass, MIN_MASS)),
        diaginertia=_vec(np.maximum(inertia, MIN_INERTIA)),
    )


def _xyaxes(frame: np.ndarray) -> str:
    return _vec(np.concatenate([frame[:, 0], frame[:, 1]]))


def mjcf_model(rp: RigPose, *, model_name: str = "hexaload-rig") -> str:
    """The MJCF text of the rig at a pose (see the module docstring for its structure and units).

    Parameters
    ----------
    rp : RigPose
        The design, rig and pose (:func:`hexaload.export.rig_pose`).
    model_name : str
        The ``<mujoco model>`` attribute.

    Returns
    -------
    str
        The XML document.
    """
    mech = rp.mech
    rig = rp.rig
    c = float(mech.barrel_length)
    stroke = float(rp.design.stroke)
    lmin, lmax = float(mech.l_min), float(mech.l_max)
    Db, Dp, d = rig.barrel_diameter, rig.bore_diameter, rig.rod_diameter
    mb, mr = float(mech.barrel_mass), float(mech.rod_mass)
    cb, cr = float(mech.barrel_com), float(mech.rod_com)
    m, cm = float(mech.moving_mass), np.asarray(mech.moving_com, dtype=float)
    r = float(mech.platform_radius)
    L = float(mech.rod_length)
    sign = float(mech.rod_sign)

    root = ET.Element("mujoco", model=model_name)
    root.append(ET.Comment(_header(rp)))
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    option = ET.SubElement(
        root, "option", gravity=_vec(mech.gravity), timestep="0.0005", integrator="implicitfast", jacobian="dense"
    )
    ET.SubElement(option, "flag", contact="disable")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", group="1")
    sizes = drawing_sizes(rp)
    ET.SubElement(default, "site", size=_num(0.25 * sizes.joint / MM_PER_M))
    world = ET.SubElement(root, "worldbody")
    t = sizes.plate / MM_PER_M
    ET.SubElement(world, "geom", name="base", type="cylinder", size=_vec([sizes.base_plate_radius / MM_PER_M, t / 2]),
                  pos=_vec([0, 0, -t / 2]), rgba="0.55 0.55 0.6 1")  # fmt: skip
    axes = rp.axes
    for i in range(6):
        leg = f"leg{i + 1}"
        B = rp.base_joints[i]
        li = float(rp.lengths[i])
        frame = leg_frame(axes[i])
        ET.SubElement(world, "site", name=f"{leg}/B", pos=_vec(B / MM_PER_M))
        barrel = ET.SubElement(world, "body", name=f"{leg}/barrel", pos=_vec(B / MM_PER_M), xyaxes=_xyaxes(frame))
        ET.SubElement(barrel, "joint", name=f"{leg}/u1", type="hinge", axis="1 0 0")
        ET.SubElement(barrel, "joint", name=f"{leg}/u2", type="hinge", axis="0 1 0")
        _inertial(barrel, [0, 0, cb / MM_PER_M], mb, _cylinder_inertia(mb, Db / MM_PER_M, Dp / MM_PER_M, c / MM_PER_M))
        ET.SubElement(barrel, "geom", name=f"{leg}/barrel", type="cylinder", fromto=_vec([0, 0, 0, 0, 0, c / MM_PER_M]),
                      size=_num(sizes.barrel / 2 / MM_PER_M), rgba="0.35 0.4 0.5 1")  # fmt: skip
        rod = ET.SubElement(barrel, "body", name=f"{leg}/rod", pos=_vec([0, 0, li / MM_PER_M]))
        ET.SubElement(rod, "joint", name=f"{leg}/slide", type="slide", axis="0 0 1",
                      range=_vec([(lmin - li) / MM_PER_M, (lmax - li) / MM_PER_M]))  # fmt: skip
        _inertial(rod, [0, 0, -cr / MM_PER_M], mr, _cylinder_inertia(mr, d / MM_PER_M, 0.0, stroke / MM_PER_M))
        ET.SubElement(rod, "geom", name=f"{leg}/rod", type="cylinder", fromto=_vec([0, 0, (c - li) / MM_PER_M, 0, 0, 0]),
                      size=_num(sizes.rod / 2 / MM_PER_M), rgba="0.8 0.8 0.82 1")  # fmt: skip
        ET.SubElement(rod, "site", name=f"{leg}/A", pos="0 0 0")
    platform = ET.SubElement(world, "body", name="platform", pos=_vec(rp.position / MM_PER_M),
                             xyaxes=_xyaxes(rp.rotation))  # fmt: skip
    ET.SubElement(platform, "freejoint", name="platform/free")
    _inertial(platform, cm / MM_PER_M, m, _cylinder_inertia(m, 2 * r / MM_PER_M, 0.0, 0.1 * r / MM_PER_M))
    ET.SubElement(platform, "geom", name="platform", type="cylinder",
                  size=_vec([sizes.platform_plate_radius / MM_PER_M, t / 2]), pos=_vec([0, 0, t / 2]),
                  rgba="0.55 0.6 0.55 1")  # fmt: skip
    ET.SubElement(platform, "geom", name="loading_rod", type="cylinder", fromto=_vec([0, 0, 0, 0, 0, sign * L / MM_PER_M]),
                  size=_num(sizes.loading_rod / 2 / MM_PER_M), rgba="0.8 0.5 0.2 1")  # fmt: skip
    ET.SubElement(platform, "site", name="Q", pos=_vec([0, 0, sign * L / MM_PER_M]))
    for i in range(6):
        ET.SubElement(platform, "site", name=f"platform/A{i + 1}", pos=_vec(mech.platform_joints[i] / MM_PER_M))
    equality = ET.SubElement(root, "equality")
    for i in range(6):
        ET.SubElement(equality, "connect", name=f"leg{i + 1}/A", body1=f"leg{i + 1}/rod", body2="platform", anchor="0 0 0")
    actuator = ET.SubElement(root, "actuator")
    for i in range(6):
        ET.SubElement(actuator, "motor", name=f"leg{i + 1}/force", joint=f"leg{i + 1}/slide", gear="1")
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _header(rp: RigPose) -> str:
    genes = ", ".join(f"{k} = {v!r}" for k, v in rp.design.model_dump().items())
    lines = [
        " hexaload rig export (MJCF), SPEC §11.2 ",
        f" design: {genes} ",
        f" pose: {rp.pose} (phi = {rp.phi_deg!r} deg, psi = {rp.psi_deg!r} deg)"
        + ("" if rp.feasible else f"; violates {', '.join(rp.violations)}") + " ",
        " units: SI (m = mm / 1000, kg, N, N m, s); gravity in option, m/s2; qpos0 is the pose ",
        " leg forces: actuator legI/force (> 0 pushes the platform); connect legI/A joins rod and platform at A_I ",
        f" masses below {MIN_MASS!r} kg are raised to it, principal inertias below {MIN_INERTIA!r} kg m2 likewise ",
    ]
    return "\n".join(lines) + "\n"


def write_mjcf(rp: RigPose, out: str | Path) -> Path:
    """Write :func:`mjcf_model` of ``rp`` to ``out`` atomically; returns the path."""
    out = Path(out)
    atomic_write_text(out, mjcf_model(rp))
    return out
