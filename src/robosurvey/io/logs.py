"""Encoder logs in: CSV or whitespace-separated text, per-interval or cumulative counts.

A log has a header line naming its columns; ``#`` starts a comment line. The columns are:

- a timestamp, ``t`` (seconds) or ``stamp_ns`` (integer nanoseconds), optional;
- either per-interval counts ``left,right`` (pulses counted since the previous line) or
  cumulative counter readings ``left_total,right_total`` as a microcontroller prints them.

Other names are mapped with ``columns={"t": "time", "left": "enc_l", ...}``. Cumulative
counters wrap: with ``counter="u16"`` (or ``i16``, ``u32``, ``i32``) each step is unwrapped by
the shortest difference. Problems are reported with their line numbers, not guessed away:

- a line with the wrong number of columns, a value that is not a (finite, for counts integer)
  number, a time that goes backwards: the line is skipped and reported;
- a count larger than the robot can make in the interval (from its wheel speed): the
  interval is reported and not integrated;
- a pause longer than ``max_gap``: reported, and integrated (the counters kept counting).

``strict=True`` turns the first problem into an error. Reading is vectorised: line structure
with numpy, numbers with pandas' C parser; a 10-million-line log reads at several million
lines a second (``benchmarks/logs.py``).
"""

from __future__ import annotations

import io
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final, Literal

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from robosurvey.errors import LogFormatError
from robosurvey.io.text import read_user_bytes
from robosurvey.robot import RobotSpec

__all__ = [
    "COUNTERS",
    "CounterKind",
    "CounterStream",
    "EncoderLog",
    "LogIssue",
    "parse_columns",
    "read_counts_csv",
    "read_encoder_log",
]

CounterKind = Literal["u16", "i16", "u32", "i32"]
COUNTERS: Final[dict[str, tuple[int, int]]] = {  # kind -> (bits, lowest value)
    "u16": (16, 0),
    "i16": (16, -(2**15)),
    "u32": (32, 0),
    "i32": (32, -(2**31)),
}
ROLES: Final = ("t", "stamp_ns", "left", "right", "left_total", "right_total")
IssueKind = Literal["columns", "number", "time", "jump", "gap"]
JUMP_MARGIN: Final = 1.5
"""A count above 1.5 times the most the wheel speed allows in the interval (plus two pulses of
quantization) is a jump."""


@dataclass(frozen=True, slots=True, kw_only=True)
class LogIssue:
    """One problem in a log: its 1-based line, its kind and a sentence about it."""

    line: int
    kind: str
    message: str

    def __str__(self) -> str:
        return f"line {self.line}: {self.message}"


@dataclass(frozen=True, slots=True, kw_only=True)
class EncoderLog:
    """Pulse counts per interval read from a log.

    Attributes
    ----------
    left, right
        ``(N,)`` pulses per interval (unwrapped differences of cumulative counters).
    times
        ``(N + 1,)`` time at the start of the first interval and at the end of each [s], or
        None when the log has no timestamps. For per-interval logs the first is one median
        interval before the first line.
    lines
        ``(N,)`` the line that ends each interval.
    issues
        Everything reported, in line order.
    cumulative
        Whether the log held counter readings (True) or per-interval counts.
    """

    left: NDArray[np.int64]
    right: NDArray[np.int64]
    times: NDArray[np.float64] | None
    lines: NDArray[np.int64]
    issues: tuple[LogIssue, ...] = field(default=())
    cumulative: bool = False

    @property
    def skipped(self) -> int:
        """Lines skipped (wrong columns, not numbers, time going backwards)."""
        return sum(i.kind in ("columns", "number", "time") for i in self.issues)

    def summary(self) -> str:
        """One line: readings, and how many of each kind of issue."""
        kinds = Counter(i.kind for i in self.issues)
        names = {
            "columns": "wrong column count",
            "number": "not a number",
            "time": "time going backwards",
            "jump": "impossible jump (not integrated)",
            "gap": "gap",
        }
        parts = [f"{kinds[k]} {names[k]}" for k in names if kinds[k]]
        return f"{len(self.left)} intervals read" + (f"; {', '.join(parts)}" if parts else "")


