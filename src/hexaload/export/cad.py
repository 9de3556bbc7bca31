"""The rig at a pose as CAD parts: glTF and STL (trimesh), STEP (build123d, the ``[cad]`` extra).

Every part is a cylinder or a sphere in the base frame, in mm (:func:`cad_parts`):

============================  ==========================================================
``base``                      the base plate: a disc under the joint plane z = 0
``platform``                  the platform plate: a disc on the far side of the joints from
                              the base (platform frame z from 0 to the plate thickness)
``legI/u_joint``              a sphere at B_I (the universal joint)
``legI/barrel``               a cylinder from B_I along s_I over ``barrel_length``
``legI/rod``                  a cylinder from the barrel's end to A_I
``legI/s_joint``              a sphere at A_I (the spherical joint)
``loading_rod``               a cylinder from P to Q
``specimen_joint``            a sphere at Q
============================  ==========================================================

Barrels, rods and the loading rod have the rig's diameters, or nominal ones when the rig leaves
them at 0 (:func:`~hexaload.export.rig.drawing_sizes`; the file's metadata says which). Each
part has a frame: its origin is the sphere's centre or the cylinder's start, its z axis the
cylinder's axis (a leg's frame is that of the MJCF export: x horizontal).

* **glTF** (``.glb`` binary, any other name a ``.gltf`` with its buffers embedded): one node per
  part, named as above, whose matrix is the part's frame (so a node's translation is the joint
  centre or the axis start, to double precision) and whose mesh is the part in that frame; node
  ``extras`` hold the part's kind, size, axis ends and whether its diameter is nominal; the
  scene's ``extras`` the design, pose, units and sizes. Units are mm (glTF viewers assume metres:
  scale by 0.001 on import).
* **STL** (ASCII): one ``solid`` per part, named after it (``leg3/barrel``, with
  ``(nominal diameter D mm)`` appended when the diameter is nominal), vertices in mm, base frame.
* **STEP** (AP214, mm): one named solid per part (exact cylinders and spheres), the file
  description in the header holds the design, pose and sizes.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.export.rig import RigPose, drawing_sizes, leg_frame
from hexaload.io.atomic import atomic_path, atomic_write_bytes, atomic_write_text
from hexaload.io.jsonio import to_jsonable
from hexaload.validation import ParameterError, check_option

__all__ = [
    "CAD_EXTRA_HINT",
    "CAD_FORMATS",
    "CadExtraMissing",
    "Part",
    "cad_metadata",
    "cad_parts",
    "gltf_bytes",
    "gltf_scene",
    "step_available",
    "step_compound",
    "write_cad",
]

#: The CAD formats of :func:`write_cad`.
CAD_FORMATS: tuple[str, ...] = ("gltf", "stl", "step")

#: How to install what STEP needs.
CAD_EXTRA_HINT = 'pip install "hexaload[cad]"'

#: Facets of a cylinder's circumference and subdivisions of a sphere in the meshes (glTF, STL).
CYLINDER_SECTIONS = 48
SPHERE_SUBDIVISIONS = 2

_COLOURS = {
    "plate": (140, 140, 150, 255),
    "joint": (200, 60, 50, 255),
    "barrel": (90, 100, 130, 255),
    "rod": (205, 205, 210, 255),
    "loading_rod": (205, 130, 50, 255),
    "specimen_joint": (60, 160, 80, 255),
}


class CadExtraMissing(ParameterError):
    """STEP was asked for without build123d (the ``[cad]`` extra); ``parameter`` is ``file_format``."""


@dataclass(frozen=True, eq=False)
class Part:
    """One part of the drawing.

    Attributes
    ----------
    name : str
        ``base``, ``platform``, ``leg3/barrel``, ...
    kind : {"cylinder", "sphere"}
    role : str
        ``plate``, ``joint``, ``barrel``, ``rod``, ``loading_rod`` or ``specimen_joint``.
    frame : ndarray, shape (4, 4)
        Local -> base frame (mm): the origin is the sphere's centre or the cylinder's start, z
        the cylinder's axis.
    radius : float
        mm.
    length : float
        A cylinder's length along its z axis, mm (0 for a sphere).
    nominal : bool
        The diameter is a nominal one (the rig leaves it at 0).
    """

    name: str
    kind: str
    role: str
    frame: np.ndarray
    radius: float
    length: float
    nominal: bool = False

    @property
    def origin(self) -> np.ndarray:
        """The frame's origin in the base frame, mm, shape (3,)."""
        return self.frame[:3, 3].copy()

    @property
    def axis_end(self) -> np.ndarray:
        """A cylinder's far end on its axis (the origin for a sphere), mm, shape (3,)."""
        return self.frame[:3, 3] + self.length * self.frame[:3, 2]

    @property
    def volume(self) -> float:
        """mm³."""
        if self.kind == "sphere":
            return 4.0 / 3.0 * np.pi * self.radius**3
        return np.pi * self.radius**2 * self.length

    def extras(self) -> dict[str, Any]:
        """JSON-ready description (glTF node ``extras``)."""
        out = {"kind": self.kind, "role": self.role, "diameter_mm": 2 * self.radius, "nominal_diameter": self.nominal}
        if self.kind == "cylinder":
            out.update(length_mm=self.length, start_mm=self.origin.tolist(), end_mm=self.axis_end.tolist())
        else:
            out["centre_mm"] = self.origin.tolist()
        return out


