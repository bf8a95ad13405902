"""The OptiOdom data format (Sousa et al. 2022): square-path runs with motion-capture truth.

A data set is a metadata file ``<id>_metadata.csv`` and run files ``<id>_run-NN.csv`` beside
it. The metadata rows are ``key,value[,value...]``: ``ngear`` (gear ratio), ``encRes``
(encoder counts per motor revolution), ``Li`` (wheelbase, m), ``Di`` (wheel diameters, m),
``N`` (runs), ``L`` (square side, m). A run file has no header; its columns are time (s),
x, y (m) and theta (rad) of the ground truth, then the ticks of the RIGHT wheel and of the
LEFT wheel counted in the cycle ending at that row.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robosurvey.errors import LogFormatError
from robosurvey.io.text import read_user_text
from robosurvey.odometry.runs import TruthRun
from robosurvey.robot import RobotSpec

__all__ = ["OptiodomMetadata", "find_metadata", "read_optiodom", "read_run"]


@dataclass(frozen=True, slots=True, kw_only=True)
class OptiodomMetadata:
    """The robot and test of an OptiOdom data set."""

    gear_ratio: float
    encoder_counts: float
    wheelbase: float
    wheel_diameters: tuple[float, float]
    side: float | None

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
    rows = list(csv.reader(read_user_text(path, what="OptiOdom metadata").splitlines()))
    cells: dict[str, tuple[int, list[str]]] = {}
    for line, row in enumerate(rows, start=1):
        if row and row[0].strip():
            cells[row[0].strip()] = (line, [c for c in row[1:] if c.strip()])

    def numbers(key: str) -> list[float]:
        if key not in cells or not cells[key][1]:
            raise LogFormatError(f"{path}: missing metadata {key!r}")
        line, values = cells[key]
        try:
            return [float(v) for v in values]
        except ValueError:
            raise LogFormatError(
                f"{path}: line {line}: {key} must be numbers, got {','.join(values)!r}", line=line
            ) from None

    diameters = numbers("Di")
    return OptiodomMetadata(
        gear_ratio=numbers("ngear")[0],
        encoder_counts=numbers("encRes")[0],
        wheelbase=numbers("Li")[0],
        wheel_diameters=(diameters[0], diameters[-1]),
        side=numbers("L")[0] if cells.get("L", (0, []))[1] else None,
    )


def read_run(path: Path) -> TruthRun:
    """Read one run file; a malformed line is an error naming it."""
    text = read_user_text(path, what="OptiOdom run")
    rows = []
    for line, fields in enumerate(csv.reader(text.splitlines()), start=1):
        if not fields:
            continue
        if len(fields) != 6:
            raise LogFormatError(
                f"{path}: line {line}: expected 6 columns, got {len(fields)}", line=line
            )
        try:
            rows.append([float(f) for f in fields])
        except ValueError:
            raise LogFormatError(f"{path}: line {line}: not all numbers", line=line) from None
    if len(rows) < 2:
        raise LogFormatError(f"{path}: fewer than two rows")
    data = np.array(rows)
    ticks = data[1:, [5, 4]]  # files hold (right, left); robosurvey uses (left, right)
    if np.any(ticks != np.round(ticks)):
        raise LogFormatError(f"{path}: tick counts must be integers")
    return TruthRun(
        name=path.stem, times=data[:, 0], truth=data[:, 1:4], ticks=ticks.astype(np.int64)
    )


def read_optiodom(
    paths: list[Path], *, robot: RobotSpec | None = None
) -> tuple[RobotSpec, float | None, list[TruthRun]]:
    """Read runs and the metadata beside them.

    Returns the robot (from the metadata, or ``robot`` when given), the square side from the
    metadata (None when it has none) and the runs. The spec's wheel speed, which the data set
    does not state, is the fastest wheel speed recorded; its interval the median cycle.
    """
    if not paths:
        raise LogFormatError("no run files given")
    meta_paths = {find_metadata(p) for p in paths}
    if len(meta_paths) > 1:
        raise LogFormatError(
            "the runs belong to different data sets: "
            + ", ".join(sorted(m.name for m in meta_paths))
        )
    meta = read_metadata(meta_paths.pop())
    runs = [read_run(p) for p in paths]
    if robot is None:
        interval = float(np.median(np.concatenate([np.diff(r.times) for r in runs])))
        per_tick = 2 * math.pi / meta.ticks_per_revolution  # wheel radians per tick
        fastest = max(float(np.abs(r.ticks).max()) for r in runs) * per_tick / interval
        diameter = 0.5 * (meta.wheel_diameters[0] + meta.wheel_diameters[1])
        robot = RobotSpec(
            name="optiodom",
            resolution=math.pi * diameter / meta.ticks_per_revolution,
            wheel_separation=meta.wheelbase,
            wheel_diameter=diameter,
            wheel_speed=fastest,
            interval=interval,
            encoder="quadrature",
            left_scale=meta.wheel_diameters[0] / diameter,
            right_scale=meta.wheel_diameters[1] / diameter,
        )
    return robot, meta.side, runs
