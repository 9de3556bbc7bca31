"""Kinematic calibration of a built rig (SPEC §12): plan the measurement poses, identify the
42 parameters from measurements, write the calibrated rig and its report.

Two steps, each a compute function returning a result object in memory and a writer:

* :func:`plan_calibration` / :func:`write_calibration_plan` — ``hexaload rig plan-calibration``:
  measurement poses chosen for observability (:func:`hexaload.model.identification.plan_poses`),
  written as a pose table with their leg set-points (``pose, x_mm .. qz, l1_mm .. l6_mm``) and
  ``<out>.run.json`` (design, rig, settings, observability).
* :func:`identify_rig` / :func:`write_identification` — ``hexaload rig identify``: the fit
  (:func:`hexaload.model.identification.identify`) of a measurement table, the calibrated rig
  (``[rig.joints]`` and ``leg_offsets``) as TOML, and a report ``<stem>.report.md`` /
  ``<stem>.report.json`` (each parameter's deviation from nominal and standard deviation, the
  residual RMS, the condition and observability of the Jacobian, warnings).

The mathematics, the gauge and what is identifiable: :mod:`hexaload.model.identification` and
``docs/calibration.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.model import Design, Rig, mechanism
from hexaload.model import identification as idf
from hexaload.validation import check_real, check_seed

__all__ = [
    "CONDITION_WARNING",
    "CalibrationPlan",
    "RigIdentification",
    "identify_rig",
    "observability_summary",
    "plan_calibration",
    "report_paths",
    "write_calibration_plan",
    "write_identification",
]

#: A scaled Jacobian whose condition number exceeds this gets a warning (a direction nearly
#: unobservable: its parameters' standard deviations are that many times the best ones).
CONDITION_WARNING = 1e4
#: A residual larger than this many standard deviations of unit weight is reported as an outlier.
OUTLIER_SIGMAS = 5.0


def _design(design) -> Design:
    return design if isinstance(design, Design) else Design.from_array(design)


def _direction_text(v_scaled: np.ndarray, scale: np.ndarray) -> str:
    """A parameter direction as its largest components, e.g. ``B1_x +0.71, o1 -0.70``."""
    v = v_scaled * scale
    v = v / np.linalg.norm(v)
    order = np.argsort(-np.abs(v))
    parts = [f"{idf.PARAMETER_NAMES[k]} {v[k]:+.2f}" for k in order[:4] if abs(v[k]) >= 0.1]
    return ", ".join(parts)


def observability_summary(obs: idf.Observability) -> dict[str, Any]:
    """The observability numbers of a report: O1..O5, condition, rank, singular values."""
    return {
        "index": "O3 (smallest singular value of the column-scaled identification Jacobian)",
        **obs.indices(),
        "sigma_min": obs.sigma_min,
        "sigma_max": obs.sigma_max,
        "condition": obs.condition,
        "observable_condition": obs.observable_condition,
        "rank": obs.rank,
        "parameters": idf.N_PARAMETERS,
        "singular_values": obs.singular_values.tolist(),
    }


def _observability_warnings(obs: idf.Observability, scale: np.ndarray, what: str) -> list[str]:
    out = []
    null = obs.null_directions()
    if null:
        legs = sorted({int(np.argmax([np.abs(v[idx]).sum() for idx in idf.LEG_PARAMETERS])) + 1 for v in null})
        out.append(
            f"{what} leave {len(null)} of {idf.N_PARAMETERS} parameter directions unobservable (legs "
            f"{', '.join(map(str, legs))}; e.g. {_direction_text(null[0], scale)}): along them the parameters keep their "
            "nominal values. Measure poses that turn and move the platform in every direction (rig plan-calibration)"
        )
    elif obs.condition > CONDITION_WARNING:
        out.append(
            f"{what} leave a direction nearly unobservable: condition number {obs.condition:.3g} > {CONDITION_WARNING:g} "
            f"(weakest direction {_direction_text(obs.weakest_direction(), scale)}); its parameters are poorly determined. "
            "Measure more, and more varied, poses (rig plan-calibration)"
        )
    return out


# ---------------------------------------------------------------------------------------------
# planning
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CalibrationPlan:
    """Measurement poses of a calibration (:func:`plan_calibration`).

    Attributes
    ----------
    design : ndarray, shape (5,)
    rig : Rig
        The nominal rig the poses and set-points are for.
    poses : hexaload.model.identification.PosePlan
    seed : int
    settings : dict
        ``n``, ``candidates``, ``max_angle_deg``, ``max_translation_mm``, ``margin_mm``.
    warnings : list of str
    """

    design: np.ndarray
    rig: Rig
    poses: idf.PosePlan
    seed: int
    settings: dict[str, Any]
    warnings: list[str] = field(default_factory=list)

    def columns(self) -> dict[str, Any]:
        from hexaload.campaign.plan_poses import pose_table_columns

        P = self.poses
        return pose_table_columns(P.position, P.rotation, P.readings, first={"pose": np.arange(1, P.position.shape[0] + 1)})

    def summary(self) -> dict[str, Any]:
        P = self.poses
        return {
            "poses": int(P.position.shape[0]),
            "candidates": P.candidates,
            "drawn": P.drawn,
            "exchanges": P.exchanges,
            "observability": observability_summary(P.observability),
            "random_selection_observability": observability_summary(P.random_observability),
            "warnings": list(self.warnings),
        }


def plan_calibration(design, rig: Rig | None = None, *, n: int = 30, seed: int = 0, candidates: int = 3000,
                     max_angle_deg: float = 30.0, max_translation_mm: float | None = None,
                     margin_mm: float = 2.0) -> CalibrationPlan:
    """``n`` measurement poses of ``design`` under ``rig`` that make the 42 parameters well
    identifiable (see :func:`hexaload.model.identification.plan_poses`; seeded by ``seed``)."""
    seed = check_seed(seed)
    rig = Rig() if rig is None else rig
    d = _design(design)
    mech = mechanism(d, rig)
    poses = idf.plan_poses(mech, n, np.random.default_rng(seed), candidates=candidates, max_angle_deg=max_angle_deg,
                           max_translation_mm=max_translation_mm, margin_mm=margin_mm)
    settings = {"n": int(n), "candidates": int(candidates), "max_angle_deg": float(max_angle_deg),
                "max_translation_mm": None if max_translation_mm is None else float(max_translation_mm),
                "margin_mm": float(margin_mm)}
    warnings = _observability_warnings(poses.observability, np.ones(idf.N_PARAMETERS), "the planned poses")
    return CalibrationPlan(design=d.to_array(), rig=rig, poses=poses, seed=seed, settings=settings, warnings=warnings)


def write_calibration_plan(result: CalibrationPlan, out: str | Path, *, command: str, config: dict[str, Any]) -> list[Path]:
    """Write the pose table ``out`` and ``<out>.run.json`` (everything computed first)."""
    from hexaload.io import write_csv
    from hexaload.runs.metadata import sidecar_path, write_sidecar_info

    out = Path(out)
    cols = result.columns()
    cfg = {**config, "design_vector": result.design.tolist(), "rig": result.rig, "settings": result.settings,
           "plan": result.summary()}
    write_sidecar_info(out, command=command, config=cfg, seed=result.seed)
    write_csv(out, cols)
    return [out, sidecar_path(out)]


# ---------------------------------------------------------------------------------------------
# identification
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RigIdentification:
    """A calibration's result (:func:`identify_rig`).

    Attributes
    ----------
    design : ndarray, shape (5,)
    nominal : Rig
        The rig the fit started from.
    calibrated : Rig
        ``nominal`` with the identified joints (``[rig.joints]``) and ``leg_offsets``.
    fit : hexaload.model.identification.Identification
    measurements : Path
    lines : ndarray of int, shape (N,)
        Line of each pose in the measurement file.
    noise : dict or None
        The noise model that weighted the fit (``tracker_sigma_mm``, ``tracker_sigma_deg``,
        ``encoder_sigma_mm``), or None (unweighted).
    warnings : list of str
    """

    design: np.ndarray
    nominal: Rig
    calibrated: Rig
    fit: idf.Identification
    measurements: Path
    lines: np.ndarray
    noise: dict[str, float] | None
    warnings: list[str]

    def parameters(self) -> list[dict[str, Any]]:
        """One record per parameter: name, nominal, identified, deviation, std (mm), identifiable."""
        f = self.fit
        return [
            {
                "name": name,
                "nominal_mm": float(f.theta0[k]),
                "identified_mm": float(f.theta[k]),
                "deviation_mm": float(f.deviation[k]),
                "std_mm": float(f.std[k]),
                "identifiable": bool(f.identifiable[k]),
            }
            for k, name in enumerate(idf.PARAMETER_NAMES)
        ]

    def summary(self) -> dict[str, Any]:
        f = self.fit
        leg_rms = np.sqrt(np.mean(f.residuals**2, axis=0))
        return {
            "measurements": str(self.measurements),
            "poses": int(f.residuals.shape[0]),
            "noise_model": self.noise,
            "residual_rms_mm": f.rms_mm,
            "residual_rms_nominal_mm": f.rms0_mm,
            "residual_rms_per_leg_mm": leg_rms.tolist(),
            "residual_max_mm": float(np.max(np.abs(f.residuals))),
            "sigma0": f.sigma0,
            "degrees_of_freedom": f.dof,
            "condition": f.observability.condition,
            "observability": observability_summary(f.observability),
            "identifiable": int(f.identifiable.sum()),
            "converged": f.success,
            "optimiser_message": f.message,
            "evaluations": f.nfev,
            "largest_deviation_mm": float(np.max(np.abs(f.deviation))),
            "warnings": list(self.warnings),
        }

    def report(self) -> dict[str, Any]:
        """The JSON report: :meth:`summary`, the parameters, the calibrated rig."""
        return {"format": "hexaload.rig-identification", "version": 1, "summary": self.summary(),
                "parameters": self.parameters(), "design_vector": self.design.tolist(), "calibrated_rig": self.calibrated}

    def markdown(self) -> str:
        """The Markdown report."""
        from hexaload.io.tables import table_to_markdown

        f = self.fit
        s = self.summary()
        o = s["observability"]
        noise = ("unweighted (every equation 1 mm)" if self.noise is None else
                 f"weighted by the noise model: tracker {self.noise['tracker_sigma_mm']:g} mm / {self.noise['tracker_sigma_deg']:g} deg, "
                 f"encoders {self.noise['encoder_sigma_mm']:g} mm")
        lines = [
            "# Kinematic calibration of a built rig (SPEC §12)",
            "",
            f"Measurements: `{self.measurements}`, {s['poses']} poses (lines {int(self.lines.min())}-{int(self.lines.max())}); "
            f"design {', '.join(f'{v:g}' for v in self.design)}. Fit: {noise}.",
            "",
            "## Fit",
            "",
            f"- residual RMS {f.rms_mm:.4g} mm (nominal rig: {f.rms0_mm:.4g} mm), largest {s['residual_max_mm']:.4g} mm; "
            "per leg " + ", ".join(f"{v:.3g}" for v in s["residual_rms_per_leg_mm"]) + " mm",
            f"- standard deviation of unit weight s0 = {f.sigma0:.4g}" + (" mm" if self.noise is None else
                                                                          " (about 1 when the noise model is right)")
            + f", {f.dof} degrees of freedom",
            f"- condition number of the scaled identification Jacobian {f.observability.condition:.4g}; rank "
            f"{o['rank']} of {idf.N_PARAMETERS}; smallest singular value (O3) {o['sigma_min']:.4g}, largest {o['sigma_max']:.4g}",
            "- observability indices (Sun & Hollerbach): " + ", ".join(f"{k} {o[k]:.4g}" for k in idf.OBSERVABILITY_INDICES),
            f"- {s['identifiable']} of {idf.N_PARAMETERS} parameters identifiable; largest deviation from nominal "
            f"{s['largest_deviation_mm']:.4g} mm; optimiser: {f.message} ({f.nfev} evaluations)",
            "",
            "## Warnings",
            "",
        ]
        lines += [f"- {w}" for w in self.warnings] if self.warnings else ["none"]
        lines += ["", "## Parameters (mm)", "",
                  "B_i: base joints (base frame), A_i: platform joints (platform frame), o_i: leg offsets "
                  "(the controller reads the leg length minus o_i). std: one standard deviation; "
                  "'-': not identifiable from these poses (kept at nominal).", ""]
        rows = []
        for r in self.parameters():
            std = r["std_mm"]
            rows.append([r["name"], f"{r['nominal_mm']:.4f}", f"{r['identified_mm']:.4f}", f"{r['deviation_mm']:+.4f}",
                         "-" if not math.isfinite(std) else f"{std:.4f}"])
        lines.append(table_to_markdown(["parameter", "nominal", "identified", "deviation", "std"], rows))
        return "\n".join(lines)


def identify_rig(measurements: str | Path, design, rig: Rig | None = None, *, tracker_sigma_mm: float | None = None,
                 tracker_sigma_deg: float | None = None, encoder_sigma_mm: float | None = None) -> RigIdentification:
    """Identify B_i, A_i and o_i of a built rig from a measurement table (a pose table).

    Parameters
    ----------
    measurements : path
        One row per measured pose: ``x_mm, y_mm, z_mm, qw, qx, qy, qz`` (the tracker's pose of
        the platform in the base frame) and ``l1_mm .. l6_mm`` (the controller's readings);
        :func:`hexaload.campaign.plan_poses.read_pose_table`.
    design : Design or array_like (5,)
    rig : Rig, optional
        The nominal rig (start of the fit; its numeric parameters are kept).
    tracker_sigma_mm, tracker_sigma_deg, encoder_sigma_mm : float, optional
        A noise model (any one given: the others default to 0) weighting each equation by
        ``1 / sigma`` (:func:`hexaload.model.identification.measurement_sigma`). None of them:
        unweighted.

    Returns
    -------
    RigIdentification
    """
    from hexaload.campaign.plan_poses import read_pose_table

    rig = Rig() if rig is None else rig
    d = _design(design)
    table = read_pose_table(measurements)
    if len(table) < idf.MIN_POSES:
        raise ValueError(
            f"{table.path}: {len(table)} poses, at least {idf.MIN_POSES} are needed (each leg has 7 parameters B_i, A_i, "
            "o_i and each pose gives one equation per leg); plan them with rig plan-calibration (30 or more)"
        )
    mech = mechanism(d, rig)
    theta0 = idf.rig_parameters(mech)
    noise = None
    sigma = None
    if any(v is not None for v in (tracker_sigma_mm, tracker_sigma_deg, encoder_sigma_mm)):
        noise = {
            "tracker_sigma_mm": check_real(tracker_sigma_mm or 0.0, "tracker_sigma_mm", 0.0, 100.0, unit="mm"),
            "tracker_sigma_deg": check_real(tracker_sigma_deg or 0.0, "tracker_sigma_deg", 0.0, 10.0, unit="deg"),
            "encoder_sigma_mm": check_real(encoder_sigma_mm or 0.0, "encoder_sigma_mm", 0.0, 100.0, unit="mm"),
        }
        if not any(v > 0 for v in noise.values()):
            raise ValueError("tracker_sigma_mm=0, tracker_sigma_deg=0 and encoder_sigma_mm=0 is no noise model: give a "
                             "positive sigma, or none of the three for an unweighted fit")
        sigma = idf.measurement_sigma(theta0, table.position, table.rotation, **noise)
        sigma = np.maximum(sigma, 1e-9)
    fit = idf.identify(table.position, table.rotation, table.readings, theta0, sigma=sigma)
    base, platform, offsets = fit.parts()
    data = {k: getattr(rig, k) for k in type(rig).model_fields}
    data["joints"] = {"base": base.tolist(), "platform": platform.tolist()}
    data["leg_offsets"] = offsets.tolist()
    calibrated = Rig.from_mapping(data, source="identified rig")
    warnings = _observability_warnings(fit.observability, fit.scale, "the measured poses")
    if fit.dof <= 0:
        warnings.append(
            f"no redundancy: {len(table)} poses give {fit.residuals.size} equations for {fit.observability.rank} observable "
            "parameters, so the fit passes through the data and no standard deviation can be estimated; measure more poses"
        )
    if not fit.success:
        warnings.append(f"the least-squares fit did not converge: {fit.message}")
    if noise is not None and fit.dof > 0 and fit.sigma0 > 3.0:
        warnings.append(
            f"the residuals are {fit.sigma0:.3g} times the noise model's (s0 > 3): larger measurement errors than assumed, a "
            "tracker not registered to the base frame, a mismatched row, or errors the model lacks (joint play, leg bending)"
        )
    if fit.dof > 0 and fit.sigma0 > 0:
        wres = np.abs(fit.residuals * fit.weights) / fit.sigma0
        j, i = np.unravel_index(int(np.argmax(wres)), wres.shape)
        if wres[j, i] > OUTLIER_SIGMAS:
            warnings.append(
                f"line {int(table.lines[j])}: leg {i + 1}'s residual {fit.residuals[j, i]:+.4g} mm is {wres[j, i]:.3g} times "
                "the fit's standard deviation (an outlier: a mistyped reading or pose?)"
            )
    return RigIdentification(design=d.to_array(), nominal=rig, calibrated=calibrated, fit=fit, measurements=table.path,
                             lines=table.lines, noise=noise, warnings=warnings)


def report_paths(out: str | Path) -> tuple[Path, Path]:
    """``calibrated.toml`` -> ``(calibrated.report.md, calibrated.report.json)``."""
    out = Path(out)
    return out.with_name(out.stem + ".report.md"), out.with_name(out.stem + ".report.json")


def write_identification(result: RigIdentification, out: str | Path, *, command: str, config: dict[str, Any]) -> list[Path]:
    """Write the calibrated rig ``out`` (TOML), its reports and ``<out>.run.json``; the rig last."""
    from hexaload.io import atomic_write_text
    from hexaload.io.jsonio import dumps
    from hexaload.runs.metadata import sidecar_path, write_sidecar_info

    out = Path(out)
    md, js = report_paths(out)
    for target in (out, md, js, sidecar_path(out)):
        if target.absolute() == result.measurements.absolute():
            raise ValueError(f"{out}: would overwrite the measurements {result.measurements}")
    toml = (f"# calibrated rig (hexaload rig identify, SPEC §12) from {result.measurements.name}: residual RMS "
            f"{result.fit.rms_mm:.4g} mm; report {md.name}\n" + result.calibrated.to_toml())
    text_md = result.markdown()
    text_js = dumps(result.report(), indent=2) + "\n"
    atomic_write_text(md, text_md)
    atomic_write_text(js, text_js)
    write_sidecar_info(out, command=command, config={**config, "summary": result.summary()}, seed=None)
    atomic_write_text(out, toml)
    return [out, md, js, sidecar_path(out)]
