"""The design space of a design study: which genes and rig parameters vary, and within what.

A design study varies some of the five genes (SPEC §1) and possibly some numeric rig
parameters "promoted to genes" (SPEC §5a: ``base_radius``, ``dead_length``, …), each over a
``[low, high]`` range; the others are fixed, at a value of the design space or of the rig.
The optimiser sees only the free variables, in a fixed order (the genes in the order of
:data:`~hexaload.model.vocabulary.GENE_NAMES`, then the rig parameters in the order of
:data:`~hexaload.model.vocabulary.RIG_PARAMETER_NAMES`); :meth:`DesignSpace.model_inputs`
turns a batch of free-variable vectors into what the model evaluates: the gene array and the
per-design rig arrays.

The paper's study is :meth:`DesignSpace.paper`: the five genes free over the paper's bounds
(:data:`~hexaload.model.design.GENE_BOUNDS`), the default rig.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hexaload.model.design import GENE_BOUNDS, Rig, check_design_array
from hexaload.model.vocabulary import GENE_NAMES, GENE_UNITS, RIG_PARAMETER_NAMES, RIG_PARAMETER_UNITS
from hexaload.validation import plain

__all__ = ["DesignSpace", "VARIABLE_NAMES", "variable_unit"]

#: Every name a design space may hold: the genes, then the numeric rig parameters.
VARIABLE_NAMES: tuple[str, ...] = (*GENE_NAMES, *RIG_PARAMETER_NAMES)


def variable_unit(name: str) -> str:
    """Unit of a gene or rig parameter (``""``: dimensionless)."""
    if name in GENE_NAMES:
        return GENE_UNITS[GENE_NAMES.index(name)]
    return RIG_PARAMETER_UNITS[name]


def _bound(x: float, name: str) -> str:
    u = variable_unit(name)
    return f"{plain(x)} {u}".rstrip()


@dataclass(frozen=True)
class DesignSpace:
    """Free and fixed genes and rig parameters of a design study.

    Build it with :meth:`from_mapping` (checks every value) or :meth:`paper`.

    Attributes
    ----------
    free : tuple of str
        Names of the free variables, in optimiser order (genes first, then rig parameters).
    lower, upper : numpy.ndarray, shape (n_free,)
        Their bounds, SPEC units.
    genes : dict of str to float
        Every fixed gene and its value.
    rig : Rig
        The rig: every rig parameter not free takes its value here (fixed rig parameters of the
        design space are folded into it).
    """

    free: tuple[str, ...]
    lower: np.ndarray = field(repr=False)
    upper: np.ndarray = field(repr=False)
    genes: dict[str, float]
    rig: Rig

    # -- construction ---------------------------------------------------------------------------
    @classmethod
    def paper(cls, rig: Rig | None = None) -> DesignSpace:
        """The paper's design space: the five genes over the paper's bounds, ``rig`` (default rig)."""
        return cls(GENE_NAMES, np.array(GENE_BOUNDS[:, 0]), np.array(GENE_BOUNDS[:, 1]), {}, Rig() if rig is None else rig)

    @classmethod
    def from_mapping(cls, space: Mapping[str, Any], rig: Rig | None = None, *, source: str = "design_space") -> DesignSpace:
        """A design space from ``{name: [low, high] or value}``.

        Parameters
        ----------
        space : mapping
            Every gene of :data:`GENE_NAMES` must appear; a numeric rig parameter may. A
            two-number list makes the variable free over that closed range (``low < high``); a
            number fixes it.
        rig : Rig, optional
            The rig (default rig); a rig parameter of ``space`` replaces its value.
        source : str
            Where the mapping came from, for messages (``"study.toml [design_space]"``).

        Raises
        ------
        ValueError
            An unknown name, a missing gene, a malformed range, or a value that is not physically
            valid (each message names the variable, the allowed range and the value).
        """
        rig = Rig() if rig is None else rig
        unknown = [k for k in space if k not in VARIABLE_NAMES]
        if unknown:
            raise ValueError(
                f"{source}: unknown variable(s) {', '.join(unknown)}; genes: {', '.join(GENE_NAMES)}; "
                f"rig parameters: {', '.join(RIG_PARAMETER_NAMES)}"
            )
        missing = [g for g in GENE_NAMES if g not in space]
        if missing:
            raise ValueError(f"{source}: every gene needs a range or a value; missing {', '.join(missing)}")
        free, lower, upper, fixed_genes, fixed_rig = [], [], [], {}, {}
        for name in VARIABLE_NAMES:
            if name not in space:
                continue
            value = space[name]
            if isinstance(value, list | tuple):
                if len(value) != 2 or not all(_is_number(v) for v in value):
                    raise ValueError(f"{source}: {name} must be a number or a [low, high] pair of numbers, got {value!r}")
                low, high = float(value[0]), float(value[1])
                if not low < high:
                    raise ValueError(
                        f"{source}: {name} range must have low < high, got [{_bound(low, name)}, {_bound(high, name)}]"
                    )
                free.append(name)
                lower.append(low)
                upper.append(high)
            elif _is_number(value):
                if name in GENE_NAMES:
                    fixed_genes[name] = float(value)
                else:
                    fixed_rig[name] = float(value)
            else:
                raise ValueError(f"{source}: {name} must be a number or a [low, high] pair of numbers, got {value!r}")
        if fixed_rig:
            rig = rig.with_values(fixed_rig, source=source)
        out = cls(tuple(free), np.array(lower, dtype=float), np.array(upper, dtype=float), fixed_genes, rig)
        out._check_corners(source)
        return out

    def _check_corners(self, source: str) -> None:
        """Every bound and fixed value is physically valid (validity is per variable, so the
        lower and the upper corner of the box decide)."""
        for corner in (self.lower, self.upper):
            X, rig_arrays = self.model_inputs(corner[None, :])
            try:
                check_design_array(X)
                for name, arr in rig_arrays.items():
                    self.rig.with_values({name: float(arr[0])}, source=source)
            except ValueError as exc:
                raise ValueError(f"{source}: {exc}") from None

    # -- use ----------------------------------------------------------------------------------
    @property
    def n_free(self) -> int:
        """Number of free variables."""
        return len(self.free)

    @property
    def free_genes(self) -> tuple[str, ...]:
        """The free variables that are genes."""
        return tuple(n for n in self.free if n in GENE_NAMES)

    @property
    def free_rig_parameters(self) -> tuple[str, ...]:
        """The free variables that are rig parameters (promoted to genes)."""
        return tuple(n for n in self.free if n in RIG_PARAMETER_NAMES)

    @property
    def is_paper(self) -> bool:
        """The paper's design space: the five genes free over the paper's bounds, no rig parameter."""
        return (
            self.free == GENE_NAMES
            and np.array_equal(self.lower, GENE_BOUNDS[:, 0])
            and np.array_equal(self.upper, GENE_BOUNDS[:, 1])
        )

    def model_inputs(self, X) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The genes and per-design rig arrays of free-variable vectors.

        Parameters
        ----------
        X : array_like, shape (n, n_free)

        Returns
        -------
        designs : numpy.ndarray, shape (n, 5)
            Genes in the order of :data:`GENE_NAMES` (fixed ones repeated).
        rig_arrays : dict of str to numpy.ndarray, shape (n,)
            The free rig parameters of each design (for ``mechanism(..., rig_arrays=)``).
        """
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n_free:
            raise ValueError(f"X must have shape (n, {self.n_free}) ({', '.join(self.free)}), got {X.shape}")
        n = X.shape[0]
        designs = np.empty((n, len(GENE_NAMES)))
        for j, g in enumerate(GENE_NAMES):
            designs[:, j] = X[:, self.free.index(g)] if g in self.free else self.genes[g]
        rig_arrays = {p: X[:, self.free.index(p)].copy() for p in self.free_rig_parameters}
        return designs, rig_arrays

    def full_rig(self, x) -> Rig:
        """The complete rig of one free-variable vector (promoted rig parameters included)."""
        x = np.asarray(x, dtype=float).reshape(-1)
        _, rig_arrays = self.model_inputs(x[None, :])
        if not rig_arrays:
            return self.rig
        return self.rig.with_values({k: float(v[0]) for k, v in rig_arrays.items()})

    def genes_of(self, x) -> dict[str, float]:
        """The five genes of one free-variable vector, by name."""
        designs, _ = self.model_inputs(np.asarray(x, dtype=float).reshape(1, -1))
        return dict(zip(GENE_NAMES, designs[0].tolist(), strict=True))

    def lhs(self, n: int, seed: int) -> np.ndarray:
        """``n`` free-variable vectors of a Latin hypercube over the box, shape ``(n, n_free)``.

        ``scipy.stats.qmc.LatinHypercube(d=n_free, seed=seed)`` scaled to the bounds; for the
        paper's space exactly :func:`hexaload.surrogate.sampling.lhs_designs`.
        """
        from scipy.stats import qmc

        unit = qmc.LatinHypercube(d=self.n_free, seed=seed).random(n)
        X = qmc.scale(unit, self.lower, self.upper)
        return np.clip(X, self.lower, self.upper)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: free variables with bounds, fixed genes, the rig."""
        return {
            "free": {n: [float(lo), float(hi)] for n, lo, hi in zip(self.free, self.lower, self.upper, strict=True)},
            "fixed_genes": dict(self.genes),
            "rig": self.rig.model_dump(mode="json"),
        }


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and np.isfinite(float(value))
