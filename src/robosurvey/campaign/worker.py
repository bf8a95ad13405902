"""What a worker runs: a chunk of cases of one study, each caught on its own.

:func:`run_cases` is the only function a campaign sends to a worker process (of the local
pool or of a Dask cluster). A case that raises becomes a ``failed`` row holding its error; it
never stops the chunk. Only a worker of another robosurvey version refuses the whole chunk,
because its figures would not belong to the keys it was given.
"""

from __future__ import annotations

import math
import os
import platform
import socket
import time
import traceback
from collections.abc import Sequence
from typing import Any

import numpy as np

from robosurvey import __version__
from robosurvey.campaign.studies import Study, get_study
from robosurvey.errors import RobosurveyError

__all__ = ["VersionMismatchError", "WorkItem", "run_cases", "versions"]

WorkItem = tuple[str, int, dict[str, Any]]
"""A case as sent to a worker: ``(key, seed, canonical parameters)``."""


class VersionMismatchError(RobosurveyError):
    """A worker runs another robosurvey version than the campaign's."""


def versions() -> dict[str, str]:
    """The versions that can change a case's figures: robosurvey, numpy, Python."""
    return {
        "robosurvey_version": __version__,
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
    }


def _coerce(study: Study, figures: dict[str, Any]) -> dict[str, Any]:
    if set(figures) != set(study.metrics):
        raise RuntimeError(
            f"study {study.name} returned {sorted(figures)}, expected {sorted(study.metrics)}"
        )
    out: dict[str, Any] = {}
    for name, kind in study.metrics.items():
        value = figures[name]
        if value is None:
            out[name] = None
        elif kind == "int":
            out[name] = int(value)
        elif kind == "float":
            out[name] = float(value)
        else:
            out[name] = str(value)
    return out


def run_cases(study_name: str, items: Sequence[WorkItem], version: str) -> list[dict[str, Any]]:
    """Run each case; return one row per case, in order.

    Each row holds ``key``, ``status`` (``ok`` or ``failed``), ``error`` (``Type: message``
    and the innermost frame, or None), the study's figures (None when failed), ``seconds``
    (this case's compute time), ``worker`` (host:pid) and :func:`versions`.

    Raises
    ------
    VersionMismatchError
        This worker's robosurvey is not ``version``.
    """
    worker = f"{socket.gethostname()}:{os.getpid()}"
    if version != __version__:
        raise VersionMismatchError(
            f"worker {worker} runs robosurvey {__version__}, the campaign {version}: install "
            "the same version on every worker"
        )
    study = get_study(study_name)
    empty = dict.fromkeys(study.metrics)
    common = versions()
    rows = []
    for key, seed, params in items:
        started = time.perf_counter()
        try:
            figures, status, error = _coerce(study, study.run(params, seed)), "ok", None
        except Exception as err:  # a case's failure is data, not a reason to stop
            frame = traceback.extract_tb(err.__traceback__)[-1:]
            where = f" ({os.path.basename(frame[0].filename)}:{frame[0].lineno})" if frame else ""
            figures, status, error = empty, "failed", f"{type(err).__name__}: {err}{where}"
        seconds = time.perf_counter() - started
        rows.append(
            {
                "key": key,
                "status": status,
                "error": error,
                **figures,
                "seconds": seconds if math.isfinite(seconds) else None,
                "worker": worker,
                **common,
            }
        )
    return rows
