"""Trajectories out: TUM text (which evo reads) and CSV, written atomically.

A CSV trajectory may carry each pose's covariance (:mod:`robosurvey.odometry.uncertainty`)
as six more columns, :data:`COVARIANCE_HEADER`: the upper triangle of the (x, y, theta)
covariance row by row [m^2, m rad, rad^2]. TUM has no place for it.

TUM (Sturm et al. 2012, the TUM RGB-D benchmark): one pose per line,
``timestamp x y z qx qy qz qw``, space-separated, ``#`` comment lines allowed; a planar pose
has z = 0 and the quaternion of a rotation by theta about z, (0, 0, sin(theta/2),
cos(theta/2)). evo's ``evo_traj tum`` and ``evo_ape tum`` read it.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import IO

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import InputError
from robosurvey.io.atomic import write_text_atomic

__all__ = [
    "COVARIANCE_HEADER",
    "TUM_HEADER",
    "append_tum",
    "trajectory_csv",
    "trajectory_text",
    "tum_line",
    "tum_text",
    "write_trajectory",
]

TUM_HEADER = "# timestamp x y z qx qy qz qw"
COVARIANCE_HEADER = ("cov_xx", "cov_xy", "cov_xt", "cov_yy", "cov_yt", "cov_tt")


def tum_line(t: float, x: float, y: float, theta: float) -> str:
    """One TUM line for a planar pose."""
    return f"{t:.9f} {x:.9g} {y:.9g} 0 0 0 {np.sin(theta / 2):.12g} {np.cos(theta / 2):.12g}"


def tum_text(times: NDArray[np.float64], poses: NDArray[np.float64]) -> str:
    """TUM text of ``(N,)`` times [s] and ``(N, 3)`` poses, with a header comment."""
    half = poses[:, 2] / 2
    table = np.column_stack(
        [
            times,
            poses[:, 0],
            poses[:, 1],
            np.zeros(len(times)),
            np.zeros(len(times)),
            np.zeros(len(times)),
            np.sin(half),
            np.cos(half),
        ]
    )
    out = io.StringIO()
    out.write(TUM_HEADER + "\n")
    np.savetxt(
        out, table, fmt=["%.9f", "%.9g", "%.9g", "%d", "%d", "%d", "%.12g", "%.12g"], delimiter=" "
    )
    return out.getvalue()


def trajectory_csv(
    times: NDArray[np.float64],
    poses: NDArray[np.float64],
    method: str,
    covariances: NDArray[np.float64] | None = None,
) -> str:
    """CSV text ``t,x,y,theta,method`` (seconds, metres, radians), the start pose first, and
    with ``(N, 6)`` compact ``covariances`` the columns :data:`COVARIANCE_HEADER` after them."""
    out = io.StringIO()
    if covariances is None:
        out.write("t,x,y,theta,method\n")
        for t, (x, y, theta) in zip(times.tolist(), poses.tolist(), strict=True):
            out.write(f"{t:.9g},{x:.9g},{y:.9g},{theta:.9g},{method}\n")
        return out.getvalue()
    if np.shape(covariances) != (len(poses), 6):
        raise InputError(
            f"covariances must be ({len(poses)}, 6) for {len(poses)} poses, got "
            f"{np.shape(covariances)}"
        )
    out.write(",".join(("t", "x", "y", "theta", "method", *COVARIANCE_HEADER)) + "\n")
    rows = zip(times.tolist(), poses.tolist(), np.asarray(covariances).tolist(), strict=True)
    for t, (x, y, theta), cov in rows:
        cells = ",".join(f"{c:.9g}" for c in cov)
        out.write(f"{t:.9g},{x:.9g},{y:.9g},{theta:.9g},{method},{cells}\n")
    return out.getvalue()


def trajectory_text(
    fmt: str,
    times: NDArray[np.float64],
    poses: NDArray[np.float64],
    *,
    method: str,
    covariances: NDArray[np.float64] | None = None,
) -> str:
    """A trajectory as text: ``fmt`` is ``tum`` or ``csv`` (only CSV takes ``covariances``)."""
    if fmt == "tum":
        if covariances is not None:
            raise InputError("a TUM trajectory has no covariance columns; write CSV (.csv)")
        return tum_text(times, poses)
    if fmt == "csv":
        return trajectory_csv(times, poses, method, covariances)
    raise InputError(f"trajectory format must be tum or csv, got {fmt!r}")


def write_trajectory(
    path: str | Path, times: NDArray[np.float64], poses: NDArray[np.float64], *, method: str
) -> None:
    """Write a trajectory atomically as TUM (``.tum``, ``.txt``) or CSV (``.csv``)."""
    suffix = Path(path).suffix.lower()
    formats = {".tum": "tum", ".txt": "tum", ".csv": "csv"}
    if suffix not in formats:
        raise InputError(f"trajectory output must end in .tum, .txt or .csv, got {str(path)!r}")
    write_text_atomic(path, trajectory_text(formats[suffix], times, poses, method=method))


def append_tum(handle: IO[str], t: float, pose: tuple[float, float, float]) -> None:
    """Append one pose to an open TUM file and flush it (nothing read is lost on a crash)."""
    handle.write(tum_line(t, *pose) + "\n")
    handle.flush()
