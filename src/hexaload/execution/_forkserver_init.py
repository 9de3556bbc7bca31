"""Imported by the multiprocessing fork server of a ``local:N`` pool only (its preload list).

The fork server is the parent of the pool's workers, and every worker holds the fork server's
"alive" pipe open, so without help neither would notice that the process that owns the pool
was killed (SIGKILL gives it no chance to close them). On Linux this module asks the kernel to
kill the fork server when its parent dies (``PR_SET_PDEATHSIG``); the workers then follow (their
own PDEATHSIG, set in :func:`hexaload.execution.worker.setup_worker`).
"""

from __future__ import annotations

import os

from hexaload.execution.worker import _set_pdeathsig

if _set_pdeathsig() and os.getppid() == 1:  # the owner died before the request was made
    os._exit(1)