def _frame(origin, axes) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = axes
    T[:3, 3] = origin
    return T


def cad_parts(rp: RigPose) -> tuple[Part, ...]:
    """The parts of the rig at a pose (see the module docstring), in drawing order."""
    sizes = drawing_sizes(rp)
    nominal = set(sizes.nominal)
    t = sizes.plate
    R = rp.rotation
    parts = [
        Part("base", "cylinder", "plate", _frame([0.0, 0.0, -t], np.eye(3)), sizes.base_plate_radius, t),
        Part("platform", "cylinder", "plate", _frame(rp.position, R), sizes.platform_plate_radius, t),
    ]
    c = float(rp.mech.barrel_length)
    axes = rp.axes
    for i in range(6):
        leg = f"leg{i + 1}"
        F = leg_frame(axes[i])
        B, A = rp.base_joints[i], rp.platform_joints[i]
        mid = B + c * axes[i]
        parts += [
            Part(f"{leg}/u_joint", "sphere", "joint", _frame(B, F), sizes.joint / 2, 0.0),
            Part(f"{leg}/barrel", "cylinder", "barrel", _frame(B, F), sizes.barrel / 2, c, "barrel" in nominal),
            Part(f"{leg}/rod", "cylinder", "rod", _frame(mid, F), sizes.rod / 2, float(np.linalg.norm(A - mid)),
                 "rod" in nominal),  # fmt: skip
            Part(f"{leg}/s_joint", "sphere", "joint", _frame(A, F), sizes.joint / 2, 0.0),
        ]
    # the loading rod's z axis points from P to Q: n outboard, -n inboard (a half turn about x)
    flip = np.diag([1.0, -1.0, -1.0]) if rp.mech.rod_sign < 0 else np.eye(3)
    parts += [
        Part("loading_rod", "cylinder", "loading_rod", _frame(rp.position, R @ flip), sizes.loading_rod / 2,
             float(rp.mech.rod_length), "loading_rod" in nominal),  # fmt: skip
        Part("specimen_joint", "sphere", "specimen_joint", _frame(rp.specimen_point, R), sizes.specimen_joint / 2, 0.0),
    ]
    return tuple(parts)


def cad_metadata(rp: RigPose) -> dict[str, Any]:
    """What a CAD file says of itself: generator, units, frame, design, pose, sizes."""
    from hexaload import __version__

    return to_jsonable({
        "generator": f"hexaload {__version__} export",
        "units": "mm",
        "frame": "base frame of SPEC §1 (z up from the base joint plane, origin at the base centre)",
        **rp.describe(),
        "rig": rp.rig.model_dump(mode="json"),
        "sizes": drawing_sizes(rp).describe(),
    })  # fmt: skip


# -- meshes: glTF and STL through trimesh ----------------------------------------------------
def _mesh(part: Part):
    import trimesh

    if part.kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=part.radius)
    else:
        mesh = trimesh.creation.cylinder(radius=part.radius, height=part.length, sections=CYLINDER_SECTIONS)
        mesh.apply_translation([0.0, 0.0, 0.5 * part.length])
    mesh.visual.face_colors = _COLOURS[part.role]
    return mesh


def gltf_scene(rp: RigPose):
    """A ``trimesh.Scene`` of the parts: one node per part, named after it, its frame as matrix.

    Returns
    -------
    trimesh.Scene
        Node ``extras`` (:meth:`Part.extras`) on every part; the scene's metadata is
        :func:`cad_metadata`.
    """
    import trimesh

    scene = trimesh.Scene()
    for part in cad_parts(rp):
        scene.add_geometry(_mesh(part), node_name=part.name, geom_name=part.name, transform=part.frame,
                           metadata=part.extras())  # fmt: skip
    scene.metadata.update(cad_metadata(rp))
    return scene


def gltf_bytes(rp: RigPose, *, binary: bool = True) -> bytes:
    """The glTF of :func:`gltf_scene` as bytes: binary ``.glb`` (default), or a ``.gltf`` JSON
    document with its buffers embedded (what :func:`write_cad` writes, and the explorer's
    download sends)."""
    scene = gltf_scene(rp)
    if binary:
        return scene.export(file_type="glb")
    from trimesh.exchange.gltf import export_gltf

    files = export_gltf(scene, embed_buffers=True)
    if len(files) != 1:  # pragma: no cover - embed_buffers writes a single file
        raise RuntimeError(f"trimesh wrote {len(files)} glTF files, expected one")
    return next(iter(files.values()))


