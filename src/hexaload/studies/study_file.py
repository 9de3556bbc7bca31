"""The study file: a rig designer's requirements as TOML (``hexaload design --study FILE``).

A study file has the tables ``[study]``, ``[rig]``, ``[design_space]``, ``[objectives]``,
``[constraints]``, ``[search]`` and ``[selection]`` (only ``[design_space]`` and
``[objectives]`` are required). Every table is validated (pydantic, strict types): an unknown
key or a wrong type is refused with the file, the table, the key and the reason; nothing is
written before the whole file is valid. ``docs/design-study.md`` explains every key;
:func:`study_template` is a commented example (``hexaload study init``); the paper's own study
is the built-in study ``paper`` (``hexaload/data/paper.toml``).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from hexaload.io.config import build_model
from hexaload.model.design import BUILTIN_DESIGNS, Rig
from hexaload.model.design_space import VARIABLE_NAMES, DesignSpace
from hexaload.model.vocabulary import GENE_NAMES
from hexaload.optimisation.design_problem import Constraint, Objective
from hexaload.validation import plain

__all__ = [
    "BUILTIN_STUDIES",
    "SearchSettings",
    "SelectionSettings",
    "Study",
    "StudyInfo",
    "describe_study",
    "load_study",
    "read_study",
    "study_template",
]

#: Built-in study names (``--study paper``) and their files in the package.
BUILTIN_STUDIES: dict[str, str] = {"paper": "paper.toml"}
_TABLES = ("study", "rig", "design_space", "objectives", "constraints", "search", "selection")


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class StudyInfo(_Section):
    """``[study]``: a name for reports, the base seed, free text."""

    name: str = "design study"
    seed: int = Field(1, ge=0, le=2**31 - 1)
    description: str = ""


class SearchSettings(_Section):
    """``[search]``: how the design space is searched (the paper's method by default)."""

    model: Literal["surrogate", "full"] = "surrogate"
    samples: int = Field(1000, ge=20, le=200_000, description="LHS training designs (full model)")
    pop: int = Field(200, ge=4, le=20_000)
    gen: int = Field(100, ge=1, le=10_000)
    refine_rounds: int = Field(4, ge=0, le=50, description="surrogate refinement rounds (surrogate model only)")
    eta: str | dict[str, float] = "sensitivity"
    degree: int = Field(2, ge=1, le=3, description="MARS interaction degree")
    folds: int = Field(10, ge=2, le=50, description="cross-validation folds of the surrogates")

    @field_validator("eta")
    @classmethod
    def _check_eta(cls, value):
        if isinstance(value, str):
            if value in ("sensitivity", "unweighted") or value.startswith("sensitivity:"):
                return value
            raise ValueError(
                f"eta must be 'sensitivity', 'sensitivity:<index>', 'unweighted' or a table of per-variable values, got {value!r}"
            )
        bad = {k: v for k, v in value.items() if not (np.isfinite(v) and v >= 0)}
        if bad:
            raise ValueError(f"eta values must be finite and >= 0, got {bad}")
        return value


class SelectionSettings(_Section):
    """``[selection]``: which verified design is taken, and what it is compared with."""

    rule: str = "compromise"
    reference: str | dict[str, float] | None = None

    @field_validator("rule")
    @classmethod
    def _check_rule(cls, value: str) -> str:
        if value == "compromise" or (value.count(":") == 1 and value.split(":")[0] in ("max", "min")):
            return value
        raise ValueError(f"rule must be 'compromise', 'max:<index>' or 'min:<index>', got {value!r}")


@dataclass(frozen=True)
class Study:
    """A validated study file.

    Attributes
    ----------
    info : StudyInfo
    space : DesignSpace
        Free and fixed variables; ``space.rig`` is the study's rig.
    objectives : tuple of Objective
    constraints : tuple of Constraint
    search : SearchSettings
    selection : SelectionSettings
    source : str
        The file (or ``builtin:paper``).
    document : dict
        The TOML as read (recorded in run folders).
    """

    info: StudyInfo
    space: DesignSpace
    objectives: tuple[Objective, ...]
    constraints: tuple[Constraint, ...]
    search: SearchSettings
    selection: SelectionSettings
    source: str = ""
    document: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def rig(self) -> Rig:
        """The study's rig (fixed rig parameters of the design space folded in)."""
        return self.space.rig

    @property
    def is_paper(self) -> bool:
        """The paper's problem: its design space and rig defaults, WSI/GSI/GLI maximised, WSI >= 25."""
        return (
            self.space.is_paper
            and self.rig == Rig()
            and [(o.index, o.sense) for o in self.objectives] == [(n, "max") for n in ("wsi_deg", "gsi_kn_per_um", "gli")]
            and [(c.index, c.min, c.max) for c in self.constraints] == [("wsi_deg", 25.0, None)]
        )

    def eta(self, sensitivity: dict[str, np.ndarray] | None = None) -> np.ndarray:
        """Per-free-variable η of SBX and PM (shape (n_free,)).

        ``sensitivity`` maps index names to the MARS gcv importance over the free variables; it
        is needed by ``eta = "sensitivity"`` (the first objective) and ``"sensitivity:<index>"``.
        """
        from hexaload.surrogate.eta import eta_from_sensitivity

        spec = self.search.eta
        n = self.space.n_free
        if spec == "unweighted":
            return np.full(n, 20.0)
        if isinstance(spec, dict):
            return np.array([spec[v] for v in self.space.free], dtype=float)
        index = self.objectives[0].index if spec == "sensitivity" else spec.split(":", 1)[1]
        if sensitivity is None or index not in sensitivity:
            raise ValueError(f"eta = {spec!r} needs the MARS sensitivities of {index}")
        return eta_from_sensitivity(np.maximum(np.asarray(sensitivity[index], dtype=float), 0.0))

    def eta_index(self) -> str | None:
        """The index whose sensitivities weight η (None for fixed values)."""
        spec = self.search.eta
        if spec == "unweighted" or isinstance(spec, dict):
            return None
        return self.objectives[0].index if spec == "sensitivity" else spec.split(":", 1)[1]

    def surrogate_outputs(self) -> tuple[str, ...]:
        """Indices the surrogates model: the objectives, then the constrained indices, each once."""
        return tuple(dict.fromkeys([*(o.index for o in self.objectives), *(c.index for c in self.constraints)]))

    def reference_design(self) -> tuple[str, np.ndarray] | None:
        """The reference of ``[selection]``: its label and free-variable vector, or None.

        A name (``baseline``, ``paper-optimum``) takes those genes and the study's rig values of
        promoted rig parameters; a table gives the genes (all five) and optionally promoted rig
        parameters.
        """
        ref = self.selection.reference
        if ref is None:
            return None
        if isinstance(ref, str):
            genes = dict(zip(GENE_NAMES, BUILTIN_DESIGNS[ref], strict=True))
            label = ref
        else:
            genes = {g: float(ref[g]) for g in GENE_NAMES}
            label = "reference"
        values = []
        for name in self.space.free:
            if name in GENE_NAMES:
                values.append(genes[name])
            elif isinstance(ref, dict) and name in ref:
                values.append(float(ref[name]))
            else:
                values.append(self.rig.numeric_values()[name])
        return label, np.array(values, dtype=float)

    def settings_record(self) -> dict[str, Any]:
        """What the run folder records (and a resume must match): the resolved problem and search."""
        return {
            "study": self.info.model_dump(),
            "space": self.space.to_dict(),
            "objectives": {o.index: o.sense for o in self.objectives},
            "constraints": {c.index: c.to_dict() for c in self.constraints},
            "search": self.search.model_dump(),
            "selection": self.selection.model_dump(),
        }


def _read_document(path: str | Path) -> tuple[dict[str, Any], str]:
    text_source = str(path)
    if isinstance(path, str) and path in BUILTIN_STUDIES:
        text = resources.files("hexaload").joinpath("data", BUILTIN_STUDIES[path]).read_text(encoding="utf-8")
        text_source = f"builtin:{path}"
    else:
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8-sig")
        except UnicodeDecodeError:
            raise ValueError(f"{p}: not a UTF-8 text file") from None
        except OSError as exc:
            raise ValueError(f"cannot read study file {p}: {exc.strerror}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{text_source}: malformed TOML: {exc}") from None
    return doc, text_source


def read_study(document: dict[str, Any], *, source: str = "study") -> Study:
    """Validate a study document (the parsed TOML); ValueError naming the table and key."""
    unknown = [t for t in document if t not in _TABLES]
    if unknown:
        raise ValueError(f"{source}: unknown table(s) {', '.join(unknown)}; allowed: {', '.join(_TABLES)}")
    for t in _TABLES:
        if t in document and not isinstance(document[t], dict):
            raise ValueError(f"{source}: '{t}' must be a table, got {type(document[t]).__name__}")
    for t in ("design_space", "objectives"):
        if t not in document:
            raise ValueError(f"{source}: the [{t}] table is required")
    info = build_model(StudyInfo, dict(document.get("study", {})), f"{source} [study]")
    rig = Rig.from_mapping(document.get("rig", {}), source=f"{source} [rig]")
    promoted_and_set = sorted(set(document.get("rig", {})) & set(document["design_space"]))
    if promoted_and_set:
        raise ValueError(
            f"{source}: {', '.join(promoted_and_set)} appear(s) in both [rig] and [design_space]; give each in one place"
        )
    if "min_inverse_condition" in document["design_space"] and isinstance(document["design_space"]["min_inverse_condition"], list):
        raise ValueError(
            f"{source} [design_space]: min_inverse_condition cannot be a free variable (it is also the name of an index); "
            "give it a value in [rig]"
        )
    space = DesignSpace.from_mapping(document["design_space"], rig, source=f"{source} [design_space]")
    objectives = []
    for name, sense in document["objectives"].items():
        try:
            objectives.append(Objective(name, sense))
        except ValueError as exc:
            raise ValueError(f"{source} [objectives] {name}: {exc}") from None
    if not objectives:
        raise ValueError(f"{source} [objectives]: give at least one objective (index = \"max\" or \"min\")")
    constraints = []
    for name, bounds in document.get("constraints", {}).items():
        if not isinstance(bounds, dict):
            raise ValueError(f"{source} [constraints] {name}: must be a table {{ min = ..., max = ... }}, got {bounds!r}")
        extra = sorted(set(bounds) - {"min", "max"})
        if extra:
            raise ValueError(f"{source} [constraints] {name}: unknown key(s) {', '.join(extra)}; allowed: min, max")
        try:
            constraints.append(Constraint(name, bounds.get("min"), bounds.get("max")))
        except ValueError as exc:
            raise ValueError(f"{source} [constraints] {name}: {exc}") from None
    search = build_model(SearchSettings, dict(document.get("search", {})), f"{source} [search]")
    if isinstance(search.eta, dict):
        keys = set(search.eta)
        if keys != set(space.free):
            raise ValueError(
                f"{source} [search] eta: give one value per free variable ({', '.join(space.free)}), got {', '.join(sorted(keys))}"
            )
    elif search.eta.startswith("sensitivity:"):
        index = search.eta.split(":", 1)[1]
        modelled = {o.index for o in objectives} | {c.index for c in constraints}
        if index not in modelled:
            raise ValueError(f"{source} [search] eta: {index} is not an objective or constrained index of the study")
    selection = build_model(SelectionSettings, dict(document.get("selection", {})), f"{source} [selection]")
    if selection.rule != "compromise":
        index = selection.rule.split(":", 1)[1]
        from hexaload.model.registry import INDICES

        if index not in INDICES:
            raise ValueError(f"{source} [selection] rule: unknown index {index!r}; indices: {', '.join(INDICES)}")
    ref = selection.reference
    if isinstance(ref, str) and ref not in BUILTIN_DESIGNS:
        raise ValueError(f"{source} [selection] reference: a built-in design ({', '.join(BUILTIN_DESIGNS)}) or a table, got {ref!r}")
    if isinstance(ref, dict):
        missing = [g for g in GENE_NAMES if g not in ref]
        unknown_ref = [k for k in ref if k not in VARIABLE_NAMES]
        if missing or unknown_ref:
            raise ValueError(
                f"{source} [selection] reference: needs the five genes"
                + (f"; missing {', '.join(missing)}" if missing else "")
                + (f"; unknown {', '.join(unknown_ref)}" if unknown_ref else "")
            )
    return Study(info, space, tuple(objectives), tuple(constraints), search, selection, source, document)


def load_study(path: str | Path) -> Study:
    """Read and validate a study file, or the built-in study ``"paper"``."""
    doc, source = _read_document(path)
    return read_study(doc, source=source)


def describe_study(study: Study) -> str:
    """The resolved problem as text (``hexaload study check``)."""
    lines = [f"study: {study.info.name} (seed {study.info.seed}; {study.source})"]
    lines.append("free variables:")
    for n, lo, hi in zip(study.space.free, study.space.lower, study.space.upper, strict=True):
        lines.append(f"  {n} in [{plain(lo)}, {plain(hi)}]")
    if study.space.genes:
        lines.append("fixed genes: " + ", ".join(f"{k} = {plain(v)}" for k, v in study.space.genes.items()))
    changed = {k: v for k, v in study.rig.model_dump().items() if v != getattr(Rig(), k)}
    lines.append("rig: " + (", ".join(f"{k} = {v}" for k, v in changed.items()) if changed else "the default rig"))
    lines.append("objectives: " + ", ".join(f"{o.sense} {o.index}" for o in study.objectives))
    if study.constraints:
        parts = []
        for c in study.constraints:
            if c.min is not None:
                parts.append(f"{c.index} >= {plain(c.min)}")
            if c.max is not None:
                parts.append(f"{c.index} <= {plain(c.max)}")
        lines.append("constraints: " + ", ".join(parts))
    else:
        lines.append("constraints: none")
    s = study.search
    lines.append(
        f"search: {s.model} model, {s.samples} samples, NSGA-II {s.pop} x {s.gen}, "
        f"{s.refine_rounds if s.model == 'surrogate' else 0} refinement round(s), eta {s.eta if isinstance(s.eta, str) else 'table'}"
    )
    ref = study.selection.reference
    lines.append(f"selection: {study.selection.rule}" + (f", reference {ref if isinstance(ref, str) else 'table'}" if ref else ""))
    return "\n".join(lines) + "\n"


def study_template() -> str:
    """A commented study file (what ``hexaload study init`` writes); it validates as it is."""
    return resources.files("hexaload").joinpath("data", "study_template.toml").read_text(encoding="utf-8")
