"""Markdown report of a calibration study (SPEC §8)."""

from __future__ import annotations

from hexaload.io.tables import table_to_markdown
from hexaload.paper import TABLE4 as PAPER_TABLE4

__all__ = ["calibration_markdown", "score_markdown"]

_INDEX = (("WSI (deg)", 0), ("GSI (kN/um)", 1), ("GLI", 2))


def _table(score: dict) -> str:
    rows = []
    for i, name in enumerate(("baseline", "paper-optimum")):
        for label, j in _INDEX:
            paper = PAPER_TABLE4[name][j]
            ours = score["values"][i, j]
            rows.append([name, label, paper, ours, f"{100 * score['rel_error'][i, j]:+.1f} %"])
    return table_to_markdown(["design", "index", "paper (Table 4)", "hexaload", "relative error"], rows)


def _rig_lines(rig) -> str:
    return "\n".join(f"- `{k}` = {v!r}" for k, v in rig.model_dump().items()) + "\n"


def calibration_markdown(result, *, n_samples: int, seed: int) -> str:
    """Report: the closest rig, its six values beside the paper's, and the ordering question."""
    best, ordm = result.best, result.best_ordering
    imp = best["values"][1] / best["values"][0] - 1
    imp_o = ordm["values"][1] / ordm["values"][0] - 1
    n = len(result.samples["rms"])
    text = [
        "# Calibration of the rig defaults (SPEC §8)\n\n",
        f"{n} rigs evaluated ({n_samples} Latin-hypercube samples per loading side, seed {seed}, "
        "then Nelder-Mead refinement). EA is fitted in closed form for each rig.\n\n",
        "## Closest rig to Table 4\n\n",
        f"Residual: RMS relative error {100 * best['rms']:.1f} %, largest {100 * best['max_abs']:.1f} %.\n\n",
        _rig_lines(best["rig"]),
        "\n",
        _table(best),
        "\n",
        "Improvement of x_opt over x_init under this rig: "
        + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in zip(("WSI", "GSI", "GLI"), imp, strict=True))
        + " (paper: +45.4 %, +15.4 %, +27.1 %).\n",
        "\n## Can any rig make x_opt better than x_init on all three indices?\n\n",
    ]
    if ordm["min_improvement"] > 0:
        text.append(
            "Yes: the rig below gives improvements "
            + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in zip(("WSI", "GSI", "GLI"), imp_o, strict=True))
            + f" (its Table-4 residual: RMS {100 * ordm['rms']:.1f} %).\n\n"
        )
    else:
        text.append(
            "No rig among those evaluated does: the best smallest improvement is "
            f"{100 * ordm['min_improvement']:+.1f} % ("
            + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in zip(("WSI", "GSI", "GLI"), imp_o, strict=True))
            + ").\n\n"
        )
    text += [_rig_lines(ordm["rig"]), "\n", _table(ordm)]
    return "".join(text)


def score_markdown(score: dict) -> str:
    """The six values of one rig beside the paper's, with the residual."""
    imp = score["values"][1] / score["values"][0] - 1
    return "".join(
        [
            f"Residual against Table 4: RMS relative error {100 * score['rms']:.1f} %, "
            f"largest {100 * score['max_abs']:.1f} %.\n\n",
            _table(score),
            "\nImprovement of x_opt over x_init: "
            + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in zip(("WSI", "GSI", "GLI"), imp, strict=True))
            + " (paper: +45.4 %, +15.4 %, +27.1 %).\n",
        ]
    )
