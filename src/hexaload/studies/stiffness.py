"""How much the stiffness model matters (issue 19, SPEC §11.3): the paper's GSI against the
stiffness a specimen sees on a rig with real hydraulic legs.

The paper optimises GSI, the area-weighted mean over the regular workspace of
``LSI = K_local[3, 3]`` with legs ``k_i = EA / l_i``. A built rig differs from that model in two
ways: its legs are softer and their stiffness depends on where the piston sits (the closed oil
column, ``leg_model = "hydraulic"``), and the specimen sees ``1 / (n, 0)^T K^-1 (n, 0)`` (the
platform free to turn) with the loading rod and the load cell in series, not ``K[3, 3]``
(``min_axial_stiffness_kn_per_um``, the least of it over the cap). The legs of a built rig also
have bodies, which can collide and shrink the workspace. This study takes the designs of a run's
final front (the GSI-based one of ``hexaload reproduce``) and asks:

* how well the paper's GSI ranks them by the realistic stiffness (Spearman's rho, scipy);
* whether the paper's selection rule (the highest value among the feasible designs of the front)
  picks another design when it is applied to the realistic stiffness;
* by how much the realistic stiffness of x_init and x_opt (and of the selected designs) differs
  from their GSI;
* how much of that rests on the assumed leg parameters (:data:`SENSITIVITY_VARIANTS`).

The realistic stiffness is measured twice, to keep the two effects apart:

*on the paper's workspace*
    the realistic rig's stiffness (its legs, loading rod and load cell) over the cap of the
    paper's model (WSI with legs as lines), on the pose set of the index
    (:func:`stiffness_on_cap`): the stiffness model alone;
*on the realistic rig*
    the index ``min_axial_stiffness_kn_per_um`` of the realistic rig as it is, where the leg
    bodies may collide and shrink the cap (or leave no home pose): what the built rig gives.

Every number is the full model's; the run's own (surrogate) GSI is used only by the paper's
selection rule, as ``hexaload select`` uses it, and in one row of the rank table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io.jsonio import dumps
from hexaload.model.design import Design, Rig
from hexaload.model.indices import IndexSettings

__all__ = [
    "REALISTIC_LEG",
    "SENSITIVITY_VARIANTS",
    "STIFFNESS_PARAMETERS",
    "StiffnessStudy",
    "front_folder",
    "pick_highest",
    "rank_correlation",
    "realistic_rig",
    "run_stiffness",
    "stiffness_on_cap",
    "stiffness_study",
    "summary_markdown",
    "write_stiffness",
]

#: The realistic hydraulic leg of the study, applied over the run's rig (SPEC §11.3 parameters;
#: lengths mm, beta N/mm², volume mm³, stiffnesses kN/µm). Ø100 bore and Ø70 rod in a Ø160
#: barrel (over the default barrel length 0.9 l_min), mineral oil with an effective bulk modulus
#: of 1400 MPa, 0.5 l of dead oil per chamber (hoses and valve block), joints of 2 kN/µm each
#: (an assumed round figure for preloaded rolling-bearing joints of this size: 5 µm at the
#: 10 kN test force), a solid Ø60 steel loading rod of the design's L_rod and a 1 kN/µm load cell
#: (25 µm at a 25 kN cell's rated load). docs/stiffness.md gives the reasons, and the variants of
#: :data:`SENSITIVITY_VARIANTS` show what each assumption moves.
REALISTIC_LEG: dict[str, Any] = {
    "leg_model": "hydraulic",
    "bore_diameter": 100.0,
    "rod_diameter": 70.0,
    "barrel_diameter": 160.0,
    "oil_bulk_modulus": 1400.0,
    "dead_volume": 5e5,
    "u_joint_stiffness": 2.0,
    "s_joint_stiffness": 2.0,
    "loading_rod_diameter": 60.0,
    "load_cell_stiffness": 1.0,
}

#: Variants of the realistic rig's stiffness, each measured on the paper's workspace:
#: (name, description, numeric rig parameters replaced).
SENSITIVITY_VARIANTS: tuple[tuple[str, str, dict[str, float]], ...] = (
    ("stated", "the stated rig", {}),
    ("rigid_joints", "rigid joints", {"u_joint_stiffness": 0.0, "s_joint_stiffness": 0.0}),
    ("soft_joints", "joints 0.5 kN/µm", {"u_joint_stiffness": 0.5, "s_joint_stiffness": 0.5}),
    ("small_dead_volume", "dead volume 0.1 l", {"dead_volume": 1e5}),
    ("large_dead_volume", "dead volume 2 l", {"dead_volume": 2e6}),
    ("rigid_specimen_side", "rigid loading rod and load cell", {"loading_rod_diameter": 0.0, "load_cell_stiffness": 0.0}),
)

#: The indices evaluated under both rigs.
_INDICES = ("wsi_deg", "gsi_kn_per_um", "gli", "min_lsi_kn_per_um", "min_axial_stiffness_kn_per_um", "min_buckling_margin")
#: Index of the realistic stiffness.
_AXIAL = "min_axial_stiffness_kn_per_um"
#: The designs of the paper (x_init, x_opt) compared beside the selections.
_PAPER_DESIGNS = (("x_init", "baseline"), ("x_opt", "paper-optimum"))
#: Designs per batch of :func:`stiffness_on_cap` (a few MB of 6x6 matrices each).
_CAP_CHUNK = 16


def realistic_rig(rig: Rig | None = None) -> Rig:
    """``rig`` (default the built-in one) with the hydraulic legs of :data:`REALISTIC_LEG`."""
    rig = Rig() if rig is None else rig
    data = {k: getattr(rig, k) for k in type(rig).model_fields}
    data.update(REALISTIC_LEG)
    return Rig.from_mapping(data, source="realistic rig")


def front_folder(run: str | Path) -> Path:
    """The optimisation run folder of ``run``: the GSI-based run of a ``hexaload reproduce``
    folder (``06_optimisation/gsi``), else ``run`` itself (a ``hexaload optimize`` folder)."""
    run = Path(run)
    inner = run / "06_optimisation" / "gsi"
    return inner if (inner / "run.json").is_file() else run


def rank_correlation(a, b) -> dict[str, float | int]:
    """Spearman's rank correlation of the pairs of ``a`` and ``b`` where both are finite.

    Parameters
    ----------
    a, b : array_like, shape (n,)

    Returns
    -------
    dict
        ``rho``, its two-sided ``p`` value (scipy.stats.spearmanr; ties get average ranks) and the
        number ``n`` of pairs used; rho and p are NaN for fewer than 3 pairs or a constant side.
    """
    from scipy.stats import spearmanr

    a = np.asarray(a, dtype=float).reshape(-1)
    b = np.asarray(b, dtype=float).reshape(-1)
    if a.shape != b.shape:
        raise ValueError(f"a and b must have the same length, got {a.size} and {b.size}")
    ok = np.isfinite(a) & np.isfinite(b)
    n = int(ok.sum())
    if n < 3 or np.ptp(a[ok]) == 0 or np.ptp(b[ok]) == 0:
        return {"rho": float("nan"), "p": float("nan"), "n": n}
    res = spearmanr(a[ok], b[ok])
    return {"rho": float(res.statistic), "p": float(res.pvalue), "n": n}


def pick_highest(values, candidates) -> int | None:
    """Index of the highest finite value among the candidates (the first of equal ones), or None.

    Parameters
    ----------
    values : array_like, shape (n,)
    candidates : array_like of bool, shape (n,)
    """
    v = np.asarray(values, dtype=float).reshape(-1)
    ok = np.asarray(candidates, dtype=bool).reshape(-1) & np.isfinite(v)
    if not ok.any():
        return None
    return int(np.flatnonzero(ok)[np.argmax(v[ok])])


def _rank(values, index: int | None) -> int | None:
    """1-based rank of ``values[index]`` among the finite values, highest first (None when it is not finite)."""
    v = np.asarray(values, dtype=float)
    if index is None or not np.isfinite(v[index]):
        return None
    return int(np.sum(v[np.isfinite(v)] > v[index])) + 1


#: Rig parameters that may differ between the rigs of one :func:`stiffness_on_cap` call: they set
#: the leg and series stiffnesses, not where the joints and Q are.
STIFFNESS_PARAMETERS = frozenset({
    "leg_model", "leg_rigidity", "youngs_modulus", "u_joint_stiffness", "s_joint_stiffness", "oil_bulk_modulus",
    "dead_volume", "load_cell_stiffness", "loading_rod_diameter", "barrel_diameter", "bore_diameter", "rod_diameter",
    "barrel_length",
})  # fmt: skip


def _unit_leg_forces(J, w) -> np.ndarray:
    """``F = J^-T w`` per pose, shape ``(..., 6)``; a pose whose Jacobian is exactly singular gets inf."""
    from hexaload.model.statics import leg_forces

    try:
        return leg_forces(J, w)
    except np.linalg.LinAlgError:  # rare: solve pose by pose, a singular one carries no load path
        flat_J, flat_w = J.reshape(-1, 6, 6), np.broadcast_to(w, J.shape[:-1]).reshape(-1, 6)
        out = np.empty_like(flat_w)
        for i in range(flat_J.shape[0]):
            try:
                out[i] = leg_forces(flat_J[i], flat_w[i])
            except np.linalg.LinAlgError:
                out[i] = np.inf
        return out.reshape(J.shape[:-1])


def stiffness_on_cap(X, rigs, wsi_deg, settings: IndexSettings | None = None) -> list[dict[str, np.ndarray]]:
    """GSI and the least stiffness along n at Q of designs on given caps, under each rig's stiffness.

    The pose sets are the index kernel's for a cap ``psi <= wsi_deg``: GSI by Gauss-Legendre in
    ``1 - cos psi`` (``settings.gsi_nodes``) times the azimuth grid; the least axial stiffness
    over the scan rings ``psi = k * psi_scan_step_deg`` inside the cap, the pole included, and
    the boundary ring ``psi = wsi_deg`` (the fundamental sector for a symmetric layout, else the
    full circle). Feasibility is not checked: the cap is given, e.g. the paper's model's, so the
    stiffness of realistic legs can be measured on the paper's workspace even where their bodies
    would collide. The axial compliance is ``sum_i F_i^2 / k_i`` with the unit leg forces
    ``F = J^-T (n, 0)`` (equal to ``(n, 0)^T K^-1 (n, 0)``, :func:`hexaload.model.statics.axial_compliance`),
    plus the loading rod and the load cell; the poses, Jacobians and unit forces are computed once
    for all the rigs. Where the cap is a rig's own WSI, the results equal the kernel's
    ``gsi_kn_per_um`` and ``min_axial_stiffness_kn_per_um`` to rounding (tested).

    Parameters
    ----------
    X : array_like, shape (n, 5)
        Designs.
    rigs : Rig or sequence of Rig
        Rigs that differ at most in :data:`STIFFNESS_PARAMETERS` (the same joints and Q).
    wsi_deg : array_like, shape (n,)
        Polar angle of each design's cap, deg; NaN or 0: no cap (NaN results, as the indices).
    settings : IndexSettings, optional

    Returns
    -------
    list of dict
        Per rig (a single dict for a single Rig), ``gsi_kn_per_um`` and
        ``min_axial_stiffness_kn_per_um``, arrays of shape (n,), kN/µm.
    """
    from hexaload.model.geometry import mechanism
    from hexaload.model.kinematics import jacobian, leg_vectors, loading_pose
    from hexaload.model.legs import series_compliance
    from hexaload.model.statics import leg_stiffnesses

    single = isinstance(rigs, Rig)
    rigs = [rigs] if single else list(rigs)
    if not rigs:
        raise ValueError("rigs must hold at least one Rig")
    for other in rigs[1:]:
        differ = sorted(k for k in type(other).model_fields if getattr(other, k) != getattr(rigs[0], k)
                        and k not in STIFFNESS_PARAMETERS)  # fmt: skip
        if differ:
            raise ValueError(f"rigs must share their geometry; they differ in {', '.join(differ)}")
    st = IndexSettings() if settings is None else settings
    X = np.asarray(X, dtype=float).reshape(-1, 5)
    wsi_all = np.asarray(wsi_deg, dtype=float).reshape(-1)
    if wsi_all.size != X.shape[0]:
        raise ValueError(f"wsi_deg must have one value per design ({X.shape[0]}), got {wsi_all.size}")
    n = X.shape[0]
    out = [{"gsi_kn_per_um": np.full(n, np.nan), _AXIAL: np.full(n, np.nan)} for _ in rigs]
    gx, gw = np.polynomial.legendre.leggauss(st.gsi_nodes)
    step = math.radians(st.psi_scan_step_deg)
    has_cap = np.isfinite(wsi_all) & (wsi_all > 0)
    for start in range(0, n, _CAP_CHUNK):
        rows = np.arange(start, min(n, start + _CAP_CHUNK))
        rows = rows[has_cap[rows]]
        if rows.size == 0:
            continue
        mechs = [mechanism(X[rows], rig) for rig in rigs]
        m0 = mechs[0]
        grid = st if (st.use_symmetry and m0.symmetric) == st.use_symmetry else st.model_copy(update={"use_symmetry": False})
        phi, wphi = grid.azimuths(), grid.azimuth_weights()
        wsi = np.deg2rad(wsi_all[rows])
        # GSI: LSI = sum_i k_i (s_i . n)^2 at the Gauss-Legendre nodes in u = 1 - cos psi
        u = 0.5 * (gx[None, :] + 1.0) * (1.0 - np.cos(wsi))[:, None]
        p, R = loading_pose(m0, np.arccos(np.clip(1.0 - u, -1.0, 1.0))[:, :, None], phi[None, None, :])
        v = leg_vectors(m0, p, R)
        length = np.linalg.norm(v, axis=-1)
        cos2 = (np.sum(v * R[..., None, :, 2], axis=-1) / length) ** 2
        weight = gw[:, None] * wphi[None, :] / 2.0
        for res, mech in zip(out, mechs, strict=True):
            lsi = np.sum(leg_stiffnesses(mech, length) * cos2, axis=-1) / 1e6
            res["gsi_kn_per_um"][rows] = np.sum(lsi * weight, axis=(1, 2))
        # axial: the rings inside the cap and the boundary ring (repeated where a cap has fewer rings)
        k = int(math.ceil(float(wsi.max()) / step - 1e-9)) + 1
        psi = np.minimum(np.arange(k)[None, :] * step, wsi[:, None])
        p, R = loading_pose(m0, psi[:, :, None], phi[None, None, :])
        length = np.linalg.norm(leg_vectors(m0, p, R), axis=-1)
        nvec = R[..., :, 2]
        F = _unit_leg_forces(jacobian(m0, p, R), np.concatenate([nvec, np.zeros_like(nvec)], axis=-1))
        F2 = F * F
        for res, mech in zip(out, mechs, strict=True):
            comp = np.sum(F2 / leg_stiffnesses(mech, length), axis=-1) + np.asarray(series_compliance(mech))[:, None, None]
            res[_AXIAL][rows] = 1.0 / comp.max(axis=(1, 2)) / 1e6
    return out[0] if single else out


@dataclass(frozen=True)
class StiffnessStudy:
    """Result of :func:`stiffness_study` (arrays over the front's n designs, in its order).

    Attributes
    ----------
    run_dir : pathlib.Path
        The optimisation run whose final front was studied.
    X : numpy.ndarray, shape (n, 5)
        The front's designs (genes of SPEC §1).
    individual : numpy.ndarray of int, shape (n,)
        Their indices in the run's final population.
    run_gsi : numpy.ndarray, shape (n,)
        GSI as the run computed it (the surrogate's in the paper's procedure), kN/µm.
    paper, real : dict of str to numpy.ndarray, shape (n,)
        The indices ``wsi_deg``, ``gsi_kn_per_um``, ``gli``, ``min_lsi_kn_per_um``,
        ``min_axial_stiffness_kn_per_um`` and ``min_buckling_margin`` under the paper's rig (the
        run's) and under the realistic rig as it is; ``real["wsi_limit"]`` names what bounds the
        WSI there.
    cap : dict of str to numpy.ndarray, shape (n,)
        ``gsi_kn_per_um`` and ``min_axial_stiffness_kn_per_um`` of the realistic rig's stiffness
        on the paper's workspace (:func:`stiffness_on_cap` at ``paper["wsi_deg"]``).
    rig, real_rig : Rig
    settings : IndexSettings
    wsi_min : float
        The run's WSI constraint, deg: a design is feasible under a rig when its WSI reaches it.
    correlations : list of dict
        Spearman's rho of each ranking pair (``a``, ``b``, labels, ``all`` and ``feasible``).
    selection : dict
        The paper's rule on the run's values and on the full model's GSI, and the same rule on
        the realistic stiffness on the paper's workspace and on the realistic rig.
    designs : dict
        x_init, x_opt and the selected designs, every measure; x_opt against x_init.
    variants : list of dict
        Rank correlation and selection under each of :data:`SENSITIVITY_VARIANTS`.
    """

    run_dir: Path
    X: np.ndarray
    individual: np.ndarray
    run_gsi: np.ndarray
    paper: dict[str, np.ndarray]
    real: dict[str, np.ndarray]
    cap: dict[str, np.ndarray]
    rig: Rig
    real_rig: Rig
    settings: IndexSettings
    wsi_min: float
    correlations: list[dict[str, Any]]
    selection: dict[str, Any]
    designs: dict[str, Any]
    variants: list[dict[str, Any]]

    @property
    def feasible_paper(self) -> np.ndarray:
        """Designs meeting the WSI constraint under the paper's rig (full model), shape (n,)."""
        return self.paper["wsi_deg"] >= self.wsi_min

    @property
    def feasible_real(self) -> np.ndarray:
        """Designs meeting the WSI constraint under the realistic rig, shape (n,)."""
        return self.real["wsi_deg"] >= self.wsi_min

    def summary(self) -> dict[str, Any]:
        """Everything but the per-design arrays, JSON-ready (NaN stays NaN; :func:`dumps` writes null)."""
        interfering = self.real["wsi_limit"] == "leg_interference"
        return {
            "run": str(self.run_dir),
            "wsi_min_deg": self.wsi_min,
            "n_front": int(len(self.X)),
            "n_feasible_paper": int(self.feasible_paper.sum()),
            "n_feasible_real": int(self.feasible_real.sum()),
            "n_feasible_both": int((self.feasible_paper & self.feasible_real).sum()),
            "n_wsi_changed_by_real_rig": int(np.sum(self.paper["wsi_deg"] != self.real["wsi_deg"])),
            "n_limited_by_interference": int(interfering.sum()),
            "n_no_home_pose_real": int(np.sum(self.real["wsi_deg"] == 0)),
            "realistic_leg": {k: getattr(self.real_rig, k) for k in REALISTIC_LEG},
            "correlations": self.correlations,
            "selection": self.selection,
            "designs": self.designs,
            "variants": self.variants,
        }


def _evaluate(X, rig: Rig, settings: IndexSettings, scheduler, jobs: int) -> dict[str, np.ndarray]:
    from hexaload.model.evaluate import evaluate_designs

    cols = evaluate_designs(X, rig, settings, jobs=jobs, scheduler=scheduler, indices=_INDICES)
    return {k: np.asarray(cols[k]) for k in (*_INDICES, "wsi_limit")}


#: The rank pairs: (a, b, label of a, label of b, feasible under the paper's rig only or both).
_PAIRS = (
    ("paper_gsi", "cap_axial", "GSI (paper's model)", "realistic stiffness, paper's workspace", "paper"),
    ("run_gsi", "cap_axial", "GSI (the run's values)", "realistic stiffness, paper's workspace", "paper"),
    ("paper_gsi", "cap_gsi", "GSI (paper's model)", "GSI with the realistic legs", "paper"),
    ("paper_gsi", "paper_axial", "GSI (paper's model)", "min axial stiffness with EA/l legs", "paper"),
    ("paper_gsi", "real_axial", "GSI (paper's model)", "realistic stiffness, realistic rig", "both"),
)


def _measures(run_gsi, paper, real, cap) -> dict[str, np.ndarray]:
    return {
        "run_gsi": np.asarray(run_gsi, dtype=float), "paper_gsi": paper["gsi_kn_per_um"],
        "paper_axial": paper[_AXIAL], "cap_gsi": cap["gsi_kn_per_um"], "cap_axial": cap[_AXIAL],
        "real_axial": real[_AXIAL],
    }  # fmt: skip


def _correlations(measures, feasible: dict[str, np.ndarray]) -> list[dict[str, Any]]:
    out = []
    for key_a, key_b, label_a, label_b, where in _PAIRS:
        a, b, m = measures[key_a], measures[key_b], feasible[where]
        out.append({
            "a": key_a, "b": key_b, "label_a": label_a, "label_b": label_b, "feasible_under": where,
            "all": rank_correlation(a, b), "feasible": rank_correlation(a[m], b[m]),
        })  # fmt: skip
    return out


def _pick_record(i: int | None, X, individual, measures, paper, real, feasible) -> dict[str, Any] | None:
    if i is None:
        return None
    return {
        "index": i,
        "individual": int(individual[i]),
        "design": X[i].tolist(),
        "paper_wsi_deg": float(paper["wsi_deg"][i]),
        "paper_gsi_kn_per_um": float(paper["gsi_kn_per_um"][i]),
        "cap_axial_kn_per_um": float(measures["cap_axial"][i]),
        "cap_axial_rank": _rank(measures["cap_axial"], i),
        "real_wsi_deg": float(real["wsi_deg"][i]),
        "real_wsi_limit": str(real["wsi_limit"][i]),
        "real_axial_kn_per_um": float(real[_AXIAL][i]),
        "feasible_paper": bool(feasible["paper"][i]),
        "feasible_real": bool(feasible["real"][i]),
    }


def _selection(front_objectives, X, individual, measures, paper, real, feasible) -> dict[str, Any]:
    from hexaload.optimisation.selection import select_index

    picks = {
        "paper_rule": select_index(front_objectives, "max-gsi"),  # as `hexaload select` (the paper's rule)
        "paper_rule_full_model": pick_highest(measures["paper_gsi"], feasible["paper"]),
        "realistic_rule": pick_highest(measures["cap_axial"], feasible["paper"]),
        "realistic_rule_real_rig": pick_highest(measures["real_axial"], feasible["real"]),
    }
    out: dict[str, Any] = {k: _pick_record(i, X, individual, measures, paper, real, feasible) for k, i in picks.items()}
    out["n_ranked_cap"] = int(np.isfinite(measures["cap_axial"]).sum())
    for rule, measure in (("realistic_rule", "cap_axial"), ("realistic_rule_real_rig", "real_axial")):
        j = picks[rule]
        for base in ("paper_rule", "paper_rule_full_model"):
            i = picks[base]
            changed = None if i is None or j is None else bool(i != j)
            gain = float("nan")
            if changed is not None and measures[measure][i] > 0:
                gain = float(100.0 * (measures[measure][j] / measures[measure][i] - 1.0))
            out[f"{rule}_changes_from_{base}"] = changed
            out[f"{rule}_gain_over_{base}_pct"] = gain
    return out


def _design_record(x, values: dict[str, float]) -> dict[str, Any]:
    gsi = values["paper_gsi"]
    rel = lambda v: float(100.0 * (v / gsi - 1.0)) if np.isfinite(gsi) and gsi > 0 else float("nan")  # noqa: E731
    return {
        "design": np.asarray(x, dtype=float).tolist(),
        **{k: float(v) for k, v in values.items()},
        "cap_axial_vs_paper_gsi_pct": rel(values["cap_axial"]),
        "cap_gsi_vs_paper_gsi_pct": rel(values["cap_gsi"]),
        "paper_axial_vs_paper_gsi_pct": rel(values["paper_axial"]),
        "real_axial_vs_paper_gsi_pct": rel(values["real_axial"]),
    }


def _values(run_gsi, paper, real, cap, i) -> dict[str, float]:
    m = _measures(run_gsi, paper, real, cap)
    out = {k: float(v[i]) for k, v in m.items() if k != "run_gsi"}
    out.update(paper_wsi_deg=float(paper["wsi_deg"][i]), real_wsi_deg=float(real["wsi_deg"][i]),
               real_min_buckling_margin=float(real["min_buckling_margin"][i]))  # fmt: skip
    return out


def _designs(rig, real_rig, settings, selection, X, run_gsi, paper, real, cap) -> dict[str, Any]:
    named = np.stack([Design.from_name(n).to_array() for _, n in _PAPER_DESIGNS])
    p = _evaluate(named, rig, settings, None, 1)
    r = _evaluate(named, real_rig, settings, None, 1)
    c = stiffness_on_cap(named, real_rig, p["wsi_deg"], settings)
    out: dict[str, Any] = {}
    for j, (label, _name) in enumerate(_PAPER_DESIGNS):
        out[label] = _design_record(named[j], _values(np.full(len(named), np.nan), p, r, c, j))
    for key in ("paper_rule", "paper_rule_full_model", "realistic_rule", "realistic_rule_real_rig"):
        s = selection[key]
        if s is not None:
            out[key] = _design_record(X[s["index"]], _values(run_gsi, paper, real, cap, s["index"]))
    a, b = out["x_init"], out["x_opt"]
    out["x_opt_over_x_init_pct"] = {
        k: float(100.0 * (b[k] / a[k] - 1.0)) if a[k] > 0 else float("nan")
        for k in ("paper_gsi", "cap_gsi", "paper_axial", "cap_axial", "real_axial")
    }
    return out


def stiffness_study(
    run,
    *,
    rig: Rig | None = None,
    real_rig: Rig | None = None,
    settings: IndexSettings | None = None,
    wsi_min: float | None = None,
    variants: bool = True,
    jobs: int = 1,
    scheduler=None,
) -> StiffnessStudy:
    """Compare the paper's GSI with the stiffness a specimen sees on a realistic rig (module docstring).

    Parameters
    ----------
    run : path or RunFront
        A finished ``hexaload optimize`` run folder, or a ``hexaload reproduce`` folder (its
        GSI-based run, :func:`front_folder`), or a :class:`hexaload.runs.mechanism.RunFront`.
    rig : Rig, optional
        The paper's rig; default: the run's recorded rig.
    real_rig : Rig, optional
        The realistic rig; default: :func:`realistic_rig` of ``rig``.
    settings : IndexSettings, optional
        Default: the run's recorded settings.
    wsi_min : float, optional
        WSI constraint, deg; default: the run's (25 in the paper).
    variants : bool
        Also measure :data:`SENSITIVITY_VARIANTS` (each a copy of ``real_rig`` with the listed
        parameters replaced) on the paper's workspace.
    jobs : int
        Worker processes for the index evaluations (1: in this process).
    scheduler : Scheduler or str, optional
        Where the front's chunks are evaluated instead (:mod:`hexaload.execution`).

    Returns
    -------
    StiffnessStudy
    """
    from hexaload.runs.mechanism import RunFront, read_run_front
    from hexaload.studies.selection import run_rig_and_settings

    front = run if isinstance(run, RunFront) else read_run_front(front_folder(run))
    run_rig, run_settings = run_rig_and_settings(front)
    rig = run_rig if rig is None else rig
    settings = run_settings if settings is None else settings
    real_rig = realistic_rig(rig) if real_rig is None else real_rig
    if wsi_min is None:
        extra = front.info.get("config", {}).get("extra") or {}
        wsi_min = float(extra.get("wsi_min_deg", 25.0))
    if not math.isfinite(wsi_min):
        raise ValueError(f"wsi_min must be a finite number of degrees, got {wsi_min}")
    X = np.asarray(front.X, dtype=float)
    run_gsi = np.asarray(front.objectives[:, 1], dtype=float)
    paper = _evaluate(X, rig, settings, scheduler, jobs)
    real = _evaluate(X, real_rig, settings, scheduler, jobs)
    variant_rigs = [real_rig.with_values(update, source=f"variant {name}") if update else real_rig
                    for name, _, update in (SENSITIVITY_VARIANTS if variants else ())]  # fmt: skip
    caps = stiffness_on_cap(X, [real_rig, *variant_rigs], paper["wsi_deg"], settings)
    cap = caps[0]
    feasible = {"paper": paper["wsi_deg"] >= wsi_min, "real": real["wsi_deg"] >= wsi_min}
    feasible["both"] = feasible["paper"] & feasible["real"]
    measures = _measures(run_gsi, paper, real, cap)
    correlations = _correlations(measures, feasible)
    selection = _selection(front.objectives, X, front.individual, measures, paper, real, feasible)
    designs = _designs(rig, real_rig, settings, selection, X, run_gsi, paper, real, cap)
    rows = []
    paper_pick = selection["paper_rule"]["index"] if selection["paper_rule"] else None
    stated_pick = selection["realistic_rule"]["index"] if selection["realistic_rule"] else None
    for (name, description, update), v in zip(SENSITIVITY_VARIANTS if variants else (), caps[1:], strict=True):
        pick = pick_highest(v[_AXIAL], feasible["paper"])
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = v[_AXIAL] / paper["gsi_kn_per_um"]
        rows.append({
            "name": name,
            "description": description,
            "changes": update,
            "rho_all": rank_correlation(paper["gsi_kn_per_um"], v[_AXIAL]),
            "rho_feasible": rank_correlation(paper["gsi_kn_per_um"][feasible["paper"]], v[_AXIAL][feasible["paper"]]),
            "pick_index": pick,
            "pick_design": None if pick is None else X[pick].tolist(),
            "pick_axial_kn_per_um": float("nan") if pick is None else float(v[_AXIAL][pick]),
            "same_pick_as_stated": None if pick is None or stated_pick is None else bool(pick == stated_pick),
            "paper_pick_rank": _rank(v[_AXIAL], paper_pick),
            "n_ranked": int(np.isfinite(v[_AXIAL]).sum()),
            "median_axial_over_gsi": float(np.nanmedian(ratio)) if np.isfinite(ratio).any() else float("nan"),
        })  # fmt: skip
    return StiffnessStudy(
        run_dir=front.run_dir, X=X, individual=np.asarray(front.individual), run_gsi=run_gsi, paper=paper, real=real,
        cap=cap, rig=rig, real_rig=real_rig, settings=settings, wsi_min=float(wsi_min), correlations=correlations,
        selection=selection, designs=designs, variants=rows,
    )  # fmt: skip


# ----------------------------------------------------------------------------------------------
# writing


def _fmt(x, digits: int = 4) -> str:
    from hexaload.io import format_number

    return format_number(x, digits)


def _pct(x) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{x:+.1f} %"


def _rho(c: dict[str, Any]) -> str:
    if not np.isfinite(c["rho"]):
        return f"n/a (n = {c['n']})"
    return f"{c['rho']:.3f} (n = {c['n']}, p = {c['p']:.2g})"


def _genes(x) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in x) + "]"


