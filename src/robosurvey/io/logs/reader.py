"""Encoder log files in: chunks of counts and issues (bounded memory), or the whole log."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from robosurvey.budgets import check_log
from robosurvey.errors import LogFormatError
from robosurvey.io.logs.chunks import CHUNK_BYTES, open_log, parse_ahead
from robosurvey.io.logs.columns import Columns
from robosurvey.io.logs.layout import ISSUE_NAMES, SKIPPED, Layout, LogIssue
from robosurvey.io.logs.rules import (
    CountChunk,
    LogRules,
    RuleState,
    apply_rules,
    rules_for_robot,
)
from robosurvey.io.text import counted
from robosurvey.robot import RobotSpec

__all__ = ["EncoderLog", "LogReader", "iter_encoder_log", "read_counts_csv", "read_encoder_log"]


def summarize(intervals: int, kinds: Mapping[str, int]) -> str:
    """One line: intervals read, and how many lines had each kind of issue (``kind: count``,
    so no kind's name needs a plural)."""
    parts = [f"{name}: {kinds[k]}" for k, name in ISSUE_NAMES.items() if kinds.get(k)]
    return f"{counted(intervals, 'interval')} read" + (f"; {', '.join(parts)}" if parts else "")


@dataclass(frozen=True, slots=True, kw_only=True)
class EncoderLog:
    """Pulse counts per interval read from a log.

    Attributes
    ----------
    left, right
        ``(N,)`` pulses per interval (unwrapped differences of cumulative counters; zero
        where an interval was rejected as a jump).
    times
        ``(N + 1,)`` time at the start of the first interval and at the end of each [s], or
        None when the log has no timestamps. For per-interval logs the first interval lasts
        the median step.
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
        """Lines skipped (wrong columns, not numbers, out of range, time going backwards or
        repeated)."""
        return sum(i.kind in SKIPPED for i in self.issues)

    @property
    def rejected(self) -> int:
        """Intervals rejected as impossible jumps (not integrated)."""
        return sum(i.kind == "jump" for i in self.issues)

    def summary(self) -> str:
        """One line: intervals, and how many of each kind of issue."""
        return summarize(len(self.left), Counter(i.kind for i in self.issues))

    @classmethod
    def gather(cls, reader: LogReader) -> EncoderLog:
        """Every chunk of ``reader`` in one log: the rules write each chunk's intervals
        straight into the log's arrays, allocated once at the size the first chunk's density
        predicts.

        Raises
        ------
        LogFormatError
            The log has no usable reading.
        """

        def expect(n: int) -> int:  # intervals in the whole file, from the first n
            return math.ceil(n * 1.02 * reader.size / max(reader.bytes_done, 1)) + 64

        columns = Columns(expect)
        issues: list[LogIssue] = []
        start = None
        for chunk in reader.chunks(into=columns):
            issues += chunk.issues
            if start is None and len(chunk):
                start = chunk.start
        result = columns.result(start)
        if result is None:
            first = f" ({issues[0]})" if issues else ""
            raise LogFormatError(f"{reader.path}: no usable readings{first}")
        issues.sort(key=lambda i: i.line)  # a gap among the first readings is settled late
        return cls(
            left=result.left,
            right=result.right,
            times=result.times,
            lines=result.lines,
            issues=tuple(issues),
            cumulative=reader.cumulative,
        )


class LogReader:
    """A log file read chunk by chunk: iterate it for :class:`CountChunk` values (counts,
    times, lines and the issues they settle), in bounded memory whatever the file's size.

    ``layout`` says what the log holds (known once the reader is made: the header is read
    then); ``issue_counts`` counts the issues of each kind seen so far. Integration is left to
    the caller.
    """

    def __init__(
        self,
        path: str | Path,
        rules: LogRules,
        *,
        columns: Mapping[str, str] | None = None,
        chunk_bytes: int = CHUNK_BYTES,
    ) -> None:
        self.path = path
        self.rules = rules
        self.layout: Layout
        self.layout, self._blocks = open_log(path, columns or {}, chunk_bytes=chunk_bytes)
        if rules.counter is not None and not self.layout.cumulative:
            left, right = self.layout.roles["left"], self.layout.roles["right"]
            raise LogFormatError(
                f"{path}: the counter width {rules.counter} is for cumulative counter "
                f"readings, but the columns {left},{right} are taken as counts per interval; if "
                f"they hold counter readings, say so: --columns left_total={left},"
                f"right_total={right}"
            )
        self._first_line = self.layout.header_line + 1
        self.size = Path(path).stat().st_size
        self.bytes_done = 0
        self.issue_counts: Counter[str] = Counter()
        self.intervals = 0

    @property
    def cumulative(self) -> bool:
        """Whether the log holds counter readings (else counts per interval)."""
        return self.layout.cumulative

    def __iter__(self) -> Iterator[CountChunk]:
        return self.chunks()

    def chunks(self, into: Columns | None = None) -> Iterator[CountChunk]:
        """The chunks (as iterating the reader gives them), their intervals written into
        ``into`` (see :meth:`EncoderLog.gather`) or into arrays of their own (None)."""
        state = RuleState(cumulative=self.layout.cumulative, into=into)
        try:
            counter = self.rules.counter if self.layout.cumulative else None
            blocks = parse_ahead(self._blocks, self._first_line, self.layout, counter=counter)
            for parsed in blocks:
                self.bytes_done += parsed.size
                chunk = apply_rules(
                    self.rules, state, parsed.readings, parsed.found, final=parsed.last
                )
                self.issue_counts.update(i.kind for i in chunk.issues)
                self.intervals += len(chunk)
                del parsed
                yield chunk
        except LogFormatError as err:
            raise LogFormatError(f"{self.path}: {err}", line=err.line) from err

    def summary(self) -> str:
        """One line: intervals read so far, and how many of each kind of issue."""
        return summarize(self.intervals, self.issue_counts)


def iter_encoder_log(
    path: str | Path,
    *,
    columns: Mapping[str, str] | None = None,
    counter: str | None = None,
    spec: RobotSpec | None = None,
    strict: bool = False,
    max_gap: float | None = None,
    time_unit: str = "s",
    time_wraps: bool = False,
) -> LogReader:
    """A :class:`LogReader` of ``path`` with the rules for ``spec`` (see
    :func:`read_encoder_log` for the parameters)."""
    rules = rules_for_robot(
        spec,
        counter=counter,
        max_gap=max_gap,
        strict=strict,
        time_unit=time_unit,
        time_wraps=time_wraps,
    )
    return LogReader(path, rules, columns=columns)


def read_encoder_log(
    path: str | Path,
    *,
    columns: Mapping[str, str] | None = None,
    counter: str | None = None,
    spec: RobotSpec | None = None,
    strict: bool = False,
    max_gap: float | None = None,
    time_unit: str = "s",
    time_wraps: bool = False,
) -> EncoderLog:
    """Read a whole encoder log (see :mod:`robosurvey.io.logs`).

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
        The robot: its ``max_wheel_speed`` (when stated) rejects intervals with more pulses
        than a wheel can make, its ``interval`` is the sample period of a log without
        timestamps. None for neither.
    strict
        Raise at the first problem instead of reporting and skipping.
    max_gap
        Report pauses longer than this [s] (default: five median steps of the first
        readings).
    time_unit
        Unit of a ``t`` column: ``s``, or ``ms`` / ``us`` for a microcontroller's
        ``millis()`` / ``micros()`` (:data:`~robosurvey.io.logs.rules.TIME_UNITS`).
    time_wraps
        The ``t`` column is a 32-bit unsigned clock that wraps (``millis()``, ``micros()``):
        each step is taken the shortest way round 2^32.

    Raises
    ------
    LogFormatError
        The file cannot be read, lacks the columns asked for, has no usable reading, or (with
        ``strict``) has any problem; the message names the line.
    ResourceError
        The log, read whole, would not fit in the memory available
        (:func:`~robosurvey.budgets.check_log`; :func:`iter_encoder_log` reads it a chunk at
        a time).
    """
    reader = iter_encoder_log(
        path,
        columns=columns,
        counter=counter,
        spec=spec,
        strict=strict,
        max_gap=max_gap,
        time_unit=time_unit,
        time_wraps=time_wraps,
    )
    check_log(reader.size, f"the log {str(path)!r}")
    return EncoderLog.gather(reader)


def read_counts_csv(path: str | Path, *, spec: RobotSpec | None = None) -> EncoderLog:
    """A per-interval or cumulative log with the default column names (strict)."""
    return read_encoder_log(path, spec=spec, strict=True)
