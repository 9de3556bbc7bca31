"""The ``hexaload`` command: discovers the ``cmd_*`` modules and maps errors to exit codes.

Exit codes: 0 success; 2 bad input (a ``ValueError`` from the library, whose message names the
parameter, the allowed range and the value given; parameter names are shown as the command's
flags, :func:`hexaload.cli.common.cli_message`; an ``OSError`` with its path and the system's
reason; a ``MemoryError``; a damaged file); 3 an internal error; 1 a task that could not be
finished (its worker processes kept dying); 130 interrupted by Ctrl-C (SIGINT), 143 ended by
SIGTERM (a batch system ending a job, ``kill PID``). SIGTERM is handled like Ctrl-C: the command
stops where it is, what it had recorded stays (sampling rows, NSGA-II checkpoints, finished runs
and stages), its worker processes are ended, and it prints how to resume ("interrupted; resume
with: hexaload ..."). No traceback is shown (``HEXALOAD_TRACEBACK=1`` shows it for an internal
error); every message is one line.

The command line draws figures into files only: it selects matplotlib's non-interactive
``Agg`` backend once, at start-up (``MPLBACKEND``; the library never chooses a backend).
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import shlex
import signal
import sys
import threading
import time

import typer

import hexaload.cli as _cli_pkg

app = typer.Typer(
    name="hexaload",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    help="Design, analysis and optimisation of 6-UPS parallel loading mechanisms.",
)


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", help="Print the version and exit.", is_eager=True),
) -> None:
    if version:
        from hexaload import __version__

        typer.echo(f"hexaload {__version__}")
        raise typer.Exit()


def _register_commands() -> None:
    """Import every ``cmd_*`` module and let it add its commands.

    A module that fails to import is reported on stderr and skipped, so one broken command
    does not take the others down (its own tests still fail).
    """
    for info in sorted(pkgutil.iter_modules(_cli_pkg.__path__), key=lambda m: m.name):
        if not info.name.startswith("cmd_"):
            continue
        try:
            module = importlib.import_module(f"hexaload.cli.{info.name}")
        except Exception as exc:  # noqa: BLE001 - report any import failure and go on
            print(f"warning: hexaload command module {info.name} failed to import: {exc!r}", file=sys.stderr)
            continue
        module.register(app)


_register_commands()


#: Exit codes of an interrupted command (128 + the signal number, the shell's convention).
EXIT_SIGINT, EXIT_SIGTERM = 130, 143

#: Commands that continue where they stopped when run again with the same arguments, and the
#: flag some of them need for it.
_RESUMABLE = {"sample": "", "optimize": "--resume", "reproduce": "", "compare-optimizers": "",
              "single-objective": "", "refine": ""}  # fmt: skip


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C's ``KeyboardInterrupt``."""


#: The signal that interrupted the command (typer turns the interrupt into ``Exit(130)``), and
#: whether the command has taken it (its interrupt reached :func:`_main`).
_INTERRUPTED: dict[str, str | bool | int | None] = {"signal": None, "taken": False, "run": 0}

#: Seconds between deliveries of a signal whose interrupt has not reached :func:`_main` yet.
REDELIVERY_S = 0.5


def _redeliver(signum: int, run: int) -> None:
    """Deliver ``signum`` to the main thread again until the command has taken it.

    The exception a signal handler raises is lost where it lands in a weakref callback or a
    ``__del__`` (Python prints "Exception ignored" and goes on): the command would run on,
    interrupted only in name. Sent to the main thread itself, the signal also ends a blocking
    wait there. Ends when the command has taken it or has ended (``run`` is the command's number).
    """
    main_id = threading.main_thread().ident
    while True:
        time.sleep(REDELIVERY_S)
        if _INTERRUPTED["taken"] or _INTERRUPTED["run"] != run:
            return
        if hasattr(signal, "pthread_kill"):
            signal.pthread_kill(main_id, signum)
        else:  # Windows: the same effect without a real signal
            import _thread

            _thread.interrupt_main(signum)


def _interrupt(signum: int, name: str, error: type[BaseException]) -> None:
    if _INTERRUPTED["taken"]:
        return  # a late redelivery: the command is already ending
    if _INTERRUPTED["signal"] is None:
        threading.Thread(target=_redeliver, args=(signum, _INTERRUPTED["run"]), name="hexaload-redeliver",
                         daemon=True).start()  # fmt: skip
    _INTERRUPTED["signal"] = name
    raise error()


def _on_sigterm(signum, frame) -> None:
    _interrupt(signum, "SIGTERM", Terminated)


