"""Serving the explorer on this machine: a free port on 127.0.0.1, the browser, a clean stop.

The server is Dash's (Flask's) development server bound to ``127.0.0.1`` only: it is meant for
one user on their own machine. It runs in the foreground until interrupted (Ctrl+C) or ended
by its process id (SIGTERM); tests start it as a subprocess and end it by pid.
"""

from __future__ import annotations

import socket
import threading
import webbrowser

__all__ = ["HOST", "free_port", "serve"]

#: The only address the explorer listens on.
HOST = "127.0.0.1"


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


def serve(app, *, port: int | None = None, open_browser: bool = True, on_ready=None) -> None:
    """Run ``app`` (a ``dash.Dash``) on ``http://127.0.0.1:PORT/`` until interrupted.

    Parameters
    ----------
    app : dash.Dash
    port : int, optional
        Default: a free port (:func:`free_port`).

    Raises
    ------
    ValueError
        ``port`` is in use.
    open_browser : bool
        Open the page in the default browser once the server listens.
    on_ready : callable, optional
        Called with the URL before serving starts.
    """
    from hexaload.validation import check_int

    port = free_port() if port is None else check_int(port, "port", 1, 65535)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((HOST, port))
        except OSError:
            raise ValueError(f"port {port} on {HOST} is in use; give another port, or none for a free one") from None
    url = f"http://{HOST}:{port}/"
    if on_ready is not None:
        on_ready(url)
    if open_browser:
        threading.Timer(1.0, webbrowser.open, args=(url,)).start()
    app.run(host=HOST, port=port, debug=False, dev_tools_ui=False, dev_tools_hot_reload=False)
