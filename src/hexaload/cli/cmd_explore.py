"""``hexaload explore``: the explorer web app on 127.0.0.1 (optional extra ``explore``)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import RIG_OPTION, load_rig


def register(app: typer.Typer) -> None:
    @app.command("explore")
    def explore_cmd(
        port: int | None = typer.Option(None, "--port", min=1, max=65535, help="Port on 127.0.0.1 (default: a free one)."),
        no_browser: bool = typer.Option(False, "--no-browser", help="Do not open the page in a browser."),
        run: Path | None = typer.Option(None, "--run", help="An optimize run folder or a reproduce folder: show its fronts."),
        design: str | None = typer.Option(None, "--design", help="Starting design: built-in name or five numbers (default baseline)."),
        rig: Path | None = RIG_OPTION,
    ) -> None:
        """Explore designs live: genes and rig in, WSI/GSI/GLI, the workspace boundary and the
        loaded mechanism out. Listens on 127.0.0.1 only; stop it with Ctrl+C."""
        from hexaload.explorer.app import require_dash

        try:
            require_dash()
        except ImportError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(2) from None
        from hexaload.explorer import build_app, serve
        from hexaload.model.design import parse_design

        the_rig = load_rig(rig) if rig is not None else None
        start = parse_design(design) if design is not None else None
        dash_app = build_app(run, rig=the_rig, design=start)

        def ready(url: str) -> None:
            typer.echo(f"hexaload explorer on {url} (Ctrl+C to stop)", err=True)

        serve(dash_app, port=port, open_browser=not no_browser, on_ready=ready)