def parse_columns(text: str) -> dict[str, str]:
    """Read ``--columns t=time,left=enc_l,right=enc_r`` into ``{role: column name}``.

    >>> parse_columns("t=time, left_total=L")
    {'t': 'time', 'left_total': 'L'}
    """
    mapping = {}
    for item in text.split(","):
        if not item.strip():
            continue
        role, sep, name = item.partition("=")
        role, name = role.strip(), name.strip()
        if not sep or not name:
            raise LogFormatError(f"--columns entries look like role=name, got {item.strip()!r}")
        if role not in ROLES:
            raise LogFormatError(f"unknown column role {role!r}; roles are {', '.join(ROLES)}")
        mapping[role] = name
    return mapping


_CHUNK_BYTES: Final = 1 << 25  # 32 MiB of the file at a time


@dataclass
class _Scan:
    """The rows of a log that have the right number of columns, by role, with their lines."""

    lines: list[NDArray[np.int64]] = field(default_factory=list)
    values: dict[str, list[NDArray[Any]]] = field(default_factory=dict)
    issues: list[LogIssue] = field(default_factory=list)


_LARGEST_COUNT: Final = 2.0**53
"""Counts and counter readings must be whole numbers below this in magnitude."""


def _header(data: bytes, path: str | Path) -> tuple[int, int, str]:
    """The header line: its 1-based number, the offset after it, its text."""
    offset, number = 0, 0
    while offset < len(data):
        end = data.find(b"\n", offset)
        end = len(data) if end < 0 else end
        number += 1
        raw = data[offset:end]
        if b"\0" in raw:
            raise LogFormatError(
                f"{path}: line {number}: holds a NUL byte; is it a binary file?", line=number
            )
        try:
            text = raw.decode("utf-8").strip()
        except UnicodeDecodeError as err:
            raise LogFormatError(
                f"{path}: line {number}: byte 0x{raw[err.start]:02x} is not UTF-8 text; "
                "is it a binary file?",
                line=number,
            ) from None
        if text and not text.startswith("#"):
            return number, end + 1, text
        offset = end + 1
    raise LogFormatError(f"{path}: empty log, expected a header line naming the columns")


def _scan_chunk(
    chunk: bytes,
    first_line: int,
    names: list[str],
    whitespace: bool,
    roles: Mapping[str, str],
    scan: _Scan,
) -> int:
    """Find the lines of ``chunk`` (which ends with a newline) with the right number of fields,
    parse them with pandas, and add their values and line numbers to ``scan``.

    A chunk whose every line is a good reading (the usual case) is parsed in one go; any
    surprise (a parser error, a missing value, a blank or comment line) sends it through the
    line-by-line structure check, which finds and reports the lines at fault."""
    count = chunk.count(b"\n")
    frame = _read_frame(chunk, names, whitespace, roles, strict_rows=True)
    if frame is not None and len(frame) == count and not frame.isna().to_numpy().any():
        _add_frame(scan, frame, first_line + np.arange(count), roles)
        return count
    buf = np.frombuffer(chunk, dtype=np.uint8)
    newline = buf == 10
    if whitespace:
        blank = newline | (buf == 32) | (buf == 9) | (buf == 13)
        marks = ~blank
        marks[1:] &= blank[:-1]  # the first character of each field
    else:
        marks = buf == 44  # commas
    events = np.flatnonzero(marks | newline)
    is_newline = newline[events]
    ends = events[is_newline]  # newline positions, one per line
    per_line = np.diff(np.concatenate([[-1], np.flatnonzero(is_newline)])) - 1
    starts = np.concatenate([[0], ends[:-1] + 1])
    fields = per_line if whitespace else per_line + 1
    length = ends - starts
    first = buf[np.minimum(starts, len(buf) - 1)]
    comment = (length > 0) & (first == 35)
    good = (fields == len(names)) & (length > 0) & ~comment
    lines = first_line + np.arange(len(ends))
    for i in np.flatnonzero(~good & ~comment):  # rare: wrong column count, or blank
        text = chunk[starts[i] : ends[i]].strip()
        if text and not text.startswith(b"#"):
            scan.issues.append(
                LogIssue(
                    line=int(lines[i]),
                    kind="columns",
                    message=f"expected {len(names)} columns, got {int(fields[i])}",
                )
            )
    rows = np.flatnonzero(good)
    if rows.size == 0:
        return count
    if rows.size == len(ends):
        body = chunk
    else:  # join the runs of consecutive good lines
        breaks = np.flatnonzero(np.diff(rows) != 1)
        run_starts = np.concatenate([[rows[0]], rows[breaks + 1]])
        run_ends = np.concatenate([rows[breaks], [rows[-1]]])
        body = b"".join(
            chunk[starts[a] : ends[b] + 1] for a, b in zip(run_starts, run_ends, strict=True)
        )
    frame = _read_frame(body, names, whitespace, roles, strict_rows=False)
    assert frame is not None
    if len(frame) != rows.size:  # pragma: no cover - the line structure guarantees it
        raise LogFormatError("internal error: parsed rows do not match the lines")
    _add_frame(scan, frame, lines[rows], roles)
    return count


