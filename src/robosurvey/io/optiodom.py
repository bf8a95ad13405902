"""The OptiOdom data format (Sousa et al. 2022): runs of a robot with motion-capture truth.

A data set is a metadata file ``<id>_metadata.csv`` and run files ``<id>_run-NN.csv`` beside
it. The metadata rows are ``key,value[,value...]``: ``ngear`` (gear ratio), ``encRes``
(encoder counts per motor revolution), ``Li`` (wheelbase, m), ``Di`` (wheel diameters, m,
the RIGHT wheel first: OptiOdom's MATLAB code reads ``Di(1)`` as the right wheel), ``N``
(runs), ``L`` (square side, m; empty for other paths). A run file has no header; its columns
are time (s), x, y (m) and theta (rad) of the ground truth, then the ticks of the RIGHT wheel
and of the LEFT wheel counted in the cycle ending at that row.

The path type (``square``, ``circular``, ``free``, ``ivanjko``) is the data set folder's name
before its id: ``square-230620202317`` as shipped with robosurvey, or ``square/230620202317``
as in the OptiOdom repository.

Runs of several data sets are pooled when their robots agree: the same gear ratio, encoder
resolution, wheelbase and wheel diameters (:func:`read_optiodom`).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import InputError, LogFormatError
from robosurvey.io.text import csv_rows, file_float, read_user_text
from robosurvey.odometry.runs import TruthRun
from robosurvey.robot import RobotSpec

__all__ = [
    "PATH_TYPES",
    "OptiodomMetadata",
    "common_side",
    "find_metadata",
    "path_type",
    "read_metadata",
    "read_optiodom",
    "read_run",
]

PATH_TYPES: Final[tuple[str, ...]] = ("square", "circular", "free", "ivanjko")
"""The path types of OptiOdom's differential-drive data sets."""


@dataclass(frozen=True, slots=True, kw_only=True)
class OptiodomMetadata:
    """The robot and test of an OptiOdom data set.

    ``wheel_diameters`` are (left, right) [m], whatever order the file lists them in.
    """

    gear_ratio: float
    encoder_counts: float
    wheelbase: float
    wheel_diameters: tuple[float, float]
    side: float | None
    data_set: str = ""

    @property
    def ticks_per_revolution(self) -> float:
        """Encoder ticks per wheel revolution (gear ratio times counts per motor turn)."""
        return self.gear_ratio * self.encoder_counts


def find_metadata(run_path: Path) -> Path:
    """The ``<id>_metadata.csv`` beside a ``<id>_run-NN.csv`` file."""
    stem = run_path.name
    prefix = stem.split("_run-")[0] if "_run-" in stem else None
    if prefix is None:
        raise LogFormatError(f"{run_path}: an OptiOdom run file is named <id>_run-NN.csv")
    meta = run_path.with_name(f"{prefix}_metadata.csv")
    if not meta.exists():
        raise LogFormatError(f"{run_path}: its metadata file {meta.name} is not beside it")
    return meta


def read_metadata(path: Path) -> OptiodomMetadata:
    """Read an OptiOdom metadata file."""
    cells: dict[str, tuple[int, list[str]]] = {}
    for line, row in csv_rows(read_user_text(path, what="OptiOdom metadata")):
        if row[0].strip():
            cells[row[0].strip()] = (line, [c for c in row[1:] if c.strip()])

    def numbers(key: str) -> list[float]:
        if key not in cells or not cells[key][1]:
            raise LogFormatError(f"{path}: missing metadata {key!r}")
        line, values = cells[key]
        try:
            return [file_float(v) for v in values]
        except ValueError:
            raise LogFormatError(
                f"{path}: line {line}: {key} must be numbers, got {','.join(values)!r}", line=line
            ) from None

    diameters = numbers("Di")  # right wheel first, as OptiOdom's code reads Di(1)
    side = numbers("L")[0] if cells.get("L", (0, []))[1] else None
    meta = OptiodomMetadata(
        gear_ratio=numbers("ngear")[0],
        encoder_counts=numbers("encRes")[0],
        wheelbase=numbers("Li")[0],
        wheel_diameters=(diameters[-1], diameters[0]),
        side=side,
        data_set=path.parent.name,
    )
    checks = (
        ("ngear", meta.gear_ratio),
        ("encRes", meta.encoder_counts),
        ("Li", meta.wheelbase),
        ("Di", min(diameters)),
        ("L", side if side is not None else 1.0),
    )
    for key, value in checks:
        if not (math.isfinite(value) and value > 0):
            raise LogFormatError(f"{path}: metadata {key} must be positive, got {value!r}")
    return meta