def _on_sigint(signum, frame) -> None:
    _interrupt(signum, "SIGINT", KeyboardInterrupt)


def _interrupted(args: list[str], signame: str | None) -> int:
    _INTERRUPTED["taken"] = True
    from hexaload.execution import shutdown_shared_pools

    shutdown_shared_pools()
    typer.echo(_resume_hint(args), err=True)
    return EXIT_SIGTERM if signame == "SIGTERM" else EXIT_SIGINT


def _resume_hint(argv: list[str]) -> str:
    command = next((a for a in argv if not a.startswith("-")), "")
    line = ["hexaload", *argv]
    if command in _RESUMABLE:
        flag = _RESUMABLE[command]
        if flag and flag not in argv:
            line.append(flag)
        return f"interrupted; what was finished is kept; resume with: {shlex.join(line)}"
    return f"interrupted; nothing of this command is kept; run it again: {shlex.join(line)}"


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit code (the console script exits with it)."""
    os.environ["MPLBACKEND"] = "Agg"
    args = list(sys.argv[1:] if argv is None else argv)
    code = _main(args)
    from hexaload.cli.common import EXIT_NO_FEASIBLE, release_outputs

    # what an interrupted or partly failed command recorded stays for its resume
    release_outputs(failed=code not in (0, 1, EXIT_NO_FEASIBLE, EXIT_SIGINT, EXIT_SIGTERM))
    return code


def _main(args: list[str]) -> int:
    _INTERRUPTED["signal"] = None
    _INTERRUPTED["taken"] = False
    _INTERRUPTED["run"] += 1
    previous = {}
    for name, handler in (("SIGTERM", _on_sigterm), ("SIGINT", _on_sigint)):
        if hasattr(signal, name):
            try:
                previous[name] = signal.signal(getattr(signal, name), handler)
            except ValueError:  # not the main thread: leave the signals alone
                pass
    try:
        app(args=args, prog_name="hexaload")
    except SystemExit as exc:
        if _INTERRUPTED["signal"] is not None:
            _INTERRUPTED["taken"] = True
            return _interrupted(args, _INTERRUPTED["signal"])
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except KeyboardInterrupt as exc:
        _INTERRUPTED["taken"] = True
        return _interrupted(args, "SIGTERM" if isinstance(exc, Terminated) else "SIGINT")
    except Exception as exc:  # noqa: BLE001 - the boundary shows no traceback
        if _INTERRUPTED["signal"] is not None:
            _INTERRUPTED["taken"] = True
            # the interrupt surfaced as another error: raised inside a module's import it comes
            # out as "ImportError: initialization failed", inside a library as what it made of it
            return _interrupted(args, _INTERRUPTED["signal"])
        return _error_code(exc, args)
    finally:
        _INTERRUPTED["taken"] = True  # no redelivery once the command has ended
        for name, handler in previous.items():
            signal.signal(getattr(signal, name), handler)
    return 0


def _error_code(exc: Exception, args: list[str]) -> int:
    """Print the one-line message of an error that ended the command ``args``; return its exit code."""
    if isinstance(exc, ValueError):
        from hexaload.cli.common import cli_message

        typer.echo(f"error: {cli_message(exc, args)}", err=True)  # the flags of this command
        return 2
    if isinstance(exc, OSError):
        typer.echo(f"error: {_os_error_text(exc)}", err=True)
        return 2
    if isinstance(exc, MemoryError):
        typer.echo("error: out of memory; use smaller sizes (see the limits in --help and README)", err=True)
        return 2
    from hexaload.execution import TaskFailed

    if isinstance(exc, TaskFailed):
        typer.echo(f"error: {exc}", err=True)
        return 1
    if os.environ.get("HEXALOAD_TRACEBACK"):
        raise exc
    import zipfile

    if isinstance(exc, zipfile.BadZipFile | EOFError):  # np.load of a damaged .npz
        typer.echo(f"error: a file is damaged or not in its format: {exc}", err=True)
        return 2
    typer.echo(
        f"error: internal error ({type(exc).__name__}: {_one_line(exc)}); please report it "
        "(set HEXALOAD_TRACEBACK=1 to see where it happened)",
        err=True,
    )
    return 3


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _os_error_text(exc: OSError) -> str:
    """``cannot write /x/y: Permission denied`` from an OSError (the path and the system's reason)."""
    reason = exc.strerror or _one_line(exc) or type(exc).__name__
    paths = [p for p in (exc.filename, exc.filename2) if p is not None]
    if paths:
        return f"{' -> '.join(str(p) for p in paths)}: {reason}"
    return reason


def run() -> None:  # console-script entry point
    sys.exit(main())