def _read_frame(
    body: bytes, names: list[str], whitespace: bool, roles: Mapping[str, str], *, strict_rows: bool
) -> pd.DataFrame | None:
    """Parse lines with pandas' C reader: typed as numbers when every value is one, else as
    found. With ``strict_rows``, None when a line does not parse (the caller looks closer)."""
    options: dict[str, Any] = {
        "sep": r"\s+" if whitespace else ",",
        "header": None,
        "names": names,
        "engine": "c",
        "skip_blank_lines": False,
        "skipinitialspace": True,
        "usecols": list(roles.values()),
    }
    typed = {name: np.int64 if role == "stamp_ns" else np.float64 for role, name in roles.items()}
    try:
        return pd.read_csv(io.BytesIO(body), dtype=typed, **options)
    except (ValueError, OverflowError, pd.errors.ParserError):
        if strict_rows:
            return None
    return pd.read_csv(io.BytesIO(body), **options)


def _add_frame(
    scan: _Scan, frame: pd.DataFrame, lines: NDArray[np.int64], roles: Mapping[str, str]
) -> None:
    scan.lines.append(lines)
    for role, name in roles.items():
        column = frame[name]
        if role == "stamp_ns" and column.dtype.kind in "iu":
            scan.values.setdefault(role, []).append(column.to_numpy(dtype=np.int64))
        else:
            scan.values.setdefault(role, []).append(
                pd.to_numeric(column, errors="coerce").to_numpy(dtype=np.float64)
            )