def path_type(run_path: Path) -> str:
    """The path type of a run from its data set's folder (``square-<id>`` or ``square/<id>``);
    ``""`` when the folders do not say."""
    folder = run_path.parent
    for name in (folder.name.split("-")[0], folder.parent.name):
        if name in PATH_TYPES:
            return name
    return ""


def read_run(path: Path, meta: OptiodomMetadata | None = None) -> TruthRun:
    """Read one run file; a malformed line is an error naming it.

    ``meta`` (the run's data set) labels the run with its data set, path type and side.
    """
    text = read_user_text(path, what="OptiOdom run")
    rows, numbers = [], []
    for line, fields in csv_rows(text):
        if len(fields) != 6:
            raise LogFormatError(
                f"{path}: line {line}: expected 6 columns, got {len(fields)}", line=line
            )
        try:
            rows.append([file_float(f) for f in fields])
        except ValueError:
            raise LogFormatError(f"{path}: line {line}: not all numbers", line=line) from None
        numbers.append(line)
    if len(rows) < 2:
        raise LogFormatError(f"{path}: fewer than two rows")
    data = np.array(rows)
    lines = np.array(numbers)

    def fail(bad: NDArray[np.bool_], message: str) -> LogFormatError:
        line = int(lines[np.flatnonzero(bad)[0]])
        return LogFormatError(f"{path}: line {line}: {message}", line=line)

    if not np.all(np.isfinite(data)):
        raise fail(~np.all(np.isfinite(data), axis=1), "values must be finite")
    ticks = data[1:, [5, 4]]  # files hold (right, left); robosurvey uses (left, right)
    if np.any(ticks != np.round(ticks)):
        raise fail(
            np.r_[False, np.any(ticks != np.round(ticks), axis=1)], "tick counts must be integers"
        )
    if np.any(np.abs(ticks) > 2**53):  # beyond it a float is no longer an exact count
        raise fail(
            np.r_[False, np.any(np.abs(ticks) > 2**53, axis=1)],
            "tick counts must be within +-2**53",
        )
    steps = np.diff(data[:, 0])
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise fail(
            np.arange(len(data)) == k + 1,
            f"the time {data[k + 1, 0]:.15g} s is not after the line before's {data[k, 0]:.15g} s",
        )
    return TruthRun(
        name=path.stem,
        times=data[:, 0],
        truth=data[:, 1:4],
        ticks=ticks.astype(np.int64),
        data_set=meta.data_set if meta is not None else path.parent.name,
        path_type=path_type(path),
        side=meta.side if meta is not None else None,
    )


_ROBOT_KEYS: Final = (
    ("gear_ratio", "gear ratio ngear"),
    ("encoder_counts", "encoder resolution encRes"),
    ("wheelbase", "wheelbase Li"),
    ("wheel_diameters", "wheel diameters Di"),
)


def _common_robot(metas: list[OptiodomMetadata]) -> OptiodomMetadata:
    """The robot all data sets share; an error naming the first parameter that differs."""
    first = metas[0]
    for other in metas[1:]:
        for attr, label in _ROBOT_KEYS:
            if getattr(other, attr) != getattr(first, attr):
                raise LogFormatError(
                    f"the runs belong to different robots: {label} is "
                    f"{getattr(first, attr)} in {first.data_set} and {getattr(other, attr)} "
                    f"in {other.data_set}; calibrate them separately"
                )
    return first


