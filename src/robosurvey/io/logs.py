"""Encoder logs in: per-interval pulse counts from CSV.

A log has a header and the columns ``left,right`` (pulses per interval), optionally ``t``
(seconds at the end of each interval). Every malformed line is reported with its line number.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import LogFormatError

__all__ = ["CountsLog", "read_counts_csv"]


@dataclass(frozen=True, slots=True, kw_only=True)
class CountsLog:
    """Pulse counts per interval read from a log.

    ``left``/``right`` ``(N,)`` pulses; ``t`` ``(N,)`` the time at the end of each interval
    [s], or None when the log has no times.
    """

    left: NDArray[np.int64]
    right: NDArray[np.int64]
    t: NDArray[np.float64] | None


def read_counts_csv(path: str | Path) -> CountsLog:
    """Read a ``left,right[,t]`` CSV log.

    Raises
    ------
    LogFormatError
        The file is unreadable, lacks the columns, or a line is not numbers (naming the line).
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise LogFormatError(f"cannot read log {str(path)!r}: {err.strerror}") from err
    rows = csv.reader(io.StringIO(text))
    header = [h.strip() for h in next(rows, [])]
    if "left" not in header or "right" not in header:
        raise LogFormatError(
            f"{path}: line 1: expected columns left,right (and optionally t), found "
            f"{','.join(header) or 'nothing'}",
            line=1,
        )
    i_left, i_right = header.index("left"), header.index("right")
    i_t = header.index("t") if "t" in header else None
    left, right, times = [], [], []
    for line, fields in enumerate(rows, start=2):
        if not fields or all(not f.strip() for f in fields):
            continue
        if len(fields) != len(header):
            raise LogFormatError(
                f"{path}: line {line}: expected {len(header)} columns, got {len(fields)}",
                line=line,
            )
        try:
            left.append(int(fields[i_left]))
            right.append(int(fields[i_right]))
            if i_t is not None:
                times.append(float(fields[i_t]))
        except ValueError:
            raise LogFormatError(
                f"{path}: line {line}: expected integer counts, got {','.join(fields)!r}",
                line=line,
            ) from None
    if not left:
        raise LogFormatError(f"{path}: no counts after the header")
    return CountsLog(
        left=np.array(left, dtype=np.int64),
        right=np.array(right, dtype=np.int64),
        t=np.array(times) if i_t is not None else None,
    )