def read_encoder_log(
    path: str | Path,
    *,
    columns: Mapping[str, str] | None = None,
    counter: str | None = None,
    spec: RobotSpec | None = None,
    strict: bool = False,
    max_gap: float | None = None,
) -> EncoderLog:
    """Read an encoder log (see the module's description).

    Parameters
    ----------
    path
        The log file; CSV when its header has commas, else whitespace-separated.
    columns
        Role to column name, for logs whose columns are not named ``t``, ``stamp_ns``,
        ``left``, ``right``, ``left_total`` or ``right_total``.
    counter
        Width and sign of cumulative counters (``u16``, ``i16``, ``u32``, ``i32``); None for
        counters that do not wrap.
    spec
        The robot, to recognise counts it cannot make in an interval; None to skip that check.
    strict
        Raise at the first problem instead of reporting and skipping.
    max_gap
        Report pauses longer than this [s] (default: five median intervals).

    Raises
    ------
    LogFormatError
        The file cannot be read, lacks the columns asked for, holds counter values outside
        ``counter``'s range, or (with ``strict``) has any problem; the message names the line.
    """
    if counter is not None and counter not in COUNTERS:
        raise LogFormatError(f"counter must be one of {', '.join(COUNTERS)}, got {counter!r}")
    data = read_user_bytes(path, what="log")
    header_line, offset, header_text = _header(data, path)
    whitespace = "," not in header_text
    names = header_text.split() if whitespace else [h.strip() for h in header_text.split(",")]
    roles = _roles(names, columns or {}, path)
    scan = _Scan()
    line = header_line + 1
    while offset < len(data):
        cut = data.rfind(b"\n", offset, offset + _CHUNK_BYTES)
        end = len(data) if offset + _CHUNK_BYTES >= len(data) or cut < 0 else cut + 1
        chunk = data[offset:end]
        if not chunk.endswith(b"\n"):
            chunk += b"\n"
        line += _scan_chunk(chunk, line, names, whitespace, roles, scan)
        offset = end
    issues = scan.issues
    if not scan.lines:
        raise LogFormatError(f"{path}: no usable readings" + (f" ({issues[0]})" if issues else ""))
    kept_lines = np.concatenate(scan.lines)
    table = {role: np.concatenate(parts) for role, parts in scan.values.items()}
    bad = np.zeros(len(kept_lines), dtype=bool)
    for role, values in table.items():
        if role == "stamp_ns" and values.dtype.kind in "iu":
            continue
        with np.errstate(invalid="ignore"):
            wrong = ~np.isfinite(values)
            if role != "t":
                wrong |= values != np.round(values)
            if role not in ("t", "stamp_ns"):
                # counts are whole numbers that a float holds exactly (|n| < 2**53): larger
                # ones are not counter readings, and would wrap when cast to integers
                wrong |= np.abs(values) >= _LARGEST_COUNT
        bad |= wrong
    for n in kept_lines[bad]:
        issues.append(
            LogIssue(
                line=int(n),
                kind="number",
                message="a value is not a number (or not a whole count below 2**53)",
            )
        )
    keep = ~bad
    lines = kept_lines[keep]
    times = None
    if "stamp_ns" in roles:
        times = _stamp_seconds(table["stamp_ns"][keep])
    elif "t" in roles:
        times = table["t"][keep]
    keep_idx = np.flatnonzero(keep)
    if times is not None and len(times):
        backwards = times < np.concatenate([[-np.inf], np.maximum.accumulate(times)[:-1]])
        for n in lines[backwards]:
            issues.append(LogIssue(line=int(n), kind="time", message="the time goes backwards"))
        times, lines, keep_idx = times[~backwards], lines[~backwards], keep_idx[~backwards]
    cumulative = "left_total" in roles
    if cumulative:
        raw_left = table["left_total"][keep_idx].astype(np.int64)
        raw_right = table["right_total"][keep_idx].astype(np.int64)
        for raw in (raw_left, raw_right):
            _check_counter_range(raw, lines, counter, path)
        left, right = _unwrap(raw_left, counter), _unwrap(raw_right, counter)
        interval_lines = lines[1:]
        interval_times = times
    else:
        left = table["left"][keep_idx].astype(np.int64)
        right = table["right"][keep_idx].astype(np.int64)
        interval_lines = lines
        interval_times = None
        if times is not None and len(times):
            step = (
                float(np.median(np.diff(times)))
                if len(times) > 1
                else (spec.interval if spec is not None else 0.0)
            )
            interval_times = np.concatenate([[times[0] - step], times])
    issues += _jumps_and_gaps(left, right, interval_times, interval_lines, spec, max_gap)
    issues.sort(key=lambda i: i.line)
    if strict:
        serious = next((i for i in issues if i.kind != "gap"), None)
        if serious is not None:
            raise LogFormatError(f"{path}: {serious}", line=serious.line)
    jumped = {i.line for i in issues if i.kind == "jump"}
    if jumped:
        mask = np.isin(interval_lines, list(jumped))
        left, right = np.where(mask, 0, left), np.where(mask, 0, right)
    if len(left) == 0:
        raise LogFormatError(f"{path}: no usable readings" + (f" ({issues[0]})" if issues else ""))
    return EncoderLog(
        left=left,
        right=right,
        times=interval_times,
        lines=interval_lines,
        issues=tuple(issues),
        cumulative=cumulative,
    )


