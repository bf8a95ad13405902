"""The rules an encoder log's readings are held to, one set for the file reader and the live
stream alike.

Readings arrive in batches (a chunk of a file, or one line of a serial port) and are checked
in this order; a reading that fails a check is skipped and reported with its line:

1. **number**: every value is a finite number, counts integers of magnitude below 2^53
   (exact in float64), ``stamp_ns`` 64-bit integers; a value is written in ASCII, with
   blanks (:data:`BLANKS`) only around it, and no ``_`` (:func:`read_number`,
   :func:`read_whole`: Python's ``float`` and ``int`` also take other scripts' digits,
   ``1_000`` and form feeds, which the file reader's CSV parser refuses);
2. **range**: with a wrapping counter (``u16``, ``i16``, ``u32``, ``i32``), a counter reading
   lies in the counter's range;
3. **time**: a time is later than every one already accepted (``stamp_ns`` nanoseconds are
   converted to seconds exactly: whole seconds, then the remainder); a repeated time is
   skipped like one going backwards, so no interval lasts 0 s (the jump limit would reject
   its pulses, and evo refuses a TUM file with two equal stamps). A cumulative counter's
   next step holds the skipped reading's pulses; in a log of counts per interval they are
   added to the next accepted interval, as a counter would count them (a time that goes
   backwards is not trusted, and its counts are dropped). Pulses with no interval after
   them, at the end of the log, are reported again and not integrated;

then the accepted readings become intervals:

4. **wrap**: cumulative counters are differenced, each step the shortest way round a
   wrapping counter (so a step is at most half the counter's range);
5. **jump limit**: an interval with more pulses on a wheel than ``max_pulse_rate * dt + 1``
   (the robot spec's ``max_wheel_speed`` over the interval, plus one pulse of quantization)
   is reported and not integrated (its counts are set to zero). Without a stated maximum
   wheel speed no interval is rejected: the counter's range (rule 4) is then the only
   limit. A robot's driving speed is never taken as its limit. With neither a jump limit nor
   a wrapping counter, a counter step of :data:`WIDE_STEP` pulses or more (more than any
   16-bit counter can step, the mark of a counter that wrapped or reset) is reported as a
   ``step`` issue and integrated as read;
6. **gap**: an interval longer than ``max_gap`` is reported and integrated (the counters kept
   counting); the default is five times the median step between the first
   :data:`MEDIAN_WINDOW` + 1 accepted readings (all of them in a shorter log);
7. **sign**: counts per interval from single-channel encoders (``unsigned``), which count
   without sign, are never negative: a negative one means the robot file names the wrong
   encoder, and is an error naming its line (whether or not ``strict``). Cumulative counters
   are differenced, so their steps are signed whatever the encoder.

A ``t`` column is in seconds, or in the rules' ``time_unit`` (``ms`` or ``us``: a
microcontroller's ``millis()`` or ``micros()``), divided once into seconds as it is read (a
division by 1000 is correctly rounded, so ``1050`` ms is the float ``1.05`` exactly as ``1.05``
s is read); every limit and message is then in seconds. With ``time_wraps`` the ``t`` column
is a 32-bit unsigned clock that wraps (``millis()`` after 49.7 days, ``micros()`` after 71.6
minutes): each reading must be a whole number in 0 .. 2^32 - 1 (rule 2, else skipped and
reported), and each step is taken the shortest way round 2^32 before rule 3, as a wrapping
counter's are (so a step is at most half the clock's range).

Logs without timestamps are taken as sampled every ``interval`` [s] (the robot spec's
estimation interval). In a log of counts per interval the first interval is taken to last the
median step.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Final, NamedTuple

import numpy as np
from numpy.typing import NDArray

from robosurvey.choices import COUNTERS, TIME_UNITS, CounterKind, TimeUnit
from robosurvey.errors import LogFormatError
from robosurvey.io.logs.columns import Columns, Slots, fresh_slots
from robosurvey.io.logs.layout import LogIssue
from robosurvey.io.text import BLANKS, shown
from robosurvey.robot import RobotSpec
from robosurvey.units import RPM

__all__ = [
    "BLANKS",
    "COUNTERS",
    "MEDIAN_WINDOW",
    "TIME_UNITS",
    "WIDE_STEP",
    "CountChunk",
    "CounterKind",
    "LogRules",
    "Readings",
    "RuleState",
    "apply_rules",
    "read_number",
    "read_whole",
    "rules_for_robot",
    "seconds_from_ns",
    "stamp_note",
]

MEDIAN_WINDOW: Final = 1000
"""Steps between readings whose median sets the default gap limit and, in a log of counts per
interval, the length of the first interval."""
GAP_FACTOR: Final = 5.0
NOT_A_NUMBER: Final = (
    "a value is not a number, or a count or stamp_ns is not a whole number (stamp_ns is "
    "integer nanoseconds; seconds go in t)"
)
"""Rule 1's message: ``1.7e18`` or ``1700000000.25`` in a ``stamp_ns`` column is a number,
but not integer nanoseconds."""
STAMP_RANGE: Final = (-(2**63), 2**63 - 1)
"""The ``stamp_ns`` a 64-bit integer holds (about the years 1677 to 2262)."""
WHOLE: Final = re.compile(r"[+-]?[0-9]+")
PLAIN: Final = re.compile(r"[!-~]+")
"""A value's text once its blanks are stripped: printable ASCII, no blank."""


