"""Argument validation with one wording, for every public function of hexaload.

Every check raises :class:`ParameterError` (a ``ValueError``) whose message reads::

    <parameter> must be <what is allowed>, got <value>

with the value as a plain number (``900.0``, never ``np.float64(900.0)``), for example
``pop_size must be an integer >= 2, got 1`` or ``model must be one of surrogate, full, got
'fast'``. Messages name Python parameters; the command line maps them to its flags
(:mod:`hexaload.cli.common`). The checks return the normalised value (a Python ``int``,
``float``, ``bool`` or tuple), in the spirit of scikit-learn's ``Interval``/``StrOptions``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from numbers import Integral, Real
from typing import Any

__all__ = [
    "Interval",
    "ParameterError",
    "check_bool",
    "check_int",
    "check_option",
    "check_real",
    "check_seed",
    "check_size",
    "check_subset",
    "check_type",
    "format_bytes",
    "population_bytes",
    "plain",
]


class ParameterError(ValueError):
    """A bad argument: ``parameter`` names it (the Python name), the message says why.

    Attributes
    ----------
    parameter : str
    """

    def __init__(self, parameter: str, message: str) -> None:
        super().__init__(message)
        self.parameter = parameter


def plain(value: Any) -> str:
    """A value as it should appear in a message: numbers plain, strings quoted."""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, Integral):
        return str(int(value))
    if isinstance(value, Real):
        x = float(value)
        return "nan" if math.isnan(x) else repr(x)
    if hasattr(value, "item") and getattr(value, "ndim", None) == 0:  # a numpy scalar of another kind
        return plain(value.item())
    return repr(value)


def _bound(x: float) -> str:
    return plain(int(x)) if float(x).is_integer() and abs(x) < 1e15 else plain(x)


@dataclass(frozen=True)
class Interval:
    """A range of integers or real numbers; either end may be open or absent.

    Parameters
    ----------
    kind : {"integer", "number"}
    low, high : float or None
        None: no bound on that side.
    closed : {"both", "left", "right", "neither"}
        Which given ends belong to the range.
    unit : str
        Appended to the description (``"deg"``, ``"mm"``).
    """

    kind: str
    low: float | None = None
    high: float | None = None
    closed: str = "both"
    unit: str = ""

    def __post_init__(self) -> None:
        if self.kind not in ("integer", "number"):
            raise ValueError(f"kind must be 'integer' or 'number', got {self.kind!r}")
        if self.closed not in ("both", "left", "right", "neither"):
            raise ValueError(f"closed must be 'both', 'left', 'right' or 'neither', got {self.closed!r}")

    @property
    def _low_closed(self) -> bool:
        return self.closed in ("both", "left")

    @property
    def _high_closed(self) -> bool:
        return self.closed in ("both", "right")

    def describe(self) -> str:
        """``an integer >= 2``, ``a number in [0, 90] deg``, ``a finite number > 0``."""
        what = "an integer" if self.kind == "integer" else "a number"
        if self.kind == "number" and (self.low is None or self.high is None):
            what = "a finite number"
        if self.low is not None and self.high is not None:
            lo = "[" if self._low_closed else "("
            hi = "]" if self._high_closed else ")"
            text = f"{what} in {lo}{_bound(self.low)}, {_bound(self.high)}{hi}"
        elif self.low is not None:
            text = f"{what} {'>=' if self._low_closed else '>'} {_bound(self.low)}"
        elif self.high is not None:
            text = f"{what} {'<=' if self._high_closed else '<'} {_bound(self.high)}"
        else:
            text = what
        return f"{text} {self.unit}" if self.unit else text

    def contains(self, x: float) -> bool:
        """Whether the number ``x`` lies in the range (NaN never does)."""
        if math.isnan(x):
            return False
        if self.low is not None and (x < self.low or (x == self.low and not self._low_closed)):
            return False
        if self.high is not None and (x > self.high or (x == self.high and not self._high_closed)):
            return False
        return True

    def check(self, value: Any, name: str) -> int | float:
        """The value as ``int`` (integers) or finite ``float`` if it lies in the range."""
        if self.kind == "integer":
            ok = isinstance(value, Integral) and not isinstance(value, bool)
            x = int(value) if ok else None
        else:
            ok = isinstance(value, Real) and not isinstance(value, bool)
            x = float(value) if ok else None
            ok = ok and math.isfinite(x)
        if not ok or not self.contains(x):
            raise ParameterError(name, f"{name} must be {self.describe()}, got {plain(value)}")
        return x


def check_int(value: Any, name: str, low: int | None = None, high: int | None = None) -> int:
    """An integer (not a bool) in ``[low, high]``; returns it as ``int``."""
    return int(Interval("integer", low, high).check(value, name))


def check_real(
    value: Any,
    name: str,
    low: float | None = None,
    high: float | None = None,
    *,
    closed: str = "both",
    unit: str = "",
) -> float:
    """A finite real number (not a bool) in the range; returns it as ``float``."""
    return float(Interval("number", low, high, closed, unit).check(value, name))


def check_seed(value: Any, name: str = "seed") -> int:
    """A seed: an integer >= 0 (0 is a seed like any other)."""
    return check_int(value, name, 0)


def check_bool(value: Any, name: str) -> bool:
    """A bool (numpy bools accepted)."""
    if isinstance(value, bool) or type(value).__name__ == "bool_":
        return bool(value)
    raise ParameterError(name, f"{name} must be True or False, got {plain(value)}")


def _options_text(options: Iterable[Any]) -> str:
    return ", ".join(str(o) for o in options)


def check_option(value: Any, name: str, options: Sequence[Any]) -> Any:
    """One of ``options``."""
    if value in tuple(options):
        return value
    raise ParameterError(name, f"{name} must be one of {_options_text(options)}, got {plain(value)}")


def check_subset(values: Iterable[Any], name: str, options: Sequence[Any] | None = None) -> tuple:
    """A non-empty sequence of distinct values (each among ``options`` if given), as a tuple.

    A single string is refused (it would be read as its characters).
    """
    if isinstance(values, str):
        raise ParameterError(name, f"{name} must be a sequence of values, got the string {values!r}")
    vals = tuple(values)
    if not vals:
        raise ParameterError(name, f"{name} must hold at least one value, got none")
    if options is not None:
        bad = [v for v in vals if v not in tuple(options)]
        if bad:
            raise ParameterError(
                name, f"{name} must be among {_options_text(options)}, got {', '.join(plain(b) for b in bad)}"
            )
    repeated = sorted({plain(v) for v in vals if vals.count(v) > 1})
    if repeated:
        raise ParameterError(name, f"{name} must be distinct, got {', '.join(repeated)} more than once")
    return vals


def check_type(value: Any, name: str, cls: type | tuple[type, ...], what: str) -> Any:
    """An instance of ``cls`` (``what`` describes it: ``"a pymoo Problem"``)."""
    if not isinstance(value, cls):
        raise ParameterError(name, f"{name} must be {what}, got {type(value).__name__}")
    return value


#: Documented upper limits of the size arguments (README, "Limits"); checked before allocating.
MAX_DESIGNS = 1_000_000  # designs of a sampling run (``hexaload sample --n``)
MAX_CHUNK = 100_000  # designs per chunk of a sampling run
MAX_POPULATION = 10_000  # population of every optimiser (--pop)
MAX_GENERATIONS = 100_000  # generations (--gen)
MAX_SEEDS = 1_000  # seeds of a comparison study (--seeds)
MAX_ROUNDS = 100  # refinement rounds
MAX_SOBOL_N = 2**18  # Sobol' base samples (--sobol-n)
MAX_MONTE_CARLO = 100_000  # perturbed rigs (tolerance --n), calibration samples
MAX_POSES = 1_000_000  # grid points of a workspace map
MAX_CONDITIONS = 100_000  # conditions of a test plan
MAX_TIMESERIES = 20_000_000  # samples of a simulated time series

def population_bytes(pop_size: float) -> float:
    """Estimated bytes of one generation of a population of ``pop_size`` (survival dominates)."""
    return (2 * pop_size) ** 2 + 2 * pop_size * 200


def format_bytes(n: float) -> str:
    """``1536`` -> ``"1.5 KiB"``; binary units, three significant digits."""
    n = float(n)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024 or unit == "TiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} TiB"  # pragma: no cover


def check_size(
    value: Any,
    name: str,
    maximum: int,
    bytes_per_item: float,
    *,
    minimum: int = 1,
    count: float | None = None,
    items: str = "items",
    memory: Any = None,
) -> int:
    """A size argument (an integer in ``[minimum, maximum]``) checked before anything is allocated.

    Parameters
    ----------
    value : int
        The argument (a count), or, with ``count``, the argument the count derives from (a step).
    name : str
        The parameter's name.
    maximum : int
        The documented upper limit of the count.
    bytes_per_item : float
        Memory one item takes, for the estimate in the message.
    minimum : int
    count : float, optional
        The number of items ``value`` gives (e.g. grid points of a step); default ``value``
        itself, which must then be an integer.
    items : str
        What is counted (``"designs"``, ``"poses"``).
    memory : callable, optional
        ``memory(count)`` -> estimated bytes, when they do not grow linearly
        (default ``count * bytes_per_item``).

    Returns
    -------
    int
        The count.

    Raises
    ------
    ParameterError
        ``n must be an integer in [1, 1000000] (at most 1000000 designs, about 38.1 MiB),
        got 1000000000 (about 37.3 GiB)``.
    """
    if count is None:
        n = check_int(value, name, minimum)
    else:
        n = count
    estimate = memory if memory is not None else (lambda k: k * bytes_per_item)
    if not (isinstance(n, Real) and math.isfinite(float(n))) or n > maximum:
        limit = f"at most {maximum} {items}, about {format_bytes(estimate(maximum))}"
        if count is None:
            text = f"{name} must be an integer in [{minimum}, {maximum}] ({limit})"
        else:
            text = f"{name} must give at most {maximum} {items} ({format_bytes(estimate(maximum))})"
        need = estimate(float(n)) if isinstance(n, Real) and math.isfinite(float(n)) else math.inf
        got = f"got {plain(value)}"
        if count is not None:
            got += f", which gives {_count_text(n)} {items}"
        raise ParameterError(name, f"{text}, {got} (about {format_bytes(need)})")
    return int(n)


def _count_text(n: float) -> str:
    return str(int(n)) if float(n).is_integer() and abs(n) < 1e18 else f"{float(n):.3g}"
