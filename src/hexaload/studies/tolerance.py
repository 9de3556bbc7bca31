"""Manufacturing-tolerance study (beyond the paper): how joint-position errors spread the indices.

Each sample perturbs the twelve joint centres (six on the base, six on the platform) by
independent normal errors of standard deviation ``sigma_joint_mm`` in x, y and z, keeps the
nominal specimen point Q, home height and leg limits (the controller still commands the
nominal loading poses), and evaluates WSI, GSI and GLI of the perturbed rig with the full-circle
search (a perturbed rig has no symmetry). The study answers "how much of the computed
advantage of a design survives realistic assembly errors".
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.execution import map_tasks
from hexaload.io.jsonio import dumps
from hexaload.model.design import Design, Rig
from hexaload.model.geometry import mechanism
from hexaload.model.indices import LIMIT_NAMES, IndexSettings, compute_indices
from hexaload.validation import MAX_MONTE_CARLO, check_size

__all__ = ["ToleranceResult", "perturbed_mechanism", "tolerance_study", "write_tolerance"]


def perturbed_mechanism(design: Design, rig: Rig, base_errors, platform_errors):
    """The mechanism of ``design`` with joint errors added (mm).

    Parameters
    ----------
    base_errors, platform_errors : array_like, shape (n, 6, 3)

    Returns
    -------
    Mechanism
        Batch shape (n,), marked ``symmetric=False``.
    """
    base_errors = np.asarray(base_errors, dtype=float)
    platform_errors = np.asarray(platform_errors, dtype=float)
    if base_errors.ndim != 3 or base_errors.shape[1:] != (6, 3) or platform_errors.shape != base_errors.shape:
        raise ValueError(
            f"joint errors must have shape (n, 6, 3) each, got {base_errors.shape} and {platform_errors.shape}"
        )
    n = base_errors.shape[0]
    nominal = mechanism(np.broadcast_to(design.to_array(), (n, 5)), rig)
    return dataclasses.replace(
        nominal,
        base_joints=nominal.base_joints + base_errors,
        platform_joints=nominal.platform_joints + platform_errors,
        symmetric=False,
    )


def _task(args):
    design, rig, settings, eb, ep = args
    r = compute_indices(perturbed_mechanism(design, rig, eb, ep), settings=settings)
    return np.column_stack([r.wsi_deg, r.gsi_kn_per_um, r.gli, r.limit])


@dataclass(frozen=True)
class ToleranceResult:
    """Samples and summary of :func:`tolerance_study` (arrays of length n)."""

    nominal: dict[str, float]
    wsi_deg: np.ndarray
    gsi_kn_per_um: np.ndarray
    gli: np.ndarray
    limit: np.ndarray
    sigma_joint_mm: float
    seed: int

    def summary(self) -> dict[str, dict[str, float]]:
        """Mean, standard deviation, 5 %/50 %/95 % quantiles and the nominal value per index."""
        out = {}
        for key in ("wsi_deg", "gsi_kn_per_um", "gli"):
            v = getattr(self, key)
            q5, q50, q95 = np.quantile(v, [0.05, 0.5, 0.95])
            out[key] = {
                "nominal": self.nominal[key],
                "mean": float(v.mean()),
                "std": float(v.std(ddof=1)) if v.size > 1 else 0.0,
                "q05": float(q5),
                "median": float(q50),
                "q95": float(q95),
            }
        return out

    def figure(self, *, label: str = ""):
        """Histograms of the three indices with the nominal value and the 5-95 % band."""
        from hexaload.plotting.tolerance import figure_tolerance

        title = f"{label + ': ' if label else ''}joint-position errors σ = {self.sigma_joint_mm:g} mm, {self.wsi_deg.size} samples"
        samples = {"wsi_deg": self.wsi_deg, "gsi_kn_per_um": self.gsi_kn_per_um, "gli": self.gli}
        return figure_tolerance(samples, self.summary(), title=title)

    def limit_counts(self) -> dict[str, int]:
        """How often each constraint bounds the WSI across the samples."""
        names, counts = np.unique(np.asarray(LIMIT_NAMES, dtype=object)[self.limit], return_counts=True)
        return {str(k): int(c) for k, c in zip(names, counts, strict=True)}


def tolerance_study(
    design: Design,
    rig: Rig | None = None,
    *,
    sigma_joint_mm: float = 0.5,
    n_samples: int = 200,
    seed: int = 0,
    jobs: int = 1,
    scheduler=None,
    settings: IndexSettings | None = None,
    on_progress: Callable[[int], None] | None = None,
) -> ToleranceResult:
    """Monte Carlo of the indices under joint-position errors (see the module docstring).

    Parameters
    ----------
    sigma_joint_mm : float
        Standard deviation of each coordinate of each joint centre, mm (>= 0).
    n_samples : int
        Number of perturbed rigs.
    seed : int
        Seed of ``numpy.random.default_rng``. Every error is drawn here, before the tasks, so
        the samples do not depend on the chunks nor on where they are evaluated.
    jobs : int
        Worker processes (1: in this process).
    scheduler : Scheduler or str, optional
        Where the chunks of 16 samples run instead (:mod:`hexaload.execution`).
    """
    if not (np.isfinite(sigma_joint_mm) and sigma_joint_mm >= 0):
        raise ValueError(f"sigma_joint_mm must be finite and >= 0 mm, got {sigma_joint_mm}")
    check_size(n_samples, "n_samples", MAX_MONTE_CARLO, 2048, items="perturbed rigs")
    rig = Rig() if rig is None else rig
    settings = IndexSettings() if settings is None else settings
    nom = compute_indices(design, rig, settings)
    if not (np.isfinite(nom.gsi_kn_per_um) and np.isfinite(nom.gli)):
        raise ValueError(
            "design: has no home pose on this rig (its indices are undefined), so there is no spread of them "
            "to study; check the rig (base_radius, dead_length, home_fraction) and the design"
        )
    rng = np.random.default_rng(seed)
    eb = rng.normal(0.0, sigma_joint_mm, (n_samples, 6, 3))
    ep = rng.normal(0.0, sigma_joint_mm, (n_samples, 6, 3))
    chunk = 16
    tasks = [(design, rig, settings, eb[i : i + chunk], ep[i : i + chunk]) for i in range(0, n_samples, chunk)]
    done = None if on_progress is None else (lambda t, _r: on_progress(t[3].shape[0]))
    names = [f"samples {i}-{min(i + chunk, n_samples) - 1}" for i in range(0, n_samples, chunk)]
    res = np.concatenate(map_tasks(_task, tasks, jobs=jobs, scheduler=scheduler, on_done=done, names=names), axis=0)
    nominal = {"wsi_deg": float(nom.wsi_deg), "gsi_kn_per_um": float(nom.gsi_kn_per_um), "gli": float(nom.gli)}
    return ToleranceResult(
        nominal=nominal,
        wsi_deg=res[:, 0],
        gsi_kn_per_um=res[:, 1],
        gli=res[:, 2],
        limit=res[:, 3].astype(int),
        sigma_joint_mm=float(sigma_joint_mm),
        seed=seed,
    )


def write_tolerance(
    result: ToleranceResult, out: str | Path, *, label: str, config: dict[str, Any], command: str = "tolerance"
) -> str:
    """Write ``samples.csv``, ``summary.json``, ``summary.md``, ``tolerance.png`` and ``run.json``
    into folder ``out`` (staged, moved in together: a failure writes nothing); returns the
    Markdown summary table."""
    from hexaload.io import staged_dir

    with staged_dir(out) as tmp:
        return _write_tolerance(result, tmp, label=label, config=config, command=command)


def _write_tolerance(result: ToleranceResult, out: Path, *, label: str, config: dict[str, Any], command: str) -> str:
    from hexaload.io import atomic_write_text, save_figure, table_to_markdown, write_csv
    from hexaload.runs.metadata import write_run_info

    n = result.wsi_deg.size
    write_csv(
        out / "samples.csv",
        {
            "sample": list(range(n)),
            "wsi_deg": result.wsi_deg,
            "gsi_kn_per_um": result.gsi_kn_per_um,
            "gli": result.gli,
            "wsi_limit": [LIMIT_NAMES[i] for i in result.limit],
        },
    )
    summary = result.summary()
    atomic_write_text(out / "summary.json", dumps({"summary": summary, "limits": result.limit_counts()}, indent=2) + "\n")
    rows = [[k, s["nominal"], s["mean"], s["std"], s["q05"], s["q95"]] for k, s in summary.items()]
    md = table_to_markdown(["index", "nominal", "mean", "std", "5 %", "95 %"], rows)
    atomic_write_text(out / "summary.md", f"Joint errors sigma = {result.sigma_joint_mm:g} mm, {n} samples, seed {result.seed}.\n\n" + md)
    save_figure(result.figure(label=label), out / "tolerance.png")
    write_run_info(out, command=command, config=config, seed=result.seed)
    return md
