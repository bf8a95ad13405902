"""Trajectories out: CSV with ``t,x,y,theta`` (seconds, metres, radians)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robosurvey.io.atomic import write_text_atomic

__all__ = ["trajectory_csv", "write_trajectory_csv"]


def trajectory_csv(times: NDArray[np.float64], poses: NDArray[np.float64]) -> str:
    """CSV text, one row per pose, the start pose first."""
    out = io.StringIO()
    out.write("t,x,y,theta\n")
    np.savetxt(out, np.column_stack([times, poses]), fmt="%.9g", delimiter=",")
    return out.getvalue()


def write_trajectory_csv(
    path: str | Path, times: NDArray[np.float64], poses: NDArray[np.float64]
) -> None:
    """Write :func:`trajectory_csv` atomically."""
    write_text_atomic(path, trajectory_csv(times, poses))