def _roles(names: list[str], columns: Mapping[str, str], path: str | Path) -> dict[str, str]:
    """Which column plays which role; the error lists what was expected and what was found."""
    found = ", ".join(names)
    if len(found) > 80:
        found = found[:77] + "..."
    for role, name in columns.items():
        if name not in names:
            raise LogFormatError(
                f"{path}: line 1: column {name!r} (for {role}) not found; the log has {found}",
                line=1,
            )
    lookup = {role: columns.get(role, role) for role in ROLES}
    roles = {role: name for role, name in lookup.items() if name in names}
    if {"left", "right"} <= roles.keys():
        roles.pop("left_total", None)
        roles.pop("right_total", None)
    elif {"left_total", "right_total"} <= roles.keys():
        roles.pop("left", None)
        roles.pop("right", None)
    else:
        raise LogFormatError(
            f"{path}: line 1: expected columns left,right (per interval) or "
            f"left_total,right_total (counters), found {found}",
            line=1,
        )
    if "stamp_ns" in roles:
        roles.pop("t", None)
    return roles


def _stamp_seconds(stamps: NDArray[Any]) -> NDArray[np.float64]:
    as_int = np.asarray(stamps, dtype=np.float64)
    if as_int.size == 0:
        return as_int
    exact = np.asarray(stamps).astype(np.int64)
    seconds: NDArray[np.float64] = (exact // 1_000_000_000).astype(np.float64) + (
        exact % 1_000_000_000
    ) * 1e-9
    return seconds


def _check_counter_range(
    raw: NDArray[np.int64], lines: NDArray[np.int64], counter: str | None, path: str | Path
) -> None:
    if counter is None or raw.size == 0:
        return
    bits, low = COUNTERS[counter]
    high = low + 2**bits - 1
    outside = np.flatnonzero((raw < low) | (raw > high))
    if outside.size:
        i = int(outside[0])
        raise LogFormatError(
            f"{path}: line {int(lines[i])}: counter value {int(raw[i])} does not fit a {counter} "
            f"counter ({low} to {high}); choose the counter width the device uses",
            line=int(lines[i]),
        )


def _unwrap(raw: NDArray[np.int64], counter: str | None) -> NDArray[np.int64]:
    """Differences of counter readings, each the shortest way round a wrapping counter."""
    steps = np.diff(raw)
    if counter is not None:
        bits, _ = COUNTERS[counter]
        size, half = 2**bits, 2 ** (bits - 1)
        steps = (steps + half) % size - half
    return steps.astype(np.int64)


def _jumps_and_gaps(
    left: NDArray[np.int64],
    right: NDArray[np.int64],
    times: NDArray[np.float64] | None,
    lines: NDArray[np.int64],
    spec: RobotSpec | None,
    max_gap: float | None,
) -> list[LogIssue]:
    issues: list[LogIssue] = []
    dt = np.diff(times) if times is not None and len(times) > 1 else None
    if spec is not None and len(left):
        intervals = dt if dt is not None else np.full(len(left), spec.interval)
        limit = spec.p_max * np.maximum(intervals, 0) / spec.interval * JUMP_MARGIN + 2
        for k in np.flatnonzero((np.abs(left) > limit) | (np.abs(right) > limit)):
            issues.append(
                LogIssue(
                    line=int(lines[k]),
                    kind="jump",
                    message=f"counts ({int(left[k])}, {int(right[k])}) exceed the "
                    f"{limit[k]:.0f} pulses the robot can make in the interval (a wrapping "
                    "counter? see --counter)",
                )
            )
    if dt is not None and dt.size:
        gap = max_gap if max_gap is not None else 5 * float(np.median(dt))
        for k in np.flatnonzero(dt > gap):
            issues.append(
                LogIssue(
                    line=int(lines[k]),
                    kind="gap",
                    message=f"{dt[k]:.3g} s since the previous reading",
                )
            )
    return issues


def read_counts_csv(path: str | Path, *, spec: RobotSpec | None = None) -> EncoderLog:
    """A per-interval or cumulative log with the default column names (strict)."""
    return read_encoder_log(path, spec=spec, strict=True)


