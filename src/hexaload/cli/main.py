"""The ``hexaload`` command: discovers the ``cmd_*`` modules and maps errors to exit codes.

Exit codes: 0 success, 1 interrupted, 2 bad input (a ``ValueError`` from the library, whose
message names the parameter, the allowed range and the value given; parameter names are
shown as the command's flags, :func:`hexaload.cli.common.cli_message`; an ``OSError`` with
its path and the system's reason; a ``MemoryError``; a damaged file), 3 an internal error.
No traceback is shown (``HEXALOAD_TRACEBACK=1`` shows it for an internal error); every
message is one line.

The command line draws figures into files only: it selects matplotlib's non-interactive
``Agg`` backend once, at start-up (``MPLBACKEND``; the library never chooses a backend).
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys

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


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit code (the console script exits with it)."""
    os.environ["MPLBACKEND"] = "Agg"
    code = _main(argv)
    from hexaload.cli.common import release_outputs

    release_outputs(failed=code not in (0, 1))
    return code


def _main(argv: list[str] | None) -> int:
    try:
        app(args=argv, prog_name="hexaload")
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        return 1
    except ValueError as exc:
        from hexaload.cli.common import cli_message

        typer.echo(f"error: {cli_message(exc)}", err=True)
        return 2
    except OSError as exc:
        typer.echo(f"error: {_os_error_text(exc)}", err=True)
        return 2
    except MemoryError:
        typer.echo("error: out of memory; use smaller sizes (see the limits in --help and README)", err=True)
        return 2
    except Exception as exc:  # noqa: BLE001 - the boundary shows no traceback
        if os.environ.get("HEXALOAD_TRACEBACK"):
            raise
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
    return 0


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
