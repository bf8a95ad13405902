"""What robosurvey asks of the Dask workers it starts: leave Ctrl-C to the campaign.

A Ctrl-C at a terminal reaches every process of the terminal's process group, the worker
processes of a ``LocalCluster`` included, which would each print a ``KeyboardInterrupt``
traceback as they die. The campaign handles the interrupt itself (it stores what finished and
closes the cluster), so its workers ignore it: those started with the cluster inherit the
ignored signal, and :class:`IgnoreInterrupts`, registered with the cluster, does the same in
workers the cluster starts later (a restarted one). Imported only when Dask is used.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["IgnoreInterrupts"]


class IgnoreInterrupts(WorkerPlugin):
    """A worker plugin: the worker process ignores SIGINT from its setup on."""

    name = "robosurvey-ignore-interrupts"

    def setup(self, worker: Any) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