def read_number(text: str) -> float:
    """A value as rule 1 reads it (NaN when it is not a number): its :data:`BLANKS` stripped,
    printable ASCII without ``_``, then a float (``inf`` and ``nan`` are numbers here; rule 1
    refuses them).

    The file reader's CSV parser reads values so (``tests/test_log_rules.py`` holds it to
    this); the live stream reads each value with this function.

    >>> read_number(" 1e3 "), read_number("\u0661\u0662"), read_number("1_000")
    (1000.0, nan, nan)
    """
    plain = _plain(text)
    if plain is None:
        return math.nan
    try:
        return float(plain)
    except ValueError:
        return math.nan


def read_whole(text: str) -> int | None:
    """A ``stamp_ns`` as rule 1 reads it: as :func:`read_number`, a 64-bit integer (None when
    it is not one).

    >>> read_whole("-12"), read_whole("\uff11\uff12"), read_whole(str(2**63))
    (-12, None, None)
    """
    plain = _plain(text)
    if plain is None:
        return None
    try:
        value = int(plain)
    except ValueError:
        return None
    return value if STAMP_RANGE[0] <= value <= STAMP_RANGE[1] else None


def _plain(text: str) -> str | None:
    """A value's text with its :data:`BLANKS` stripped, or None when it is not printable ASCII
    without ``_`` (rule 1's alphabet)."""
    text = text.strip(BLANKS)
    return text if "_" not in text and PLAIN.fullmatch(text) else None


def stamp_note(text: str) -> str | None:
    """Rule 1's message for a ``stamp_ns`` that is a whole number beyond 64 bits, naming it (the
    line is named by the issue); None for any other text (:data:`NOT_A_NUMBER` then)."""
    text = text.strip(BLANKS)
    if not WHOLE.fullmatch(text) or STAMP_RANGE[0] <= int(text) <= STAMP_RANGE[1]:
        return None
    return (
        f"stamp_ns {shown(text)} is beyond 64-bit integer nanoseconds ({STAMP_RANGE[0]} to "
        f"{STAMP_RANGE[1]}, the years 1677 to 2262)"
    )


