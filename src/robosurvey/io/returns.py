"""Hand-measured UMBmark return-position errors: ``direction,x_error_m,y_error_m`` CSV."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import LogFormatError
from robosurvey.io.text import csv_rows, file_float, read_user_text, shown

__all__ = ["read_return_errors"]

_COLUMNS = ("direction", "x_error_m", "y_error_m")
_DIRECTIONS = {
    "cw": "cw",
    "clockwise": "cw",
    "ccw": "ccw",
    "counterclockwise": "ccw",
    "counter-clockwise": "ccw",
}


def read_return_errors(path: str | Path) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Read one row per run: its direction (``cw``/``ccw``) and its return-position error
    ``true - odometry`` in metres. Returns the clockwise and counter-clockwise ``(n, 2)``.

    Raises
    ------
    LogFormatError
        Missing columns, an unknown direction or a value that is not a number, naming the line.
    """
    text = read_user_text(path, what="return-error file")
    rows = csv_rows(text)
    first, names = rows[0] if rows else (1, [])
    header = [h.strip() for h in names]
    if any(c not in header for c in _COLUMNS):
        raise LogFormatError(
            f"{path}: line {first}: expected columns {','.join(_COLUMNS)}, found "
            f"{shown(','.join(header)) or 'nothing'}",
            line=first,
        )
    index = [header.index(c) for c in _COLUMNS]
    runs: dict[str, list[tuple[float, float]]] = {"cw": [], "ccw": []}
    for line, fields in rows[1:]:
        if len(fields) < len(header):
            raise LogFormatError(
                f"{path}: line {line}: expected {len(header)} columns, got {len(fields)}",
                line=line,
            )
        direction = fields[index[0]].strip().lower()
        if direction not in _DIRECTIONS:
            raise LogFormatError(
                f"{path}: line {line}: unknown direction {fields[index[0]]!r}; use cw or ccw",
                line=line,
            )
        try:
            x, y = file_float(fields[index[1]].strip()), file_float(fields[index[2]].strip())
        except ValueError:
            raise LogFormatError(
                f"{path}: line {line}: the errors must be plain numbers in metres (0.012, "
                f"-1.5e-2), got {shown(fields[index[1]].strip())}, "
                f"{shown(fields[index[2]].strip())}",
                line=line,
            ) from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise LogFormatError(
                f"{path}: line {line}: the errors must be finite numbers (metres), got "
                f"{fields[index[1]].strip()}, {fields[index[2]].strip()}",
                line=line,
            )
        runs[_DIRECTIONS[direction]].append((x, y))
    if not runs["cw"] and not runs["ccw"]:
        raise LogFormatError(f"{path}: no runs after the header")
    return (
        np.array(runs["cw"], dtype=np.float64).reshape(-1, 2),
        np.array(runs["ccw"], dtype=np.float64).reshape(-1, 2),
    )
