"""Finished steps of a study: one record per step, with the settings it was made with.

A study made of independent steps (the runs of an optimiser comparison, the rounds of a
refinement, the stages of ``reproduce``) records each finished step; run again, it reuses the
finished steps whose settings match and refuses those whose settings differ, naming the
differences (:func:`hexaload.runs.settings.check_same_settings`). A step without a record is
(re)done.

A record is ``{"format", "config", "finished", ...}``: its kind, the settings, the time, and the
step's result fields beside them. Two containers:

* :func:`write_step` / :func:`read_step`: one JSON file per step (``runs/<method>/seed_0/done.json``);
* :class:`StepLog`: many named steps in one JSON file with one common config (``stages.json``).

:func:`run_stages` is the stage runner of every study made of named stages (``reproduce``,
``design``): it runs the stages in order, skips the finished ones (their results are handed to
the later stages), times each, records it as done in the :class:`StepLog`, reports progress, and
takes ``only`` and ``redo``. A new study lists its stages and calls it.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

from hexaload.io.atomic import atomic_write_text
from hexaload.io.jsonio import dumps
from hexaload.runs.metadata import now
from hexaload.runs.settings import check_same_settings, normalise

__all__ = ["StepLog", "check_stage_names", "read_step", "run_stages", "write_step"]

_META = ("format", "config", "finished")


def _load(path: Path, what: str) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: malformed JSON ({exc}); delete it to redo the {what}") from None
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the {what} record: {exc.strerror}") from None


def write_step(path: str | Path, config: Mapping[str, Any], result: Mapping[str, Any], *, kind: str) -> Path:
    """Record a finished step (atomically): its settings ``config`` and its ``result``.

    Parameters
    ----------
    path : path
        The record file.
    config : mapping
        The settings the step was made with (JSON-able).
    result : mapping
        What later runs reuse instead of redoing the step (JSON-able); its keys are stored
        beside ``format``, ``config`` and ``finished`` and may not take those names.
    kind : str
        Format tag of the record (``"hexaload.optimizer-study-run"`` ...).
    """
    clash = sorted(set(result) & set(_META))
    if clash:
        raise ValueError(f"result keys {clash} are reserved in a step record")
    doc = {"format": kind, "config": normalise(config), **result, "finished": now()}
    return atomic_write_text(Path(path), dumps(doc, indent=2) + "\n")


def read_step(
    path: str | Path,
    config: Mapping[str, Any],
    *,
    kind: str,
    what: str = "step",
    hint: str = "use another output folder or delete that record",
    untagged: bool = False,
) -> dict[str, Any] | None:
    """The result of a finished step, or None when ``path`` does not exist.

    Parameters
    ----------
    path : path
    config : mapping
        The current settings; they must equal the recorded ones.
    kind : str
        The expected format tag.
    what : str
        What a step is, for messages (``"run"``, ``"round"``).
    hint : str
        What to do when the settings differ.
    untagged : bool
        Also accept a record without a format tag (written by hexaload 0.1 for some steps).

    Raises
    ------
    ValueError
        A malformed record, one of another kind, or one made with other settings.
    """
    path = Path(path)
    if not path.exists():
        return None
    doc = _load(path, what)
    if not isinstance(doc, dict) or "config" not in doc or not (doc.get("format") == kind or (untagged and "format" not in doc)):
        raise ValueError(f"{path}: not a hexaload {what} record of kind {kind!r}")
    check_same_settings(
        doc["config"], config, what=f"{path.parent} holds a finished {what} made with other settings", hint=hint
    )
    return {k: v for k, v in doc.items() if k not in _META}


class StepLog:
    """Named steps in one JSON file, all made with one common config (``reproduce``'s ``stages.json``).

    The file holds ``{"config": ..., "<steps_key>": {name: {"done": true, "seconds": s,
    "result": ...}}}``.

    Parameters
    ----------
    path : path
    steps_key : str
        Key of the step mapping (``"stages"``).
    """

    def __init__(self, path: str | Path, *, steps_key: str = "steps") -> None:
        self.path = Path(path)
        self.steps_key = steps_key
        self.doc: dict[str, Any] = {steps_key: {}}
        if self.path.exists():
            doc = _load(self.path, "study")
            if not isinstance(doc, dict) or not isinstance(doc.get(steps_key, {}), dict):
                raise ValueError(f"{self.path}: not a hexaload step log (no '{steps_key}' table)")
            doc.setdefault(steps_key, {})
            self.doc = doc

    @property
    def config(self) -> Any:
        """The recorded config (None for a new log)."""
        return self.doc.get("config")

    def check_config(self, config: Any, *, what: str, hint: str = "") -> None:
        """Refuse a config that differs from the recorded one (no-op for a new log)."""
        if self.config is not None:
            check_same_settings(self.config, config, what=what, hint=hint)

    def set_config(self, config: Any) -> None:
        """Record ``config`` (written with the next :meth:`mark_done`, or :meth:`save`)."""
        self.doc["config"] = normalise(config)

    def entry(self, name: str) -> dict[str, Any]:
        """The record of step ``name`` (``{}`` when never run)."""
        return self.doc[self.steps_key].get(name, {})

    def done(self, name: str) -> bool:
        """Whether step ``name`` finished."""
        return bool(self.entry(name).get("done"))

    def result(self, name: str) -> Any:
        """The recorded result of step ``name`` (None when not done)."""
        return self.entry(name).get("result")

    def mark_done(self, name: str, result: Any, *, seconds: float) -> None:
        """Record step ``name`` as finished and write the log (atomically)."""
        self.doc[self.steps_key][name] = {"done": True, "seconds": round(seconds, 2), "result": result}
        self.save()

    def save(self) -> None:
        """Write the log (atomically)."""
        atomic_write_text(self.path, dumps(self.doc, indent=2) + "\n")


def check_stage_names(only: Collection[str] | None, names: Sequence[str]) -> None:
    """Refuse names in ``only`` that are not stages (``names``); no-op for None or empty."""
    unknown = [n for n in only or () if n not in names]
    if unknown:
        raise ValueError(f"unknown stage(s) {', '.join(unknown)}; stages: {', '.join(names)}")


def run_stages(
    log: StepLog,
    stages: Sequence[tuple[str, Callable[[], Any]]],
    *,
    results: dict[str, Any] | None = None,
    only: Collection[str] | None = None,
    redo: bool = False,
    on_stage: Callable[[str, str], None] | None = None,
) -> dict[str, Any]:
    """Run a study's stages in order, each once: skip the finished ones, record the others.

    For every stage, in order: a finished one (``log.done``) puts its recorded result into
    ``results``; it is skipped unless ``redo``, and a stage not in ``only`` is skipped as well.
    A stage that runs is timed (wall clock), its result put into ``results`` (later stages read
    it there), and recorded with its duration by :meth:`StepLog.mark_done` before the next
    one starts: an interrupted study loses at most the stage it was in.

    Parameters
    ----------
    log : StepLog
        The study's step log, its config already checked and set.
    stages : sequence of (str, callable)
        Stage name and a function of no arguments returning the stage's result (JSON-able);
        it reads the earlier stages' results from ``results`` (through a shared context).
    results : dict, optional
        Filled with the results by stage name (a new dict when None).
    only : collection of str, optional
        Run just these stages (the others are still read from the log when finished).
    redo : bool
        Run the selected stages again even when finished.
    on_stage : callable, optional
        ``on_stage(name, "start" | "done" | "skip")``.

    Returns
    -------
    dict
        ``results``.

    Raises
    ------
    ValueError
        A name of ``only`` that is not a stage.
    """
    check_stage_names(only, [name for name, _ in stages])
    results = {} if results is None else results
    for name, fn in stages:
        if log.done(name):
            results[name] = log.result(name)
        if (only and name not in only) or (log.done(name) and not redo):
            if on_stage is not None:
                on_stage(name, "skip")
            continue
        if on_stage is not None:
            on_stage(name, "start")
        t0 = time.perf_counter()
        result = fn()
        seconds = time.perf_counter() - t0
        results[name] = result
        log.mark_done(name, result, seconds=seconds)
        if on_stage is not None:
            on_stage(name, "done")
    return results