class CounterStream:
    """Counter readings one line at a time, for a live robot: the rules of
    :func:`read_encoder_log`, applied as the lines arrive.

    Parameters
    ----------
    spec
        The robot (odometry, and the most pulses an interval can hold).
    fields
        The roles of the fields of each line, in order: ``left_total`` and ``right_total``,
        optionally ``t`` (device seconds) or ``stamp_ns``. Without a time field the host's
        clock is used.
    counter
        Counter width (``u16``...), None for counters that do not wrap.
    method
        Odometry method.
    """

    def __init__(
        self,
        spec: RobotSpec,
        *,
        fields: tuple[str, ...] = ("left_total", "right_total"),
        counter: str | None = None,
        method: str = "midpoint",
    ) -> None:
        from robosurvey.odometry.streaming import Odometry

        if counter is not None and counter not in COUNTERS:
            raise LogFormatError(f"counter must be one of {', '.join(COUNTERS)}, got {counter!r}")
        unknown = [f for f in fields if f not in ("t", "stamp_ns", "left_total", "right_total")]
        if unknown or not {"left_total", "right_total"} <= set(fields):
            raise LogFormatError(
                f"fields must name left_total and right_total (and optionally t "
                f"or stamp_ns), got {','.join(fields)}"
            )
        self.spec = spec
        self.fields = fields
        self.counter = counter
        self.odometry = Odometry(spec, method=method)
        self._last: tuple[float, int, int] | None = None
        self.issues: list[LogIssue] = []
        self.readings = 0

    def feed(
        self, text: str, line: int, now: float
    ) -> tuple[float, tuple[float, float, float]] | None:
        """Take one line; return ``(time, pose)`` for a reading, None for anything else (a
        blank, comment or header line, or a problem, which is added to :attr:`issues`)."""
        stripped = text.strip()
        if not stripped or stripped.startswith("#"):
            return None
        parts = [p.strip() for p in (stripped.split(",") if "," in stripped else stripped.split())]
        if parts == list(self.fields):
            return None
        if len(parts) != len(self.fields):
            self._issue(line, "columns", f"expected {len(self.fields)} columns, got {len(parts)}")
            return None
        values = dict(zip(self.fields, parts, strict=True))
        try:
            left, right = int(values["left_total"]), int(values["right_total"])
            if "t" in values:
                t = float(values["t"])
            elif "stamp_ns" in values:
                stamp = int(values["stamp_ns"])
                t = stamp // 1_000_000_000 + (stamp % 1_000_000_000) * 1e-9
            else:
                t = now
        except ValueError:
            self._issue(line, "number", "a value is not a number")
            return None
        if self.counter is not None:
            bits, low = COUNTERS[self.counter]
            for value in (left, right):
                if not low <= value <= low + 2**bits - 1:
                    self._issue(
                        line,
                        "number",
                        f"counter value {value} does not fit a {self.counter} counter",
                    )
                    return None
        if self._last is None:
            self._last = (t, left, right)
            self.readings += 1
            return (t, self.odometry.pose)
        t0, l0, r0 = self._last
        if t < t0:
            self._issue(line, "time", "the time goes backwards")
            return None
        dl = int(_unwrap(np.array([l0, left]), self.counter)[0])
        dr = int(_unwrap(np.array([r0, right]), self.counter)[0])
        self._last = (t, left, right)
        limit = self.spec.p_max * max(t - t0, 0.0) / self.spec.interval * JUMP_MARGIN + 2
        if abs(dl) > limit or abs(dr) > limit:
            self._issue(
                line,
                "jump",
                f"counts ({dl}, {dr}) exceed the {limit:.0f} pulses the robot "
                "can make in the interval (a wrapping counter? see --counter)",
            )
            self.readings += 1
            return (t, self.odometry.pose)
        directions = (1, 1)
        if self.spec.encoder == "single":
            directions = (1 if dl >= 0 else -1, 1 if dr >= 0 else -1)
            dl, dr = abs(dl), abs(dr)
        self.readings += 1
        return (t, self.odometry.update(dl, dr, directions=directions))

    def _issue(self, line: int, kind: str, message: str) -> None:
        self.issues.append(LogIssue(line=line, kind=kind, message=message))