def _leg_text(rig: Rig) -> str:
    if rig.leg_model != "hydraulic":
        return f"legs k = EA/l with EA = {rig.leg_rigidity:.4g} N"
    cell = "rigid" if rig.load_cell_stiffness == 0 else f"{rig.load_cell_stiffness:g} kN/µm"
    rod = "rigid" if rig.loading_rod_diameter == 0 else f"Ø{rig.loading_rod_diameter:g} mm steel"
    joints = lambda k: "rigid" if k == 0 else f"{k:g} kN/µm"  # noqa: E731
    return (
        f"hydraulic legs: Ø{rig.bore_diameter:g} mm bore, Ø{rig.rod_diameter:g} mm rod, Ø{rig.barrel_diameter:g} mm "
        f"barrel, β = {rig.oil_bulk_modulus:g} N/mm², dead volume {rig.dead_volume / 1e6:g} l per chamber, "
        f"base joints {joints(rig.u_joint_stiffness)}, platform joints {joints(rig.s_joint_stiffness)}, "
        f"E = {rig.youngs_modulus:g} N/mm²; loading rod {rod}, load cell {cell}"
    )


def summary_markdown(result: StiffnessStudy) -> str:
    """The study's ``summary.md`` text (paragraphs and tables, no heading)."""
    from hexaload.io import table_to_markdown

    s = result.summary()
    sel = s["selection"]
    wmin = f"{result.wsi_min:g}°"
    lines = [
        f"Front: `{result.run_dir}`, {s['n_front']} designs; WSI ≥ {wmin} under the paper's model (full model): "
        f"{s['n_feasible_paper']}, on the realistic rig: {s['n_feasible_real']}, both: {s['n_feasible_both']}. "
        f"Realistic rig: the paper's rig with {_leg_text(result.real_rig)}. Its leg bodies bound the WSI of "
        f"{s['n_limited_by_interference']} designs (leg interference; no collision-free home pose: "
        f"{s['n_no_home_pose_real']}). The realistic stiffness is measured *on the paper's workspace* (the "
        "realistic legs, loading rod and load cell over the paper's model's cap: the stiffness model alone) and "
        "*on the realistic rig* (the index on the rig as it is, its bodies shrinking the cap).\n",
        "\n**Ranking.** Spearman's ρ of the front's designs ranked by each pair (all designs with both values "
        f"defined; and only those with WSI ≥ {wmin} under the paper's model, or under both rigs for the last row):\n\n",
        table_to_markdown(
            ["ranked by", "against", "all designs", "feasible designs"],
            [[c["label_a"], c["label_b"], _rho(c["all"]), _rho(c["feasible"])] for c in s["correlations"]],
        ),
        "\n**Selection.** ",
    ]
    pr, pf = sel["paper_rule"], sel["paper_rule_full_model"]
    rr, rq = sel["realistic_rule"], sel["realistic_rule_real_rig"]
    if pr is not None:
        rank = "undefined" if pr["cap_axial_rank"] is None else (
            f"rank {pr['cap_axial_rank']} of the front's {sel['n_ranked_cap']} by it")
        lines.append(
            f"The paper's rule (highest GSI, the run's values) picks {_genes(pr['design'])}: GSI "
            f"{_fmt(pr['paper_gsi_kn_per_um'])} kN/µm, WSI {pr['paper_wsi_deg']:.2f}° (full model), realistic stiffness "
            f"{_fmt(pr['cap_axial_kn_per_um'])} kN/µm on the paper's workspace ({rank}). "
        )
    if pf is not None:
        lines.append(
            f"On the full model's GSI among the feasible designs it picks {_genes(pf['design'])} (realistic stiffness "
            f"{_fmt(pf['cap_axial_kn_per_um'])} kN/µm). "
        )
    if rr is None:
        lines.append(f"No design of the front reaches WSI {wmin} under the paper's model, so the rule picks none. ")
    else:
        changed = sel["realistic_rule_changes_from_paper_rule"]
        lines.append(
            f"The same rule applied to the realistic stiffness on the paper's workspace picks {_genes(rr['design'])}: "
            f"{_fmt(rr['cap_axial_kn_per_um'])} kN/µm, GSI {_fmt(rr['paper_gsi_kn_per_um'])} kN/µm. The selected design "
            f"**{'changes' if changed else 'does not change'}**"
            + (f" ({_pct(sel['realistic_rule_gain_over_paper_rule_pct'])} realistic stiffness over the paper's pick, "
               f"{_pct(sel['realistic_rule_gain_over_paper_rule_full_model_pct'])} over the full-model GSI pick). "
               if changed else ". ")
        )  # fmt: skip
    if rq is None:
        lines.append(f"On the realistic rig no design of the front reaches WSI {wmin}.\n")
    else:
        lines.append(
            f"On the realistic rig (its bodies, feasible designs only) the rule picks {_genes(rq['design'])}: "
            f"{_fmt(rq['real_axial_kn_per_um'])} kN/µm, WSI {rq['real_wsi_deg']:.2f}°"
            + ("" if pr is None else f"; the paper's pick has WSI {pr['real_wsi_deg']:.2f}° there ({pr['real_wsi_limit']})")
            + ".\n"
        )
    d = s["designs"]
    labels = {"x_init": "x_init (baseline)", "x_opt": "x_opt (paper)", "paper_rule": "paper's pick",
              "paper_rule_full_model": "GSI pick, full model", "realistic_rule": "realistic pick",
              "realistic_rule_real_rig": "realistic pick, realistic rig"}  # fmt: skip
    rows = [
        [label, d[k]["paper_wsi_deg"], d[k]["paper_gsi"], d[k]["cap_gsi"], d[k]["paper_axial"], d[k]["cap_axial"],
         _pct(d[k]["cap_axial_vs_paper_gsi_pct"]), d[k]["real_wsi_deg"], d[k]["real_axial"], d[k]["real_min_buckling_margin"]]
        for k, label in labels.items() if k in d
    ]  # fmt: skip
    lines += [
        "\n**The paper's GSI against the realistic stiffness** (kN/µm). GSI: mean K[3,3] over the cap with EA/l legs "
        "(the paper's); with the realistic legs; the least stiffness along n at Q over the cap from K⁻¹ with EA/l legs "
        "and with the realistic rig's legs, loading rod and load cell (paper's workspace); the WSI and that "
        "stiffness on the realistic rig; the least buckling margin P_cr/F there:\n\n",
        table_to_markdown(
            ["design", "WSI (deg)", "GSI", "GSI, realistic legs", "min axial, EA/l", "min axial, realistic",
             "realistic vs GSI", "WSI, realistic rig", "min axial, realistic rig", "min buckling margin"],
            rows,
        ),
    ]  # fmt: skip
    imp = d["x_opt_over_x_init_pct"]
    lines.append(
        f"\nx_opt against x_init: GSI {_pct(imp['paper_gsi'])} (the paper's model), {_pct(imp['cap_gsi'])} with the "
        f"realistic legs; least axial stiffness {_pct(imp['paper_axial'])} with EA/l legs, {_pct(imp['cap_axial'])} "
        f"with the realistic rig's stiffness (paper's workspace), {_pct(imp['real_axial'])} on the realistic rig.\n"
    )
    if s["variants"]:
        vrows = [[
            v["description"], _rho(v["rho_all"]), _rho(v["rho_feasible"]), v["median_axial_over_gsi"],
            "none" if v["pick_design"] is None else _genes(v["pick_design"]),
            "n/a" if v["same_pick_as_stated"] is None else ("yes" if v["same_pick_as_stated"] else "no"),
            "n/a" if v["paper_pick_rank"] is None else f"{v['paper_pick_rank']} of {v['n_ranked']}",
        ] for v in s["variants"]]  # fmt: skip
        lines += [
            "\n**What the assumptions move.** Each row changes the realistic rig's stiffness as named, measured on the "
            "paper's workspace: ρ of the paper's GSI against it (all designs; feasible ones), the median over the "
            "front of realistic stiffness / GSI, the realistic pick (highest realistic stiffness among the feasible "
            "designs), whether it is the stated rig's, and the paper's pick's rank by it:\n\n",
            table_to_markdown(
                ["variant", "ρ (all)", "ρ (feasible)", "median ratio", "realistic pick", "same pick",
                 "paper's pick rank"],
                vrows,
            ),
        ]  # fmt: skip
    return "".join(lines)


