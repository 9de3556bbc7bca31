"""Guard of an output: one writer at a time, never an input, checked before any work.

Every command that writes a file or a folder opens it with :func:`output_guard` first::

    with output_guard(out, kind="select", inputs={"run": run_dir}):
        ...  # compute, then write into out

Before the block runs (and before an ``overwrite``/``redo`` deletes anything) the guard

1. refuses an ``out`` that is, contains or lies inside one of the command's ``inputs``;
2. refuses an ``out`` of the wrong shape: a file where a folder is written, a folder where a
   file is written, an existing file unless ``replace=True`` (``--overwrite``);
3. refuses an ``out`` that is or lies inside the run folder (``run.json``) of another command
   (unless the command writes into such folders by design, ``may_write_into``);
4. creates the missing parent folders and takes the output's lock, an exclusive ``flock`` on
   ``.<name>.lock`` beside ``out`` (:class:`~hexaload.runs.lock.OutputLock`), so a second writer
   is refused at once and a crashed one leaves no stale lock; an unwritable place is refused
   here, with the operating system's reason;
5. removes the hidden temporaries of atomic writes that a killed writer of the same output left
   (:func:`remove_stale_temporaries`): they are stale, since the guard now holds the lock.

Nested writers of the same process (a study writing its sub-studies) re-enter a held guard.
If the block fails, the parent folders the guard created, and ``out`` itself when it was
created by the block and is still empty, are removed again; the lock file is removed on exit.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

from hexaload.io.atomic import temporary_target
from hexaload.runs.lock import OutputLock
from hexaload.runs.metadata import RUN_INFO
from hexaload.validation import ParameterError

__all__ = ["OutputGuard", "check_not_input", "lock_path", "output_guard", "remove_stale_temporaries"]

#: Lock files held by this process: resolved path -> [guard, depth].
_HELD: dict[str, list[Any]] = {}


def _resolve(path: str | Path) -> Path:
    return Path(os.path.abspath(Path(path).expanduser())).resolve(strict=False)


def lock_path(out: str | Path) -> Path:
    """The lock file of output ``out``: ``.<name>.lock`` in the same folder."""
    out = _resolve(out)
    return out.parent / f".{out.name}.lock"


def _inside(child: Path, parent: Path) -> bool:
    return child == parent or parent in child.parents


def _as_paths(value: Any) -> list[Path]:
    if value is None:
        return []
    if isinstance(value, str | os.PathLike):
        return [Path(value)]
    return [Path(v) for v in value if v is not None]


def check_not_input(
    out: str | Path, inputs: Mapping[str, Any], *, outputs: Iterable[str | Path] = (), name: str = "out"
) -> None:
    """Refuse an output (``out`` and the files beside it, ``outputs``) that is, contains or lies
    inside an input.

    Parameters
    ----------
    out : path
    inputs : mapping of str to path or list of paths
        Parameter name -> the input(s) it names (None entries are skipped).
    outputs : iterable of path
        Further files the command writes (side-cars such as ``plan.csv.run.json``).
    name : str
        The output's parameter name, for the message.

    Raises
    ------
    ValueError
        ``out runs/a: is the input run (runs/a); choose another output``, or ``... lies inside
        the input ...`` / ``... contains the input ...``.
    """
    targets = [Path(out), *(Path(o) for o in outputs)]
    for param, value in inputs.items():
        for inp in _as_paths(value):
            ri = _resolve(inp)
            for target in targets:
                rt = _resolve(target)
                if rt == ri:
                    how = "is"
                elif ri in rt.parents:
                    how = "lies inside"
                elif rt in ri.parents:
                    how = "contains"
                else:
                    continue
                lead = f"{name} {out}" if target is targets[0] else f"{name} {out}: its output {target}"
                raise ParameterError(name, f"{lead}: {how} the input {param}={inp}; choose another output")


def _run_command(folder: Path) -> str | None:
    """The ``command`` recorded in ``folder/run.json`` ("unknown" when unreadable), None without one."""
    info = folder / RUN_INFO
    if not info.is_file():
        return None
    from hexaload.io.jsonio import read_json

    try:
        doc = read_json(info, missing="")
    except ValueError:
        return "unknown"
    return str(doc.get("command", "unknown")) if isinstance(doc, dict) else "unknown"


def _held(path: Path) -> bool:
    return str(path) in _HELD


def _check_shape(out: Path, *, folder: bool, replace: bool | None, name: str) -> None:
    if folder:
        if out.exists() and not out.is_dir():
            raise ParameterError(name, f"{name} {out}: exists and is a file; a folder is written there")
        return
    if out.is_dir():
        raise ParameterError(name, f"{name} {out}: is a folder; give a file name such as {out / ('result' + (out.suffix or '.csv'))}")
    if replace is False and (out.exists() or out.is_symlink()):
        raise ParameterError(name, f"{name} {out}: exists; pass overwrite=True to replace it, or choose another file")


def _check_run_folders(out: Path, *, folder: bool, kind: str, may_write_into: tuple[str, ...], name: str) -> None:
    resolved = _resolve(out)
    if folder:
        cmd = _run_command(resolved)
        if cmd is not None and cmd != kind and cmd not in may_write_into and not _held(lock_path(resolved)):
            raise ParameterError(
                name, f"{name} {out}: holds the run of another command ('{cmd}', see {out / RUN_INFO}); "
                "choose another folder"
            )
    for parent in resolved.parents:
        if _held(lock_path(parent)):
            return  # a study of this process writes its parts into its own folder
        cmd = _run_command(parent)
        if cmd is not None and cmd not in may_write_into:
            raise ParameterError(
                name, f"{name} {out}: lies inside the run folder {parent} of '{cmd}'; choose a place outside it"
            )


def _claimed(name: str, locked: set[str]) -> bool:
    """``name`` belongs to an output with its own lock in the same folder (itself, a side-car
    ``<output>.run.json``, a work folder ``<output>.partial``)."""
    return any(name == m or name.startswith(m + ".") for m in locked)


def _locks_in(names: list[str]) -> set[str]:
    """The outputs among the file ``names`` of a folder that have a lock file ``.<name>.lock`` (held,
    or left by a killed writer)."""
    return {n[1:-len(".lock")] for n in names if n.startswith(".") and n.endswith(".lock") and len(n) > len("..lock")}


def _remove(path: Path) -> bool:
    try:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()
    except OSError:
        return False
    return True


def remove_stale_temporaries(out: str | Path, *, folder: bool, outputs: Iterable[str | Path] = ()) -> list[Path]:
    """Remove the temporaries of atomic writes that a killed writer of ``out`` left behind.

    Call it only while holding the lock of ``out`` (:class:`OutputGuard` does): then no other
    process writes ``out``, and every temporary of it is stale. Only names of hexaload's
    temporaries (:func:`hexaload.io.atomic.temporary_target`) are touched, and only those of
    ``out``:

    * beside ``out``: the temporaries of ``out`` itself and of ``outputs``, and for a file
      ``out`` those of the files named ``<out>.<...>`` (side-cars such as ``plan.csv.run.json``)
      unless such a file is an output with a lock file of its own;
    * inside a folder ``out``, at any depth: every temporary, except those of an output inside
      it that has a lock file of its own (``.<name>.lock``, held or left by a killed writer: it is
      that output's writer that removes them) and everything below such an output; hidden
      folders (``.git``) and symbolic links to folders are not entered.

    Returns
    -------
    list of pathlib.Path
        The removed files and staging folders.
    """
    out = _resolve(out)
    removed: list[Path] = []
    parent = out.parent
    outputs = {o.name for o in map(_resolve, outputs) if o.parent == parent}
    try:
        beside = os.listdir(parent)
    except OSError:
        beside = []
    others = _locks_in(beside) - {out.name}

    def mine(target: str) -> bool:
        if target == out.name or target in outputs:
            return True
        return not folder and target.startswith(out.name + ".") and not _claimed(target, others)

    for name in beside:
        target = temporary_target(name)
        if target is not None and mine(target) and _remove(parent / name):
            removed.append(parent / name)
    if not folder or not out.is_dir():
        return removed
    for top, dirs, files in os.walk(out):
        here = Path(top)
        locked = _locks_in(files)
        for name in [*files, *dirs]:
            target = temporary_target(name)
            if target is not None and not _claimed(target, locked) and _remove(here / name):
                removed.append(here / name)
        # hexaload writes no hidden folders but its staging folders (removed above): a hidden
        # folder (.git, .venv) of a folder given as an output is not entered
        dirs[:] = [d for d in dirs if not d.startswith(".") and not _claimed(d, locked)]
    return removed


def _make_parents(path: Path, name: str) -> list[Path]:
    """Create the missing folders above ``path``; return those created (outermost first)."""
    missing = []
    p = path.parent
    while not p.exists():
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    if p.exists() and not p.is_dir():
        raise ParameterError(name, f"{name} {path}: {p} is a file, not a folder")
    created = []
    for d in reversed(missing):
        d.mkdir()
        created.append(d)
    return created


class OutputGuard:
    """A held output guard (see the module docstring); :meth:`release` frees it.

    Parameters
    ----------
    out : path
        The output file or folder.
    kind : str
        The command writing it (recorded in its ``run.json``), for the run-folder check and the
        refusal message of a second writer.
    inputs : mapping of str to path or list of paths, optional
        The command's inputs by parameter name.
    folder : bool
        ``out`` is a folder (True) or a file.
    replace : bool or None
        For a file: replace an existing one (True), refuse it (False), or leave that to the
        command (None, e.g. a resumable sampling run).
    outputs : iterable of path
        Files written beside ``out`` (checked against the inputs as well).
    may_write_into : tuple of str
        Commands whose run folders this one writes into by design (``sensitivity`` into the
        ``fit`` folder).
    name : str
        The output's parameter name in messages (``"out"``, ``"timeseries"``).
    check_run_folders : bool
        Apply check 3 (False for library writers whose folders lie inside their caller's run
        folder by design, e.g. the NSGA-II runs of a refinement round).
    """

    def __init__(
        self,
        out: str | Path,
        *,
        kind: str,
        inputs: Mapping[str, Any] | None = None,
        folder: bool = True,
        replace: bool | None = False,
        outputs: Iterable[str | Path] = (),
        may_write_into: tuple[str, ...] = (),
        check_run_folders: bool = True,
        name: str = "out",
    ) -> None:
        self.out = Path(out)
        self.kind = kind
        self.lock_file = lock_path(self.out)
        self._created: list[Path] = []
        self._out_existed = self.out.exists()
        self._lock: OutputLock | None = None
        self._reentered = False
        self.removed_temporaries: list[Path] = []
        check_not_input(self.out, dict(inputs or {}), outputs=outputs, name=name)
        _check_shape(self.out, folder=folder, replace=replace, name=name)
        held = _HELD.get(str(self.lock_file))
        if held is not None:
            held[1] += 1
            self._reentered = True
            return
        if check_run_folders:
            _check_run_folders(self.out, folder=folder, kind=kind, may_write_into=may_write_into, name=name)
        try:
            self._created = _make_parents(_resolve(self.out), name)
            self._lock = OutputLock(self.lock_file, what=f"{name} {self.out}", doing=f"writing it ('{kind}')", remove=True)
        except OSError as exc:
            self._remove_created()
            raise ParameterError(name, f"{name} {self.out}: cannot write there: {exc.strerror or exc}") from None
        except BaseException:
            self._remove_created()
            raise
        _HELD[str(self.lock_file)] = [self, 1]
        #: Temporaries of a killed writer of ``out`` removed when the lock was taken.
        self.removed_temporaries = remove_stale_temporaries(self.out, folder=folder, outputs=outputs)

    @property
    def held(self) -> bool:
        """Whether the guard is still held."""
        return self._reentered or (self._lock is not None and self._lock.held)

    def _remove_created(self) -> None:
        for d in reversed(self._created):
            with contextlib.suppress(OSError):
                d.rmdir()
        self._created = []

    def release(self, *, failed: bool = False) -> None:
        """Free the guard (idempotent); after a failure, remove what it created and left empty."""
        if self._reentered:
            self._reentered = False
            held = _HELD.get(str(self.lock_file))
            if held is not None:
                held[1] -= 1
            return
        if self._lock is None:
            return
        _HELD.pop(str(self.lock_file), None)
        if failed:
            if not self._out_existed and self.out.is_dir():
                with contextlib.suppress(OSError):
                    self.out.rmdir()  # only when empty
        self._lock.release()
        self._lock = None
        if failed:
            self._remove_created()

    def __enter__(self) -> OutputGuard:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.release(failed=exc_type is not None and not issubclass(exc_type, KeyboardInterrupt))


@contextlib.contextmanager
def output_guard(
    out: str | Path,
    *,
    kind: str,
    inputs: Mapping[str, Any] | None = None,
    folder: bool = True,
    replace: bool | None = False,
    outputs: Iterable[str | Path] = (),
    may_write_into: tuple[str, ...] = (),
    check_run_folders: bool = True,
    name: str = "out",
) -> Iterator[OutputGuard]:
    """Hold an :class:`OutputGuard` on ``out`` for the block (parameters as the class)."""
    guard = OutputGuard(out, kind=kind, inputs=inputs, folder=folder, replace=replace, outputs=outputs,
                        may_write_into=may_write_into, check_run_folders=check_run_folders, name=name)  # fmt: skip
    try:
        yield guard
    except BaseException as exc:
        guard.release(failed=not isinstance(exc, KeyboardInterrupt))
        raise
    else:
        guard.release()