WIDE_STEP: Final = 2**15
"""A counter step this large, with no jump limit and no wrapping counter, is reported (rule 5):
half a 16-bit counter's range, the most such a counter can step the shortest way round."""
EXACT: Final = 2**53
"""Counts and counter readings must be smaller than this in magnitude (exact in float64)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class LogRules:
    """The limits a log is read with (see the module's description).

    Parameters
    ----------
    counter
        Width and sign of wrapping cumulative counters; None for counters that do not wrap.
    max_pulse_rate
        Most pulses per second one encoder can count; None for no jump limit.
    limit_source
        Where ``max_pulse_rate`` comes from, for messages (``"max_wheel_speed 300 rpm"``).
    interval
        Sample period of a log without timestamps [s]; None when unknown (no jump limit then).
    max_gap
        Report steps longer than this [s]; None for five median steps.
    strict
        Raise :class:`LogFormatError` at the first issue other than a gap.
    unsigned
        Counts per interval come from single-channel encoders: a negative one is an error.
    robot
        How messages name the robot (``"the robot 'paper'"``).
    time_unit
        Unit of a ``t`` column, a key of :data:`TIME_UNITS` (``stamp_ns`` is nanoseconds).
    time_wraps
        The ``t`` column is a 32-bit unsigned clock that wraps (see the module's description).
    """

    counter: CounterKind | None = None
    max_pulse_rate: float | None = None
    limit_source: str = "the stated limit"
    interval: float | None = None
    max_gap: float | None = None
    strict: bool = False
    unsigned: bool = False
    robot: str = "the robot"
    time_unit: TimeUnit = "s"
    time_wraps: bool = False

    def __post_init__(self) -> None:
        if self.time_unit not in TIME_UNITS:
            raise LogFormatError(
                f"time_unit must be one of {', '.join(TIME_UNITS)}, got {self.time_unit!r}"
            )
        if self.counter is not None and self.counter not in COUNTERS:
            raise LogFormatError(
                f"counter must be one of {', '.join(COUNTERS)}, got {self.counter!r}"
            )
        for name in ("max_pulse_rate", "interval", "max_gap"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise LogFormatError(f"{name} must be positive and finite, got {value!r}")


def rules_for_robot(
    spec: RobotSpec | None,
    *,
    counter: str | None = None,
    max_gap: float | None = None,
    strict: bool = False,
    time_unit: str = "s",
    time_wraps: bool = False,
) -> LogRules:
    """The rules for a log of the robot ``spec``: its ``max_wheel_speed`` (if stated) as the
    jump limit, its estimation interval as the sample period of logs without timestamps, and
    with single-channel encoders no negative count per interval; a ``t`` column in
    ``time_unit``."""
    if counter is not None and counter not in COUNTERS:
        raise LogFormatError(f"counter must be one of {', '.join(COUNTERS)}, got {counter!r}")
    rules = LogRules(
        counter=counter,  # type: ignore[arg-type]
        max_gap=max_gap,
        strict=strict,
        time_unit=time_unit,  # type: ignore[arg-type]
        time_wraps=time_wraps,
    )
    if spec is None:
        return rules
    source = "the stated limit"
    if spec.max_wheel_speed is not None:
        source = f"max_wheel_speed {spec.max_wheel_speed / RPM:.4g} rpm"
    return replace(
        rules,
        max_pulse_rate=spec.max_pulse_rate,
        limit_source=source,
        interval=spec.interval,
        unsigned=spec.encoder == "single",
        robot=f"the robot {spec.name!r}",
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class Readings:
    """A batch of parsed lines, in line order.

    ``lines`` ``(M,)`` 1-based line numbers; ``time`` ``(M,)`` the time column as parsed
    (``t`` float seconds or ``stamp_ns`` integer nanoseconds; None without timestamps);
    ``left``, ``right`` ``(M,)`` counts or counter readings, int64 or float64 (NaN where a
    value did not parse), or a wrapping counter's readings in its own integer type (the file
    reader's typed parse: every value then in its range); ``unreadable`` ``(M,)`` True where
    some value did not parse (None: every value did); ``notes``: see below.
    """

    lines: NDArray[np.int64]
    time: NDArray[Any] | None
    left: NDArray[Any]
    right: NDArray[Any]
    unreadable: NDArray[np.bool_] | None = None
    stamps_ns: bool = False
    notes: Mapping[int, str] | None = None
    """Rule 1's message for some unreadable readings, by their position in the batch, where
    the parser knows why (:func:`stamp_note`); the others get :data:`NOT_A_NUMBER`."""


@dataclass(frozen=True, slots=True, kw_only=True)
class CountChunk:
    """Intervals read from a batch of lines, and the issues settled by it.

    Attributes
    ----------
    left, right
        ``(N,)`` pulses per interval (zero where the interval was rejected as a jump).
    start
        Time the first interval starts [s]; None without timestamps.
    times
        ``(N,)`` time each interval ends [s]; None without timestamps.
    lines
        ``(N,)`` the line that ends each interval.
    issues
        Issues in line order (a gap among the first readings is settled, and reported, once
        the median step is known).
    """

    left: NDArray[np.int64]
    right: NDArray[np.int64]
    start: float | None
    times: NDArray[np.float64] | None
    lines: NDArray[np.int64]
    issues: tuple[LogIssue, ...] = ()

    def __len__(self) -> int:
        return len(self.left)


@dataclass(slots=True)
class _Held:
    """Accepted readings of a log of counts per interval held back until the median step
    (the length of its first interval) is known."""

    lines: list[NDArray[np.int64]] = field(default_factory=list)
    times: list[NDArray[np.float64]] = field(default_factory=list)
    left: list[NDArray[np.int64]] = field(default_factory=list)
    right: list[NDArray[np.int64]] = field(default_factory=list)


@dataclass(slots=True)
class RuleState:
    """What the rules carry from one batch to the next, and where they write the intervals
    (``into``: the whole log's arrays, see :class:`~robosurvey.io.logs.columns.Columns`;
    None: arrays of each chunk's own)."""

    cumulative: bool
    into: Columns | None = None
    readings: int = 0
    last_time: float = -math.inf
    last_left: int = 0
    last_right: int = 0
    window: list[float] = field(default_factory=list)
    median: float | None = None
    unsettled: list[tuple[int, float]] = field(default_factory=list)  # (line, dt) before median
    held: _Held = field(default_factory=_Held)
    carry: tuple[int, int, int] | None = None  # (last line, left, right) of repeated times
    clock: tuple[float, float] | None = None  # a wrapping clock's last (reading, unwrapped)


def apply_rules(
    rules: LogRules,
    state: RuleState,
    readings: Readings,
    found: Sequence[LogIssue] = (),
    *,
    final: bool = False,
) -> CountChunk:
    """Check a batch of readings, turn the accepted ones into intervals and update ``state``.

    ``found`` are issues the parser found in the same lines (wrong column counts), merged in
    line order; ``final`` says no batch follows (everything held back is settled).

    Raises
    ------
    LogFormatError
        With ``rules.strict``, at the first issue that is not a gap.
    """
    issues = list(found)
    accepted = _accepted(rules, state, readings, issues)
    if final and state.carry is not None:
        line, left, right = state.carry
        issues.append(
            LogIssue(
                line=line,
                kind="carried",  # the line is already counted as skipped, under "time"
                message=f"no interval follows the repeated time; its pulses ({left}, {right}) "
                "are not integrated",
            )
        )
        state.carry = None
    if state.cumulative:
        chunk = _counter_intervals(rules, state, accepted, issues, final)
    else:
        chunk = _count_intervals(rules, state, accepted, issues, final)
    if rules.strict:
        serious = next((i for i in chunk.issues if i.kind != "gap"), None)
        if serious is not None:
            raise LogFormatError(str(serious), line=serious.line)
    return chunk


def _report(issues: list[LogIssue], lines: NDArray[np.int64], kind: str, message: str) -> None:
    issues.extend(LogIssue(line=int(n), kind=kind, message=message) for n in lines)


def _report_each(
    issues: list[LogIssue],
    lines: NDArray[np.int64],
    where: NDArray[np.bool_],
    kind: str,
    message: Callable[[int], str],
) -> None:
    """One issue for each reading ``where`` is True, its message built from its position."""
    issues.extend(
        LogIssue(line=int(lines[k]), kind=kind, message=message(k))
        for k in np.flatnonzero(where).tolist()
    )


class _Accepted(NamedTuple):
    """The readings that passed rules 1-3: lines, times [s] (None without), integer counts
    (int64, or a wrapping counter's readings in its own type), and the time since the
    accepted reading before each (the first since ``last_time``); None when not yet known
    (some reading was skipped, or there is no time)."""

    lines: NDArray[np.int64]
    times: NDArray[np.float64] | None
    left: NDArray[Any]
    right: NDArray[Any]
    steps: NDArray[np.float64] | None


def _accepted(
    rules: LogRules, state: RuleState, readings: Readings, issues: list[LogIssue]
) -> _Accepted:
    """Rules 1-3: the lines, times [s] and integer counts of the readings that pass."""
    lines, left, right = readings.lines, readings.left, readings.right
    extremes = {id(v): _extremes(v) for v in (left, right)}  # each column's (min, max), once
    bad = _not_numbers(readings, extremes)
    if bad is not None:
        if readings.notes:
            notes = readings.notes
            _report_each(issues, lines, bad, "number", lambda k: notes.get(k, NOT_A_NUMBER))
        else:
            _report(issues, lines[bad], "number", NOT_A_NUMBER)
    if rules.counter is not None and state.cumulative:
        bits, low = COUNTERS[rules.counter]
        high = low + 2**bits - 1
        if any(e[0] < low or e[1] > high for e in extremes.values()):
            outside = (left < low) | (left > high) | (right < low) | (right > high)
            if bad is not None:
                outside &= ~bad
            bad = _out_of_range(
                issues,
                lines,
                outside,
                bad,
                lambda k: (
                    f"counter reading ({_text(left[k])}, {_text(right[k])}) does not fit "
                    f"a {rules.counter} counter ({low} to {high}); choose the counter width the "
                    "device uses"
                ),
            )
    times = steps = repeated = None
    if readings.time is not None:
        raw = readings.time
        if bad is not None:  # a skipped line's time must not raise the running maximum
            lowest = -np.inf if raw.dtype.kind == "f" else np.iinfo(np.int64).min
            raw = np.where(bad, lowest, raw)
        per_second = TIME_UNITS[rules.time_unit]
        if readings.stamps_ns and (per_second != 1 or rules.time_wraps):
            raise LogFormatError(
                f"a time unit of {rules.time_unit} or a wrapping clock is for a t column; "
                "stamp_ns is integer nanoseconds"
            )
        if rules.time_wraps:
            read = raw
            raw, outside = _unwrapped(state, raw, bad)
            if outside.any():
                bad = _out_of_range(
                    issues,
                    lines,
                    outside,
                    bad,
                    lambda k: (
                        f"time {_text(read[k])} is not a reading of a 32-bit clock (a whole "
                        f"number from 0 to {CLOCK_RANGE - 1})"
                    ),
                )
        times = seconds_from_ns(raw) if readings.stamps_ns else raw.astype(np.float64, copy=False)
        if per_second != 1:
            times = times / per_second
        steps = differences(times, state.last_time) if bad is None else None
        if steps is None or not steps.min(initial=np.inf) > 0:  # a time not after the last
            backwards, repeated = _backwards(times, state.last_time)
            if bad is not None:
                backwards &= ~bad
                repeated &= ~bad
            _report(issues, lines[backwards], "time", "the time goes backwards")
            said = "" if state.cumulative else "; its pulses go to the next interval"
            _report(
                issues, lines[repeated], "time", f"the time repeats (an interval of 0 s){said}"
            )
            bad = (backwards | repeated) if bad is None else bad | backwards | repeated
    if not state.cumulative and (repeated is not None or state.carry is not None):
        left, right = _carried(state, lines, left, right, repeated, bad)
    if bad is not None:
        keep = ~bad
        lines, left, right = lines[keep], left[keep], right[keep]
        times = times[keep] if times is not None else None
        steps = None
    return _Accepted(lines, times, _integers(left), _integers(right), steps)


def _carried(
    state: RuleState,
    lines: NDArray[np.int64],
    left: NDArray[Any],
    right: NDArray[Any],
    repeated: NDArray[np.bool_] | None,
    bad: NDArray[np.bool_] | None,
) -> tuple[NDArray[Any], NDArray[Any]]:
    """Rule 3 in a log of counts per interval: the pulses of each line skipped for a repeated
    time (``repeated``), and those carried from earlier batches (``state.carry``), added to
    the next line kept (not ``bad``); what no kept line follows is carried on."""
    left, right = left.copy(), right.copy()
    kept = np.flatnonzero(~bad) if bad is not None else np.arange(len(lines))
    if state.carry is not None and kept.size:
        _, carry_left, carry_right = state.carry
        left[kept[0]] += carry_left
        right[kept[0]] += carry_right
        state.carry = None
    sources = np.flatnonzero(repeated) if repeated is not None else np.zeros(0, dtype=np.intp)
    for k, into in zip(sources.tolist(), np.searchsorted(kept, sources).tolist(), strict=True):
        if into < kept.size:
            left[kept[into]] += left[k]
            right[kept[into]] += right[k]
        else:
            _, carry_left, carry_right = state.carry or (0, 0, 0)
            state.carry = (
                int(lines[k]),
                carry_left + int(left[k]),
                carry_right + int(right[k]),
            )
    return left, right


def _not_numbers(
    readings: Readings, extremes: dict[int, tuple[float, float]]
) -> NDArray[np.bool_] | None:
    """Lines with a value that did not parse, is not finite or (for counts) not an exact
    integer; None when there is none. ``extremes``: each count column's (min, max)."""
    bad = readings.unreadable
    for values, count in ((readings.time, False), (readings.left, True), (readings.right, True)):
        if values is None:
            continue
        if values.dtype.kind in "iu":
            low, high = extremes.get(id(values), (0, 0))
            if count and (low <= -EXACT or high >= EXACT):
                wrong = np.abs(values) >= EXACT
                bad = wrong if bad is None else bad | wrong
            continue
        if not count and math.isfinite(values.sum()):  # a NaN or an infinity would show
            continue
        finite = np.isfinite(values)
        if count:
            finite &= np.abs(values) < EXACT
            finite &= values == np.round(values)
        if not finite.all():
            bad = ~finite if bad is None else bad | ~finite
    if bad is not None and not bad.any():
        return None
    return bad


def _extremes(values: NDArray[Any]) -> tuple[float, float]:
    """The smallest and largest finite value ((0, 0) for none), or for integers narrower
    than 64 bits (a counter's readings parsed in its own type) their type's range, which
    holds every value and is within every limit the rules check, without a pass."""
    if values.dtype.kind in "iu" and values.dtype.itemsize < 8:
        info = np.iinfo(values.dtype)
        return (info.min, info.max)
    if values.dtype.kind == "f":
        values = values[np.isfinite(values)]
    if values.size == 0:
        return (0, 0)
    return (values.min(), values.max())


def _text(value: Any) -> str:
    number = float(value)
    return str(int(number)) if number.is_integer() else repr(number)


def seconds_from_ns(stamps: NDArray[Any]) -> NDArray[np.float64]:
    """Integer nanoseconds to seconds: whole seconds, then the remainder (exact to 1 ns
    before the final rounding to float64)."""
    exact = stamps.astype(np.int64, copy=False)
    seconds: NDArray[np.float64] = (exact // 1_000_000_000).astype(np.float64)
    seconds += (exact % 1_000_000_000) * 1e-9
    return seconds


def _backwards(
    times: NDArray[np.float64], last: float
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Times earlier than one before them (or than ``last``), and times equal to the latest
    before them."""
    running = np.maximum.accumulate(times)
    before = np.empty_like(running)
    before[0] = last
    before[1:] = np.maximum(running[:-1], last)
    return times < before, times == before


def _out_of_range(
    issues: list[LogIssue],
    lines: NDArray[np.int64],
    outside: NDArray[np.bool_],
    bad: NDArray[np.bool_] | None,
    message: Callable[[int], str],
) -> NDArray[np.bool_]:
    """Rule 2: report the readings ``outside`` their range (``message`` of each one's
    position) and add them to those already skipped."""
    _report_each(issues, lines, outside, "range", message)
    return outside if bad is None else bad | outside


CLOCK_RANGE: Final = 2**32
"""Readings of a wrapping clock (``time_wraps``): 0 .. 2^32 - 1, an Arduino's unsigned long."""


def _unwrapped(
    state: RuleState, raw: NDArray[Any], bad: NDArray[np.bool_] | None
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """A wrapping clock's readings unwrapped, each step the shortest way round
    :data:`CLOCK_RANGE` from the reading before it (carried in ``state.clock`` from the last
    batch), and where a reading is no clock reading (not a whole number in range, beside
    ``bad``); those keep their value and are skipped by the caller."""
    values = raw.astype(np.float64, copy=False)
    with np.errstate(invalid="ignore"):
        outside = ~((values >= 0) & (values < CLOCK_RANGE) & (values == np.floor(values)))
    if bad is not None:
        outside &= ~bad
    ok = ~outside if bad is None else ~(outside | bad)
    readings = values[ok]
    out = values.copy()
    if readings.size:
        last, unwrapped = state.clock if state.clock is not None else (readings[0], readings[0])
        steps = np.diff(readings, prepend=last)
        half = CLOCK_RANGE // 2
        steps = (steps + half) % CLOCK_RANGE - half  # exact: whole numbers below 2^53
        out[ok] = unwrapped + np.cumsum(steps)
        state.clock = (float(readings[-1]), float(out[ok][-1]))
    out[outside] = -np.inf  # as a skipped line's time: it must not raise the running maximum
    return out, outside


def _integers(values: NDArray[Any]) -> NDArray[Any]:
    """Counts as integers: integers as they are (a counter's readings in its own type, for
    :func:`differences`), numbers checked whole as int64."""
    return values if values.dtype.kind in "iu" else values.astype(np.int64)


def differences(
    values: NDArray[Any],
    previous: float | None,
    counter: str | None = None,
    out: NDArray[Any] | None = None,
) -> NDArray[Any]:
    """Each value minus the one before it, the first minus ``previous`` (None: from the
    second value on), in ``out`` if given. With a wrapping ``counter`` (rule 4), each step
    the shortest way round it, in [-half, half): readings in the counter's range (rule 2) are
    taken in the counter's own width, whose subtraction wraps as the counter does; the steps
    come out in the values' type (int64)."""
    if out is None:
        out = np.empty(len(values) - (previous is None), dtype=values.dtype)
    if not out.size:
        return out
    if counter is not None:
        width = np.dtype(f"int{COUNTERS[counter][0]}")
        if values.dtype.itemsize == width.itemsize:  # read in the counter's own type
            values = values.view(width)  # the same values modulo 2**bits
        else:
            values = values.astype(width)
    skip = previous is None
    if not skip:
        before = np.array([previous]).astype(values.dtype)
        np.subtract(values[:1], before, out=out[:1], dtype=values.dtype)
    np.subtract(values[1:], values[:-1], out=out[1 - skip :], dtype=values.dtype)
    return out


def _extend(state: RuleState, times: NDArray[np.float64] | None, previous: float | None) -> None:
    """Rule 6's window: the first steps between accepted readings (``previous`` the time of
    the reading before ``times``, None at the first); the median once the window is full."""
    if state.median is not None or times is None or times.size == 0:
        return
    room = MEDIAN_WINDOW - len(state.window)
    steps = differences(times[: room + 1], previous)[:room]
    state.window.extend(steps.tolist())
    if len(state.window) >= MEDIAN_WINDOW:
        state.median = float(np.median(state.window))


def _settle(state: RuleState, final: bool) -> None:
    if state.median is None and final and state.window:
        state.median = float(np.median(state.window))


def _gap_limit(rules: LogRules, state: RuleState) -> float | None:
    if rules.max_gap is not None:
        return rules.max_gap
    return None if state.median is None else GAP_FACTOR * state.median


def _check_intervals(
    rules: LogRules,
    state: RuleState,
    left: NDArray[np.int64],
    right: NDArray[np.int64],
    dt: NDArray[np.float64] | None,
    lines: NDArray[np.int64],
    issues: list[LogIssue],
) -> None:
    """Rules 5 and 6 on intervals of durations ``dt`` [s] (None: without timestamps);
    rejected intervals get zero counts in place."""
    if left.size == 0:
        return
    if rules.max_pulse_rate is not None and _jump_limited(rules, dt):  # (narrows for mypy)
        span = dt if dt is not None else np.full(left.size, rules.interval)
        most = _largest_step(left, right)
        if most > rules.max_pulse_rate * float(span.min()) + 1:
            limit = rules.max_pulse_rate * np.maximum(span, 0.0) + 1.0
            jumps = np.flatnonzero((np.abs(left) > limit) | (np.abs(right) > limit))
            for k in jumps:
                issues.append(
                    LogIssue(
                        line=int(lines[k]),
                        kind="jump",
                        message=f"counts ({int(left[k])}, {int(right[k])}) exceed the "
                        f"{math.floor(limit[k])} pulses a wheel can make in "
                        f"{float(span[k]):.4g} s ({rules.limit_source}); not integrated "
                        "(a counter that wrapped or reset? see --counter)",
                    )
                )
            left[jumps] = 0
            right[jumps] = 0
    if dt is None:
        return
    gap = _gap_limit(rules, state)
    if gap is None:
        state.unsettled.extend(zip(lines.tolist(), dt.tolist(), strict=True))
        return
    _gaps(issues, lines, dt, gap)


def _jump_limited(rules: LogRules, dt: NDArray[np.float64] | None) -> bool:
    """Whether rule 5 can judge intervals: a jump limit, and their durations."""
    return rules.max_pulse_rate is not None and (dt is not None or rules.interval is not None)


def _wide_steps(
    left: NDArray[np.int64],
    right: NDArray[np.int64],
    lines: NDArray[np.int64],
    issues: list[LogIssue],
) -> None:
    """Rule 5 without a jump limit or a wrapping counter: report every counter step of
    :data:`WIDE_STEP` pulses or more (integrated as read)."""
    if _largest_step(left, right) < WIDE_STEP:  # the usual case: no mask
        return
    _report_each(
        issues,
        lines,
        (np.abs(left) >= WIDE_STEP) | (np.abs(right) >= WIDE_STEP),
        "step",
        lambda k: (
            f"counter step ({int(left[k])}, {int(right[k])}) pulses is {WIDE_STEP} or "
            "more, more than a 16-bit counter can step: a counter that wrapped or reset? "
            "integrated as read; give --counter if it wraps, or the robot's max_wheel_speed to "
            "reject impossible steps"
        ),
    )


def _largest_step(left: NDArray[np.int64], right: NDArray[np.int64]) -> int:
    """The largest count of either wheel in magnitude (one pass a column and bound)."""
    return max(int(left.max()), -int(left.min()), int(right.max()), -int(right.min()))


def _gaps(
    issues: list[LogIssue], lines: NDArray[np.int64], dt: NDArray[np.float64], gap: float
) -> None:
    if not dt.size or dt.max() <= gap:  # the usual case: no mask
        return
    _report_each(
        issues, lines, dt > gap, "gap", lambda k: f"{dt[k]:.3g} s since the previous reading"
    )


def _settle_gaps(rules: LogRules, state: RuleState, issues: list[LogIssue]) -> None:
    gap = _gap_limit(rules, state)
    if gap is None or not state.unsettled:
        return
    pending = np.array(state.unsettled, dtype=np.float64).reshape(-1, 2)
    state.unsettled.clear()
    _gaps(issues, pending[:, 0].astype(np.int64), pending[:, 1], gap)


def _counter_intervals(
    rules: LogRules, state: RuleState, accepted: _Accepted, issues: list[LogIssue], final: bool
) -> CountChunk:
    """Rules 4-6 for cumulative counter readings: intervals between accepted readings."""
    lines, times, left, right, steps = accepted
    n = len(lines)
    start = None
    if times is not None and (state.readings or n):
        start = state.last_time if state.readings else float(times[0])
    _extend(state, times, state.last_time if state.readings else None)
    _settle(state, final)
    _settle_gaps(rules, state, issues)
    begun = state.readings > 0  # the batch's first reading ends an interval begun before it
    first = 0 if begun else 1
    out = _slots(state.into, max(n - first, 0), times is not None)
    if len(out.left):
        differences(left, state.last_left if begun else None, rules.counter, out=out.left)
        differences(right, state.last_right if begun else None, rules.counter, out=out.right)
        out.lines[:] = lines[first:]
        if out.times is not None and times is not None:
            out.times[:] = times[first:]
        dt = _time_steps(times, steps, state.last_time if begun else None)
        _check_intervals(rules, state, out.left, out.right, dt, out.lines, issues)
        if rules.counter is None and not _jump_limited(rules, dt):
            _wide_steps(out.left, out.right, out.lines, issues)
    if n:
        state.last_left, state.last_right = int(left[-1]), int(right[-1])
        if times is not None:
            state.last_time = float(times[-1])
        state.readings += n
    return _chunk(out, start, issues)


def _slots(into: Columns | None, n: int, timed: bool) -> Slots:
    return into.take(n, timed) if into is not None else fresh_slots(n, timed)


def _chunk(out: Slots, start: float | None, issues: list[LogIssue]) -> CountChunk:
    issues.sort(key=lambda i: i.line)
    return CountChunk(
        left=out.left,
        right=out.right,
        start=start,
        times=out.times,
        lines=out.lines,
        issues=tuple(issues),
    )


def _time_steps(
    times: NDArray[np.float64] | None, steps: NDArray[np.float64] | None, previous: float | None
) -> NDArray[np.float64] | None:
    """The durations of the intervals ending at ``times`` (the first from ``previous``; None:
    from the first time), reusing ``steps`` (since the reading before each) when known."""
    if times is None:
        return None
    if steps is None:
        return differences(times, previous)
    return steps[1:] if previous is None else steps


def _count_intervals(
    rules: LogRules, state: RuleState, accepted: _Accepted, issues: list[LogIssue], final: bool
) -> CountChunk:
    """Rules 5-6 for counts per interval: each accepted line ends an interval. The first
    interval lasts the median step, so the readings are held back until it is known."""
    lines, times, left, right, steps = accepted
    if times is not None and state.readings == 0:
        held = state.held
        _extend(state, times, state.last_time if held.lines else None)
        if len(lines):
            held.lines.append(lines)
            held.times.append(times)
            held.left.append(left)
            held.right.append(right)
            state.last_time = float(times[-1])
        _settle(state, final)
        if state.median is None and not final:
            return _chunk(fresh_slots(0, True), None, issues)
        if not held.lines:
            return _chunk(fresh_slots(0, True), None, issues)
        lines = np.concatenate(held.lines)
        times = np.concatenate(held.times)
        left, right = np.concatenate(held.left), np.concatenate(held.right)
        state.held = _Held()
        first = state.median if state.median is not None else (rules.interval or 0.0)
        start = float(times[0]) - first
        dt: NDArray[np.float64] | None = differences(times, start)
    elif times is not None:
        start = state.last_time
        _extend(state, times, start)
        _settle(state, final)
        dt = _time_steps(times, steps, start)
    else:
        start, dt = None, None
    out = _slots(state.into, len(lines), times is not None)  # a copy: the jump rule writes 0s
    out.left[:] = left
    out.right[:] = right
    out.lines[:] = lines
    if out.times is not None and times is not None:
        out.times[:] = times
    _check_intervals(rules, state, out.left, out.right, dt, out.lines, issues)
    if rules.unsigned:
        _check_unsigned(rules, out.left, out.right, out.lines)
    _settle_gaps(rules, state, issues)
    if len(lines):
        state.readings += len(lines)
        if times is not None:
            state.last_time = float(times[-1])
    return _chunk(out, start, issues)


def _check_unsigned(
    rules: LogRules, left: NDArray[np.int64], right: NDArray[np.int64], lines: NDArray[np.int64]
) -> None:
    """Rule 7: no negative count per interval from a single-channel encoder."""
    if left.min(initial=0) >= 0 and right.min(initial=0) >= 0:  # the usual case: no masks
        return
    negative = np.flatnonzero((left < 0) | (right < 0))
    if negative.size:
        k = int(negative[0])
        line = int(lines[k])
        raise LogFormatError(
            f"line {line}: counts ({int(left[k])}, {int(right[k])}) include a negative one, but "
            f"{rules.robot} has a single-channel encoder, which counts without sign; for "
            'signed counts set encoder = "quadrature" in its file',
            line=line,
        )
