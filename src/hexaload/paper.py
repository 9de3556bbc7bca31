"""The published numbers of the paper hexaload reproduces, and nothing else.

Zhang et al., *Biomimetics* 2026, 11, 444: "Bio-inspired sensitivity-weighted NSGA-II
optimization of a 6-UPS parallel loading mechanism for aero-engine pylon vector-force loading".

Every value here is copied from the paper (table, figure or section named in each comment) and
used only to print it beside hexaload's own result; no computation reads it as an input, with
one exception: :data:`DESIGNS`, the paper's two reference designs, which the built-in design
names ``baseline`` and ``paper-optimum`` stand for. Keys of per-index mappings are the index
names of :mod:`hexaload.model.vocabulary` (``wsi_deg``, ``gsi_kn_per_um``, ``gli``).
"""

from __future__ import annotations

__all__ = [
    "CAMPAIGN_RESULTS",
    "DESIGNS",
    "DIRECT_RUN_HOURS",
    "IMPROVEMENTS_PCT",
    "POSTURE_MAX_REDUCTION_N",
    "TABLE1",
    "TABLE2",
    "TABLE3",
    "TABLE4",
    "VALIDATION_MRE_PCT",
]

#: The reference designs (Table 4): ``x_init`` ("baseline") and ``x_opt`` ("paper-optimum"),
#: genes in the order rod_length (mm), theta_platform, theta_base (deg), radius_ratio, stroke (mm).
DESIGNS: dict[str, tuple[float, float, float, float, float]] = {
    "baseline": (300.0, 25.0, 25.0, 0.90, 350.0),
    "paper-optimum": (300.0, 26.34, 27.22, 0.84, 378.15),
}

#: Table 1: 10-fold cross-validation of the MARS models on the 1000 training samples.
TABLE1: dict[str, dict[str, float]] = {
    "wsi_deg": {"mse": 0.202, "r2": 0.995, "gcv": 4.572e-3, "nrmse": 1.498e-2},
    "gsi_kn_per_um": {"mse": 9.708e-6, "r2": 0.998, "gcv": 1.176e-3, "nrmse": 7.789e-3},
    "gli": {"mse": 1.078e-4, "r2": 0.998, "gcv": 4.586e-4, "nrmse": 4.392e-3},
}

#: Table 2: top-50 means of (WSI deg, GSI kN/um, GLI) per weighting scheme.
TABLE2: dict[str, tuple[float, float, float]] = {
    "unweighted": (34.929, 1.1093, 6.4168),
    "gsi": (35.396, 1.1097, 6.3984),
    "wsi": (35.423, 1.1071, 6.4127),
    "gli": (35.352, 1.1034, 6.4233),
}

#: Table 3: normalised Pareto-quality indicators (HV, IGD, GD, Spacing) per method.
TABLE3: dict[str, tuple[float, float, float, float]] = {
    "nsga2-unweighted": (0.7396, 0.0206, 0.0015, 0.0248),
    "nsga2-gsi": (0.7360, 0.0233, 0.0009, 0.0265),
    "nsga2-wsi": (0.7382, 0.0207, 0.0006, 0.0241),
    "nsga2-gli": (0.7381, 0.0211, 0.0011, 0.0205),
    "nsga3": (0.7304, 0.0310, 0.0019, 0.0244),
    "spea2": (0.7334, 0.0177, 0.0028, 0.0113),
    "moead": (0.5891, 0.2492, 0.0005, 0.0175),
    "mopso": (0.7386, 0.0234, 0.0010, 0.0268),
}

#: Table 4: (WSI deg, GSI kN/um, GLI) of the reference designs.
TABLE4: dict[str, tuple[float, float, float]] = {
    "baseline": (19.8, 1.101, 4.15),
    "paper-optimum": (28.8, 1.27, 5.27),
}

#: Table 4: the stated improvements of x_opt over x_init, %.
IMPROVEMENTS_PCT: dict[str, float] = {"wsi_deg": 45.4, "gsi_kn_per_um": 15.4, "gli": 27.1}

#: §3.3: mean relative errors of MARS on the 50 Pareto-region validation points (Figure 9), %.
VALIDATION_MRE_PCT: dict[str, float] = {"wsi_deg": 3.65, "gsi_kn_per_um": 1.14, "gli": 2.47}

#: §4.3: the prototype's loading errors over the 240 conditions (Figure 13).
CAMPAIGN_RESULTS: dict[str, float] = {
    "magnitude_rmse_N": 9.35,
    "magnitude_max_N": 63.42,
    "direction_rmse_deg": 0.175,
    "direction_max_deg": 1.15,
}

#: Figure 3: largest reduction of the peak leg force by posture adjustment, N ("up to 400 N").
POSTURE_MAX_REDUCTION_N = 400.0

#: §3.3: duration of the paper's direct full-model optimisation, hours ("about 30 h").
DIRECT_RUN_HOURS = 30.0
