"""Trajectories out: TUM text (which evo reads) and CSV, through polars' CSV writer.

TUM (Sturm et al. 2012, the TUM RGB-D benchmark): one pose per line,
``timestamp x y z qx qy qz qw``, space-separated, ``#`` comment lines allowed; a planar pose
has z = 0 and the quaternion of a rotation by theta about z, (0, 0, sin(theta/2),
cos(theta/2)). evo's ``evo_traj tum`` and ``evo_ape tum`` read it.

CSV: a header ``t,x,y,theta,method`` (seconds, metres, radians, the odometry method), then any
extra float columns a caller adds (``columns={"name": ...}``), one row per pose. A pose's
covariance (:mod:`robosurvey.odometry.uncertainty`) goes as six such columns,
:data:`COVARIANCE_HEADER`: the upper triangle of the (x, y, theta) covariance row by row
[m^2, m rad, rad^2]. TUM has no place for them.

Every number is written with the fewest digits that read back to the same float64 (polars'
shortest round-trip formatting), so a trajectory read back is bit for bit the one computed.
Formatting runs in polars' compiled writer, several million lines a second
(``benchmarks/trajectories.py``), never line by line in Python. A trajectory can be written
whole (:func:`write_trajectory`, :func:`trajectory_writer`) or chunk by chunk
(:class:`TrajectoryStream`, for logs larger than memory).
"""

from __future__ import annotations

import io
import math
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import IO, Any, BinaryIO, Final, cast

import numpy as np
import polars as pl
from numpy.typing import NDArray

from robosurvey.errors import InputError
from robosurvey.io.atomic import atomic_open

__all__ = [
    "COVARIANCE_HEADER",
    "CSV_HEADER",
    "TRAJECTORY_FORMATS",
    "TUM_HEADER",
    "TrajectoryStream",
    "append_tum",
    "covariance_columns",
    "trajectory_csv",
    "trajectory_text",
    "trajectory_writer",
    "tum_line",
    "tum_text",
    "write_trajectory",
]

TUM_HEADER: Final = "# timestamp x y z qx qy qz qw"
CSV_HEADER: Final = ("t", "x", "y", "theta", "method")
COVARIANCE_HEADER: Final = ("cov_xx", "cov_xy", "cov_xt", "cov_yy", "cov_yt", "cov_tt")
TRAJECTORY_FORMATS: Final = {".tum": "tum", ".txt": "tum", ".csv": "csv"}
"""Trajectory file suffixes and the format each means."""
_NAME: Final = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

Columns = Mapping[str, NDArray[np.float64]]


def tum_line(t: float, x: float, y: float, theta: float) -> str:
    """One TUM line for a planar pose (for a live recording, one pose at a time)."""
    half = 0.5 * theta
    return f"{t!r} {x!r} {y!r} 0 0 0 {float(np.sin(half))!r} {float(np.cos(half))!r}"


def append_tum(handle: IO[str], t: float, pose: tuple[float, float, float]) -> None:
    """Append one pose to an open TUM file and flush it (nothing read is lost on a crash)."""
    handle.write(tum_line(t, *pose) + "\n")
    handle.flush()


class TrajectoryStream:
    """A trajectory written chunk by chunk to a binary handle, in one format.

    ``write(times, poses, columns)`` appends ``(M,)`` times [s] and ``(M, 3)`` poses (and, for
    CSV, the same extra columns every time); the header goes before the first chunk.
    """

    def __init__(
        self, handle: BinaryIO, fmt: str, *, method: str, extra: tuple[str, ...] = ()
    ) -> None:
        if fmt not in ("tum", "csv"):
            raise InputError(f"trajectory format must be tum or csv, got {fmt!r}")
        if fmt == "tum" and extra:
            raise InputError(
                f"a TUM trajectory has no room for the columns {', '.join(extra)}; write CSV"
            )
        for name in extra:
            if not _NAME.match(name) or name in CSV_HEADER:
                raise InputError(
                    f"extra trajectory column names must be identifiers other than "
                    f"{', '.join(CSV_HEADER)}, got {name!r}"
                )
        if len(set(extra)) != len(extra):
            raise InputError(f"extra trajectory columns must differ, got {', '.join(extra)}")
        self.handle = handle
        self.fmt = fmt
        self.method = method
        self.extra = extra
        self.lines = 0

    def write(
        self,
        times: NDArray[np.float64],
        poses: NDArray[np.float64],
        columns: Columns | None = None,
    ) -> None:
        """Append ``(M,)`` times and ``(M, 3)`` poses (and the extra columns, each ``(M,)``)."""
        columns = columns or {}
        if tuple(columns) != self.extra:
            raise InputError(
                f"trajectory columns must be {', '.join(self.extra) or 'none'}, "
                f"got {', '.join(columns) or 'none'}"
            )
        times = np.asarray(times, dtype=np.float64)
        poses = np.asarray(poses, dtype=np.float64)
        if poses.ndim != 2 or poses.shape[1] != 3 or times.shape != (len(poses),):
            raise InputError(
                f"a trajectory is (N,) times and (N, 3) poses, got {times.shape} and {poses.shape}"
            )
        if not math.isfinite(float(times.sum()) + float(poses.sum())):  # one pass each
            _check_finite(times, poses, self.lines)
        data: dict[str, Any] = {
            "t": times,
            "x": poses[:, 0],
            "y": poses[:, 1],
            "theta": poses[:, 2],
        }
        first = self.lines == 0
        if self.fmt == "tum":
            if first:
                self.handle.write(TUM_HEADER.encode() + b"\n")
            # The quaternion is computed in polars' streaming engine, a batch of rows at a
            # time beside the formatting of the batches before (libm's sin and cos, the
            # bits numpy gives); z, qx, qy are one literal "0 0 0" column.
            half = pl.col("theta") * 0.5
            quaternion = (half.sin().alias("qz"), half.cos().alias("qw"))
            plan = pl.LazyFrame(data).select("t", "x", "y", pl.lit("0 0 0"), *quaternion)
            plan.sink_csv(self.handle, separator=" ", include_header=False, quote_style="never")
        else:
            frame = pl.DataFrame(data).with_columns(method=pl.lit(self.method))
            for name, values in columns.items():
                values = np.asarray(values, dtype=np.float64)
                if values.shape != times.shape:
                    raise InputError(
                        f"trajectory column {name} must be ({len(times)},), got {values.shape}"
                    )
                frame = frame.with_columns(pl.Series(name, values))
            frame.write_csv(self.handle, include_header=first)
        self.lines += len(times)


