"""Reusable checks of hostile input at the command line (used by ``tests/test_hostile_*.py``).

Every refusal is checked the same way (:func:`assert_refused`): exit code 2, a one-line message
that starts with ``error:`` and names the file or parameter, no traceback, and nothing written
(:func:`snapshot` before, compared after). :data:`WRITERS` lists every command that writes an
output with a minimal argument list; ``test_every_writing_command_is_listed`` fails when a new
command with ``--out`` is not in it, so new commands get the concurrency and bad-path checks too.
:func:`killed_at_write` runs a command that is SIGKILLed in the middle of an atomic write, and
:func:`temporaries` lists what such kills leave (``tests/test_hostile_runs.py``).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "WRITERS",
    "Result",
    "assert_refused",
    "cli",
    "cli_subprocess",
    "killed_at_write",
    "snapshot",
    "strict_json_loads",
    "temporaries",
]


@dataclass
class Result:
    """Exit code and output of one command."""

    code: int
    out: str
    err: str


def cli(*args) -> Result:
    """``hexaload ARGS`` in this process (fast; the boundary :func:`hexaload.cli.main.main`)."""
    from hexaload.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return Result(code, out.getvalue(), err.getvalue())


def cli_subprocess(*args, cwd, timeout: float = 600) -> Result:
    """``hexaload ARGS`` as a separate process (for locks: another process is another writer)."""
    proc = subprocess.run([sys.executable, "-m", "hexaload.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)  # fmt: skip
    return Result(proc.returncode, proc.stdout, proc.stderr)


def assert_refused(res: Result, *needles: str, code: int = 2) -> str:
    """Exit ``code``, one ``error:`` line (the last line of stderr) naming every needle, no
    traceback; returns the message."""
    assert "Traceback" not in res.err and "Traceback" not in res.out, res.err
    assert res.code == code, f"exit {res.code}, expected {code}\nstdout: {res.out}\nstderr: {res.err}"
    lines = [line for line in res.err.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("error: ")]
    assert len(errors) == 1 and lines[-1] == errors[0], f"not one error line at the end: {res.err!r}"
    msg = errors[0]
    for needle in needles:
        assert str(needle) in msg, f"{needle!r} not named in: {msg}"
    assert "np.float64" not in msg and "np.int64" not in msg, msg
    return msg


def snapshot(root: Path) -> dict[str, str]:
    """Relative path -> SHA-256 of every file under ``root`` (or of ``root`` itself), folders as ``<dir>``."""
    root = Path(root)
    if root.is_file():
        return {".": hashlib.sha256(root.read_bytes()).hexdigest()}
    out = {}
    if root.is_dir():
        for p in sorted(root.rglob("*")):
            out[str(p.relative_to(root))] = "<dir>" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return out


#: Runs ``hexaload ARGS`` and SIGKILLs itself at the rename that would complete the atomic write
#: of a file named TARGET from a temporary whose path holds MARKER (``.hexaload.tmp``: the
#: temporary file; ``.hexaload.staging``: a staged folder's move into place).
_KILLER = """
import os, signal, sys
from pathlib import Path
target, marker, args = sys.argv[1], sys.argv[2], sys.argv[3:]
real = os.replace
def replace(src, dst, *a, **k):
    src = Path(src)
    staged = src.parent.name.endswith(marker) and src.name == target
    if Path(dst).name == target and (src.name.endswith(marker) or staged):
        os.kill(os.getpid(), signal.SIGKILL)
    return real(src, dst, *a, **k)
os.replace = replace
from hexaload.cli.main import main
sys.exit(main(args))
"""


def killed_at_write(target: str, marker: str, args, *, cwd: Path, timeout: float = 300) -> None:
    """Run ``hexaload ARGS`` in a separate process that is killed with SIGKILL just before the
    rename completing the atomic write of the file ``target`` (see :data:`_KILLER`): its
    temporary stays behind, as after a real kill at that moment."""
    proc = subprocess.run([sys.executable, "-c", _KILLER, target, marker, *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)  # fmt: skip
    assert proc.returncode == -signal.SIGKILL, (proc.returncode, proc.stderr)


def temporaries(root: Path) -> list[Path]:
    """Every hidden temporary of hexaload's atomic writes under ``root`` (files and staging folders)."""
    from hexaload.io.atomic import temporary_target

    return sorted(p for p in Path(root).rglob("*") if temporary_target(p.name) is not None)


