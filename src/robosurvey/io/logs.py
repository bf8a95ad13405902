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


def _line_structure(buf: NDArray[np.uint8], whitespace: bool) -> tuple[NDArray[np.int64], ...]:
    """Start, end (exclusive, without the newline) and field count of every line."""
    newlines = np.flatnonzero(buf == 10)
    starts = np.concatenate([[0], newlines + 1])
    ends = np.concatenate([newlines, [len(buf)]])
    if len(buf) and buf[-1] == 10:  # no empty line after the final newline
        starts, ends = starts[:-1], ends[:-1]
    if whitespace:
        blank = (buf == 32) | (buf == 9) | (buf == 13) | (buf == 10)
        token = ~blank
        token_start = np.flatnonzero(token & np.concatenate([[True], blank[:-1]]))
    else:
        content = ~((buf == 32) | (buf == 9) | (buf == 13) | (buf == 10))
        token_start = np.flatnonzero(buf == 44)  # commas: fields = commas + 1 on non-blank lines
        has_content = np.add.reduceat(content.astype(np.int64), starts) if len(starts) else starts
        has_content = np.where(ends > starts, has_content, 0)
    counts = np.searchsorted(token_start, ends) - np.searchsorted(token_start, starts)
    if not whitespace:
        counts = np.where((has_content > 0) | (counts > 0), counts + 1, 0)
    return starts, ends, counts.astype(np.int64)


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
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise LogFormatError(f"cannot read log {str(path)!r}: {err.strerror}") from err
    buf = np.frombuffer(data, dtype=np.uint8)
    # the header: the first line that is neither blank nor a comment
    starts0, ends0, _ = _line_structure(buf, whitespace=False)
    header_index = next(
        (
            i
            for i, (a, b) in enumerate(zip(starts0, ends0, strict=True))
            if data[a:b].strip() and not data[a:b].lstrip().startswith(b"#")
        ),
        None,
    )
    if header_index is None:
        raise LogFormatError(f"{path}: empty log, expected a header line naming the columns")
    header_text = data[starts0[header_index] : ends0[header_index]].decode("utf-8", "replace")
    whitespace = "," not in header_text
    names = header_text.split() if whitespace else [h.strip() for h in header_text.split(",")]
    roles = _roles(names, columns or {}, path)
    starts, ends, counts = _line_structure(buf, whitespace)
    line_numbers = np.arange(1, len(starts) + 1)
    after_header = line_numbers > header_index + 1
    comment = _comment_lines(buf, starts, ends)
    candidate = after_header & (counts > 0) & ~comment
    good = candidate & (counts == len(names))
    issues: list[LogIssue] = [
        LogIssue(
            line=int(n), kind="columns", message=f"expected {len(names)} columns, got {int(c)}"
        )
        for n, c in zip(line_numbers[candidate & ~good], counts[candidate & ~good], strict=True)
    ]
    frame = _parse_numbers(data, starts, ends, good, header_text, whitespace)
    kept_lines = line_numbers[good]
    table: dict[str, NDArray[Any]] = {}
    bad = np.zeros(len(frame), dtype=bool)
    for role, name in roles.items():
        values = pd.to_numeric(frame[name], errors="coerce").to_numpy(dtype=np.float64)
        wrong = ~np.isfinite(values)
        if role != "t":
            wrong |= values != np.round(values)
        bad |= wrong
        table[role] = values
    for n in kept_lines[bad]:
        issues.append(LogIssue(line=int(n), kind="number", message="a value is not a number"))
    keep = ~bad
    lines = kept_lines[keep]
    times = None
    if "stamp_ns" in roles:
        stamps = frame[roles["stamp_ns"]].to_numpy()[keep]
        times = _stamp_seconds(stamps)
    elif "t" in roles:
        times = table["t"][keep]
    if times is not None and len(times):
        backwards = times < np.concatenate([[-np.inf], np.maximum.accumulate(times)[:-1]])
        for n in lines[backwards]:
            issues.append(LogIssue(line=int(n), kind="time", message="the time goes backwards"))
        times, lines = times[~backwards], lines[~backwards]
        keep_idx = np.flatnonzero(keep)[~backwards]
    else:
        keep_idx = np.flatnonzero(keep)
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


def _comment_lines(
    buf: NDArray[np.uint8], starts: NDArray[np.int64], ends: NDArray[np.int64]
) -> NDArray[np.bool_]:
    """Lines whose first character that is not a space is ``#``."""
    if len(buf) == 0:
        return np.zeros(len(starts), dtype=bool)
    marks = np.flatnonzero(buf == 35)
    if marks.size == 0:
        return np.zeros(len(starts), dtype=bool)
    first_mark = np.searchsorted(marks, starts)
    has = first_mark < marks.size
    position = np.where(has, marks[np.minimum(first_mark, marks.size - 1)], -1)
    within = has & (position < ends)
    out = np.zeros(len(starts), dtype=bool)
    for i in np.flatnonzero(within):  # few candidates: lines holding a '#'
        out[i] = not bytes(buf[starts[i] : position[i]]).strip()
    return out


def _parse_numbers(
    data: bytes,
    starts: NDArray[np.int64],
    ends: NDArray[np.int64],
    good: NDArray[np.bool_],
    header: str,
    whitespace: bool,
) -> pd.DataFrame:
    """The good lines parsed by pandas' C reader, every column as read (numbers or text)."""
    rows = np.flatnonzero(good)
    if rows.size == 0:
        body = b""
    elif rows.size == rows[-1] - rows[0] + 1 and bool(np.all(good[rows[0] : rows[-1] + 1])):
        body = data[starts[rows[0]] : ends[rows[-1]]]
    else:  # join the runs of consecutive good lines
        breaks = np.flatnonzero(np.diff(rows) != 1)
        run_starts = np.concatenate([[rows[0]], rows[breaks + 1]])
        run_ends = np.concatenate([rows[breaks], [rows[-1]]])
        body = b"\n".join(
            data[starts[a] : ends[b]] for a, b in zip(run_starts, run_ends, strict=True)
        )
    text = header.encode() + b"\n" + body + b"\n"
    sep = r"\s+" if whitespace else ","
    frame = pd.read_csv(
        io.BytesIO(text),
        sep=sep,
        engine="c",
        skip_blank_lines=False,
        dtype=str if rows.size == 0 else None,
        comment=None,
        skipinitialspace=True,
    )
    frame.columns = [str(c).strip() for c in frame.columns]
    if len(frame) != rows.size:  # pragma: no cover - the line structure guarantees it
        raise LogFormatError("internal error: parsed rows do not match the lines")
    return frame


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
            return (t, self.odometry.pose)
        directions = (1, 1)
        if self.spec.encoder == "single":
            directions = (1 if dl >= 0 else -1, 1 if dr >= 0 else -1)
            dl, dr = abs(dl), abs(dr)
        self.readings += 1
        return (t, self.odometry.update(dl, dr, directions=directions))

    def _issue(self, line: int, kind: str, message: str) -> None:
        self.issues.append(LogIssue(line=line, kind=kind, message=message))