def _check_finite(times: NDArray[np.float64], poses: NDArray[np.float64], before: int) -> None:
    """Refuse a time or pose that is NaN or infinite (written as ``nan``, no reader of TUM or
    CSV trajectories takes it), naming its row; ``before``: rows already written."""
    bad = ~(np.isfinite(times) & np.isfinite(poses).all(axis=1))
    if bad.any():  # else the sums overflowed: every value is finite
        k = int(np.flatnonzero(bad)[0])
        raise InputError(
            f"trajectory row {before + k} (t {float(times[k])!r}, pose {poses[k].tolist()}) is "
            "not finite; a written trajectory holds finite numbers only"
        )


def covariance_columns(covariances: NDArray[np.float64], n: int) -> dict[str, Any]:
    """``(N, 6)`` compact covariances as the columns :data:`COVARIANCE_HEADER`."""
    covariances = np.asarray(covariances, dtype=np.float64)
    if covariances.shape != (n, 6):
        raise InputError(
            f"covariances must be ({n}, 6) for {n} poses, got {np.shape(covariances)}"
        )
    return {name: covariances[:, k] for k, name in enumerate(COVARIANCE_HEADER)}


def trajectory_writer(
    fmt: str,
    times: NDArray[np.float64],
    poses: NDArray[np.float64],
    *,
    method: str,
    columns: Columns | None = None,
    covariances: NDArray[np.float64] | None = None,
) -> Callable[[BinaryIO], None]:
    """A function writing the trajectory to a binary handle (what
    :meth:`robosurvey.cli.outputs.Outputs.put` takes). ``fmt`` is ``tum`` or ``csv``;
    ``columns`` adds named ``(N,)`` float columns after the CSV's ``method``, and
    ``covariances`` ``(N, 6)`` the columns :data:`COVARIANCE_HEADER` before them."""
    if covariances is not None:
        if fmt == "tum":
            raise InputError("a TUM trajectory has no covariance columns; write CSV (.csv)")
        columns = {**covariance_columns(covariances, len(poses)), **(columns or {})}
    extra = tuple(columns or {})
    TrajectoryStream(io.BytesIO(), fmt, method=method, extra=extra)  # check names now

    def write(handle: BinaryIO) -> None:
        TrajectoryStream(handle, fmt, method=method, extra=extra).write(times, poses, columns)

    return write


def trajectory_text(
    fmt: str,
    times: NDArray[np.float64],
    poses: NDArray[np.float64],
    *,
    method: str,
    columns: Columns | None = None,
    covariances: NDArray[np.float64] | None = None,
) -> str:
    """A trajectory as text (see :func:`trajectory_writer`)."""
    buffer = io.BytesIO()
    trajectory_writer(fmt, times, poses, method=method, columns=columns, covariances=covariances)(
        buffer
    )
    return buffer.getvalue().decode()


def tum_text(times: NDArray[np.float64], poses: NDArray[np.float64]) -> str:
    """TUM text of ``(N,)`` times [s] and ``(N, 3)`` poses, with a header comment."""
    return trajectory_text("tum", times, poses, method="")


def trajectory_csv(
    times: NDArray[np.float64],
    poses: NDArray[np.float64],
    method: str,
    columns: Columns | None = None,
) -> str:
    """CSV text ``t,x,y,theta,method`` (seconds, metres, radians), the start pose first."""
    return trajectory_text("csv", times, poses, method=method, columns=columns)


def write_trajectory(
    path: str | Path,
    times: NDArray[np.float64],
    poses: NDArray[np.float64],
    *,
    method: str,
    columns: Columns | None = None,
) -> None:
    """Write a trajectory atomically as TUM (``.tum``, ``.txt``) or CSV (``.csv``), with any
    extra float ``columns`` (CSV only)."""
    suffix = Path(path).suffix.lower()
    if suffix not in TRAJECTORY_FORMATS:
        raise InputError(f"trajectory output must end in .tum, .txt or .csv, got {str(path)!r}")
    write = trajectory_writer(
        TRAJECTORY_FORMATS[suffix], times, poses, method=method, columns=columns
    )
    with atomic_open(path, "wb") as handle:  # straight into the file, no copy in memory
        write(cast(BinaryIO, handle))