def common_side(runs: list[TruthRun]) -> float | None:
    """The square side shared by the runs (None when none has one).

    Raises
    ------
    InputError
        Runs of data sets with different sides: UMBmark's formulas take one side.
    """
    sides = {run.side for run in runs if run.side is not None}
    if len(sides) > 1:
        by_side = {run.side: run.data_set for run in runs if run.side is not None}
        listed = ", ".join(f"{side:g} m in {name}" for side, name in sorted(by_side.items()))
        raise InputError(
            f"the runs are squares of different sides ({listed}); UMBmark takes one side: "
            "give runs of one side, or calibrate them together with 'calibrate lsq'"
        )
    return sides.pop() if sides else None


def _check_distinct(paths: list[Path], runs: list[TruthRun]) -> None:
    """Two recordings are never the same to the last bit: such runs are one run copied."""
    by_content: dict[bytes, Path] = {}
    for path, run in zip(paths, runs, strict=True):
        key = run.times.tobytes() + run.truth.tobytes() + run.ticks.tobytes()
        first = by_content.setdefault(key, path)
        if first != path:
            raise InputError(
                f"{path} holds the same run as {first} (every time, pose and tick): a copy "
                "would count one run twice; give each run once"
            )


def read_optiodom(
    paths: list[Path], *, robot: RobotSpec | None = None
) -> tuple[RobotSpec, float | None, list[TruthRun]]:
    """Read runs and the metadata beside them, pooling runs of several data sets.

    Returns the robot (from the metadata, or ``robot`` when given), the square side the data
    sets share (None when none states one, or when they state different ones: each run keeps
    its own in :attr:`TruthRun.side`) and the runs, each labelled with its data set and path
    type. The spec's ``wheel_speed``, which the data sets do not state, is the fastest wheel
    speed recorded (a nominal figure for planning turns, not a limit on what the encoders
    may count); its interval the median cycle.

    Raises
    ------
    LogFormatError
        No runs, a run without its metadata, an unreadable file, or data sets of robots that
        differ (the message names the parameter and both values).
    """
    if not paths:
        raise LogFormatError("no run files given")
    seen: set[str] = set()
    for path in paths:
        real = os.path.realpath(path)  # never raises, even on a symbolic-link loop
        if real in seen:
            raise InputError(f"{path} is given twice; give each run once")
        seen.add(real)
    metas_by_file = {m: read_metadata(m) for m in sorted({find_metadata(p) for p in paths})}
    meta = _common_robot(list(metas_by_file.values()))
    runs = [read_run(p, metas_by_file[find_metadata(p)]) for p in paths]
    _check_distinct(paths, runs)
    sides = {run.side for run in runs if run.side is not None}
    side = sides.pop() if len(sides) == 1 else None
    if robot is None:
        interval = float(np.median(np.concatenate([np.diff(r.times) for r in runs])))
        per_tick = 2 * math.pi / meta.ticks_per_revolution  # wheel radians per tick
        fastest = max(max(float(np.abs(r.ticks).max()) for r in runs), 1.0)
        diameter = 0.5 * (meta.wheel_diameters[0] + meta.wheel_diameters[1])
        robot = RobotSpec(
            name="optiodom",
            resolution=math.pi * diameter / meta.ticks_per_revolution,
            wheel_separation=meta.wheelbase,
            wheel_diameter=diameter,
            wheel_speed=fastest * per_tick / interval,
            interval=interval,
            encoder="quadrature",
            left_scale=meta.wheel_diameters[0] / diameter,
            right_scale=meta.wheel_diameters[1] / diameter,
        )
    return robot, side, runs
