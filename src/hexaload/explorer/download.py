"""The explorer's download: the glTF (``.glb``) of the page's design and rig at the pose shown.

No web framework here: :func:`gltf_download` parses the page's fields as the view does
(:func:`hexaload.explorer.state.parse_inputs`), resolves the design of that rig at the pose
(φ, ψ) of the fields (:func:`hexaload.export.rig_pose`, the loading pose the mechanism view
draws) and builds the file with the export layer (:func:`hexaload.export.gltf_bytes`, the file
``hexaload export --format gltf --out NAME.glb`` writes for the same design, rig and pose).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from hexaload.model.design import Design, Rig

__all__ = ["GLB_MEDIA_TYPE", "ExportUnavailable", "GltfDownload", "glb_filename", "gltf_download"]

#: The media type of binary glTF.
GLB_MEDIA_TYPE = "model/gltf-binary"


class ExportUnavailable(RuntimeError):
    """A package the glTF export needs does not import; the message names it and how to install it."""


@dataclass(frozen=True, eq=False)
class GltfDownload:
    """One download.

    Attributes
    ----------
    filename : str
        ``rig_<genes joined by _>_phi<φ>_psi<ψ>.glb`` (:func:`glb_filename`).
    content : bytes
        The binary glTF.
    rig_pose : hexaload.export.RigPose
        What was drawn (design, rig, pose, feasibility).
    """

    filename: str
    content: bytes
    rig_pose: Any

    @property
    def note(self) -> str:
        """What the page says once the file is sent."""
        rp = self.rig_pose
        text = (f"{self.filename} ({len(self.content) / 1024:.0f} KiB): design {_design_text(rp.design)} at "
                f"φ = {rp.phi_deg:g}°, ψ = {rp.psi_deg:g}°, mm, base frame.")
        if not rp.feasible:
            text += f" The pose violates {', '.join(v.replace('_', ' ') for v in rp.violations)} (exported anyway)."
        return text


def _design_text(design: Design) -> str:
    return ",".join(f"{v:.6g}" for v in design.to_array())


def glb_filename(design: Design, phi_deg: float, psi_deg: float) -> str:
    """``rig_300_25_25_0.9_350_phi30_psi10.glb``: the genes (6 significant digits) and the pose (deg)."""
    genes = _design_text(design).replace(",", "_")
    return f"rig_{genes}_phi{phi_deg:g}_psi{psi_deg:g}.glb"


def gltf_download(values: Mapping[str, Any], base_rig: Rig | None = None) -> GltfDownload:
    """The ``.glb`` of the page's fields (the same mapping as :func:`~hexaload.explorer.state.evaluate_view`).

    Raises
    ------
    ValueError
        A bad field (the message of :func:`~hexaload.explorer.state.parse_inputs`), or a design
        the export cannot draw (no home pose, barrels not shorter than ``l_min``).
    ExportUnavailable
        trimesh (which writes the glTF) does not import.
    """
    from hexaload.explorer.state import parse_inputs
    from hexaload.export import gltf_bytes, rig_pose

    inp = parse_inputs(values, base_rig)
    rp = rig_pose(inp.design, inp.rig, pose=(inp.phi_deg, inp.psi_deg))
    try:
        content = gltf_bytes(rp, binary=True)
    except ImportError as exc:
        missing = (exc.name or "trimesh").split(".")[0]
        raise ExportUnavailable(
            f"the glTF download needs {missing}, which is not installed: pip install {missing}"
        ) from None
    return GltfDownload(filename=glb_filename(inp.design, inp.phi_deg, inp.psi_deg), content=content, rig_pose=rp)