def _stl_text(rp: RigPose) -> str:
    from trimesh.exchange.stl import export_stl_ascii

    blocks = []
    for part in cad_parts(rp):
        mesh = _mesh(part)
        mesh.apply_transform(part.frame)
        name = part.name + (f" (nominal diameter {2 * part.radius:g} mm)" if part.nominal else "")
        mesh.metadata["name"] = name
        text = export_stl_ascii(mesh)
        blocks.append(text.rstrip("\n").removesuffix("endsolid") + f"endsolid {name}\n")
    return "".join(blocks)


# -- STEP through build123d ------------------------------------------------------------------
def step_available() -> bool:
    """Whether build123d (the ``[cad]`` extra) imports (the first call imports it: seconds)."""
    try:
        _build123d()
    except CadExtraMissing:
        return False
    return True


def _build123d():
    try:
        import build123d
    except ImportError:
        raise CadExtraMissing(
            "file_format", f"file_format 'step' needs build123d, which is not installed: {CAD_EXTRA_HINT}"
        ) from None
    return build123d


def step_compound(rp: RigPose):
    """A ``build123d.Compound`` of the parts, one labelled solid each (needs the ``[cad]`` extra)."""
    bd = _build123d()
    solids = []
    for part in cad_parts(rp):
        F = part.frame
        plane = bd.Plane(origin=tuple(F[:3, 3]), x_dir=tuple(F[:3, 0]), z_dir=tuple(F[:3, 2]))
        if part.kind == "sphere":
            solid = bd.Solid.make_sphere(part.radius, plane=plane)
        else:
            solid = bd.Solid.make_cylinder(part.radius, part.length, plane=plane)
        solid.label = part.name
        solid.color = bd.Color(*(v / 255 for v in _COLOURS[part.role]))
        solids.append(solid)
    return bd.Compound(children=solids, label="hexaload-rig")


def _step_string(text: str) -> str:
    """An ISO 10303-21 string literal: ASCII only, quotes doubled."""
    ascii_text = text.encode("ascii", "replace").decode("ascii").replace("\\", "\\\\").replace("'", "''")
    return f"'{ascii_text}'"


def _step_description(rp: RigPose) -> list[str]:
    meta = cad_metadata(rp)
    sizes = meta["sizes"]
    genes = ", ".join(f"{k}={v!r}" for k, v in meta["design"].items())
    nominal = ", ".join(sizes["nominal"]) or "none"
    return [
        f"{meta['generator']}: a 6-UPS loading rig; units mm; base frame",
        f"design: {genes}",
        f"pose: {meta['pose']} (phi {meta['phi_deg']!r} deg, psi {meta['psi_deg']!r} deg)"
        + ("" if meta["feasible"] else f"; violates {', '.join(meta['violations'])}"),
        f"diameters mm: barrel {sizes['barrel_diameter_mm']:g}, rod {sizes['rod_diameter_mm']:g}, "
        f"loading rod {sizes['loading_rod_diameter_mm']:g}, joints {sizes['joint_diameter_mm']:g}",
        f"nominal diameters (0 in the rig, drawn at the sizes above): {nominal}",
    ]


_FILE_DESCRIPTION = re.compile(r"FILE_DESCRIPTION\(\(.*?\),'2;1'\);", re.S)


def _write_step(rp: RigPose, out: Path) -> None:
    bd = _build123d()
    compound = step_compound(rp)
    with atomic_path(out) as tmp:
        if not bd.export_step(compound, str(tmp), unit=bd.Unit.MM):
            raise OSError(f"{out}: the STEP writer failed")
        text = tmp.read_text(encoding="ascii", errors="strict")
        header, sep, body = text.partition("ENDSEC;")
        description = "FILE_DESCRIPTION((" + ",".join(_step_string(s) for s in _step_description(rp)) + "),'2;1');"
        header, n = _FILE_DESCRIPTION.subn(lambda _m: description, header, count=1)
        if n != 1:  # pragma: no cover - the writer always writes one
            raise RuntimeError("the STEP file has no FILE_DESCRIPTION in its header")
        tmp.write_text(header + sep + body, encoding="ascii")


def write_cad(rp: RigPose, out: str | Path, file_format: str) -> Path:
    """Write the parts of a rig at a pose to ``out`` atomically.

    Parameters
    ----------
    rp : RigPose
    out : path
        For ``gltf``: a ``.glb`` name gives binary glTF, any other a ``.gltf`` with embedded
        buffers.
    file_format : {"gltf", "stl", "step"}

    Raises
    ------
    CadExtraMissing
        ``step`` without build123d.
    """
    out = Path(out)
    if file_format == "gltf":
        atomic_write_bytes(out, gltf_bytes(rp, binary=out.suffix.lower() == ".glb"))
    elif file_format == "stl":
        atomic_write_text(out, _stl_text(rp))
    elif file_format == "step":
        _write_step(rp, out)
    else:
        check_option(file_format, "file_format", CAD_FORMATS)
    return out