def _front_columns(result: StiffnessStudy) -> dict[str, Any]:
    from hexaload.model.vocabulary import GENE_NAMES

    cols: dict[str, Any] = {"individual": result.individual}
    cols.update({g: result.X[:, j] for j, g in enumerate(GENE_NAMES)})
    cols["run_gsi_kn_per_um"] = result.run_gsi
    for k in _INDICES:
        cols[f"paper_{k}"] = result.paper[k]
    for k in _INDICES:
        cols[f"real_{k}"] = result.real[k]
    cols["real_wsi_limit"] = [str(v) for v in result.real["wsi_limit"]]
    cols["cap_gsi_kn_per_um"] = result.cap["gsi_kn_per_um"]
    cols[f"cap_{_AXIAL}"] = result.cap[_AXIAL]
    cols["feasible_paper"] = result.feasible_paper
    cols["feasible_real"] = result.feasible_real
    return cols


def write_stiffness(
    result: StiffnessStudy, out: str | Path, *, config: dict[str, Any], command: str = "stiffness"
) -> str:
    """Write ``front.csv`` (every design under both rigs), ``summary.json``, ``summary.md`` and
    ``run.json`` into folder ``out`` (staged, moved in together: a failure writes nothing);
    returns the Markdown summary."""
    from hexaload.io import atomic_write_text, staged_dir, write_csv
    from hexaload.runs.metadata import write_run_info

    md = summary_markdown(result)
    with staged_dir(out) as tmp:
        write_csv(tmp / "front.csv", _front_columns(result))
        atomic_write_text(tmp / "summary.json", dumps(result.summary(), indent=2) + "\n")
        atomic_write_text(tmp / "summary.md", md)
        write_run_info(tmp, command=command, config=config, seed=None)
    return md


def run_stiffness(
    run: str | Path,
    out: str | Path,
    *,
    rig: Rig | None = None,
    real_rig: Rig | None = None,
    jobs: int = 1,
    scheduler=None,
    command: str = "stiffness",
) -> tuple[StiffnessStudy, str]:
    """:func:`stiffness_study` of ``run`` written into ``out`` by :func:`write_stiffness`; returns
    the result and its Markdown summary."""
    res = stiffness_study(run, rig=rig, real_rig=real_rig, jobs=jobs, scheduler=scheduler)
    config = {"run": str(res.run_dir), "rig": res.rig, "real_rig": res.real_rig, "settings": res.settings,
              "wsi_min_deg": res.wsi_min, "variants": [list(v) for v in SENSITIVITY_VARIANTS]}  # fmt: skip
    return res, write_stiffness(res, out, config=config, command=command)