def strict_json_loads(text: str):
    """``json.loads`` that refuses ``NaN``/``Infinity`` (what standard JSON parsers do)."""

    def refuse(token):
        raise AssertionError(f"non-standard JSON constant {token}")

    return json.loads(text, parse_constant=refuse)


#: Every writing command with a minimal argument list; ``{out}`` is replaced by the output path
#: and ``{models}``/``{plan}``/... by fixtures of ``tests/test_hostile_outputs.py``. ``file``: the
#: output is a file (else a folder).
WRITERS: dict[str, dict] = {
    "calibrate": {"args": ["calibrate", "--out", "{out}", "--samples", "2", "--refine", "0"], "file": False},
    "campaign plan": {"args": ["campaign", "plan", "--design", "baseline", "--out", "{out}"], "file": True},
    "campaign simulate": {"args": ["campaign", "simulate", "--plan", "{plan}", "--seed", "0", "--out", "{out}"], "file": True},
    "campaign analyze": {"args": ["campaign", "analyze", "--measured", "{measured}", "--plan", "{plan}", "--out", "{out}"], "file": False},
    "campaign extract": {"args": ["campaign", "extract", "--timeseries", "{measured}", "--channels", "{channels}", "--plan", "{plan}", "--out", "{out}"], "file": True},
    "campaign limits": {"args": ["campaign", "limits", "--plan", "{plan}", "--out", "{out}"], "file": False},
    "campaign correct": {"args": ["campaign", "correct", "--plan", "{plan}", "--measured", "{measured}", "--out", "{out}"], "file": True},
    "rig plan-calibration": {"args": ["rig", "plan-calibration", "--design", "baseline", "--n", "7", "--candidates", "7", "--out", "{out}"], "file": True},
    "rig identify": {"args": ["rig", "identify", "--measurements", "{measured}", "--design", "baseline", "--out", "{out}"], "file": True},
    "compare-optimizers": {"args": ["compare-optimizers", "--models", "{models}", "--out", "{out}", "--seeds", "1", "--pop", "8", "--gen", "1", "--methods", "spea2", "-q"], "file": False},
    "compare-posture": {"args": ["compare-posture", "--design", "baseline", "--out", "{out}", "--psi-step", "5", "--phi-step", "90", "-q"], "file": False},
    "compare-schemes": {"args": ["compare-schemes", "--run", "{run}", "--out", "{out}", "--top", "2"], "file": False},
    "design": {"args": ["design", "--study", "{study}", "--out", "{out}", "-q"], "file": False},
    "study init": {"args": ["study", "init", "--out", "{out}"], "file": True},
    "evaluate": {"args": ["evaluate", "--designs", "{designs}", "--out", "{out}", "-q"], "file": True},
    "export": {"args": ["export", "--design", "baseline", "--format", "mjcf", "--out", "{out}"], "file": True},
    "fit": {"args": ["fit", "--train", "{train}", "--holdout", "{train}", "--out", "{out}", "--folds", "2", "-q"], "file": False},
    "optimize": {"args": ["optimize", "--models", "{models}", "--seed", "1", "--pop", "8", "--gen", "2", "--out", "{out}", "-q"], "file": False},
    "refine": {"args": ["refine", "--train", "{train}", "--rounds", "1", "--pop", "8", "--gen", "1", "--out", "{out}", "-q"], "file": False},
    "reproduce": {"args": ["reproduce", "--quick", "--only", "indices", "--out", "{out}", "-q"], "file": False},
    "sample": {"args": ["sample", "--n", "4", "--seed", "1", "--out", "{out}", "-q"], "file": True},
    "select": {"args": ["select", "--run", "{run}", "--out", "{out}"], "file": False},
    "sensitivity": {"args": ["sensitivity", "--models", "{models}", "--sobol-n", "16", "--out", "{out}"], "file": False},
    "single-objective": {"args": ["single-objective", "--models", "{models}", "--out", "{out}", "--seeds", "1", "--tasks", "gli", "--variants", "standard", "--pop-gli", "4", "--gen-gli", "1", "-q"], "file": False},
    "stiffness": {"args": ["stiffness", "--run", "{run}", "--out", "{out}"], "file": False},
    "tolerance": {"args": ["tolerance", "--design", "baseline", "--n", "2", "--out", "{out}", "-q"], "file": False},
    "workspace": {"args": ["workspace", "--design", "baseline", "--out", "{out}", "--phi-step", "30", "--n-psi", "4"], "file": False},
    "verify": {"args": ["verify", "--fe", "--design", "baseline", "--out", "{out}"], "file": False},
}
