"""The log reader against a plain line-by-line reading of the documented rules, on random logs
with random faults; the chunked reader against itself at any chunk size; the live stream
against the file reader."""

import itertools
import math
import statistics

import numpy as np
import polars as pl
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from robosurvey.io.logs import COUNTERS, MEDIAN_WINDOW, CounterStream, LogReader, LogRules
from robosurvey.io.logs.rules import EXACT, read_number, read_whole


def reference(text, rules, cumulative, time_role):
    """The rules of ``robosurvey.io.logs.rules``, one line at a time in plain Python."""
    lines = text.split("\n")
    cut = len(lines) if lines[-1] else None  # the last line has no line end: not read
    if not lines[-1]:
        lines.pop()
    header = next(i for i, s in enumerate(lines) if s.strip() and not s.strip().startswith("#"))
    names = [h.strip() for h in lines[header].split(",")]
    count_names = ("left_total", "right_total") if cumulative else ("left", "right")
    accepted, issues, last = [], [], -math.inf
    carry = None  # (line, left, right): counts per interval of repeated times, for the next
    for number, line in enumerate(lines[header + 1 :], start=header + 2):
        if not line.strip() or line.startswith("#"):
            continue
        if number == cut:
            issues.append((number, "cut"))
            continue
        fields = line.split(",")
        if len(fields) != len(names):
            issues.append((number, "columns"))
            continue
        values = dict(zip(names, (f.strip(" \t\r") for f in fields), strict=True))
        try:
            left, right = (_count(values[name]) for name in count_names)
            t = _time(values[time_role], time_role) if time_role else None
        except ValueError:
            issues.append((number, "number"))
            continue
        if rules.counter is not None and cumulative:
            bits, low = COUNTERS[rules.counter]
            if not (low <= left < low + 2**bits and low <= right < low + 2**bits):
                issues.append((number, "range"))
                continue
        if t is not None:
            if t <= last:
                issues.append((number, "time"))
                if t == last and not cumulative:  # its pulses go to the next interval
                    held = carry[1:] if carry is not None else (0, 0)
                    carry = (number, held[0] + left, held[1] + right)
                continue
            last = t
        if carry is not None:
            left, right, carry = left + carry[1], right + carry[2], None
        accepted.append((number, t, left, right))
    if carry is not None:  # no interval follows: reported again
        issues.append((carry[0], "carried"))
    times = [a[1] for a in accepted] if time_role else None
    steps = [b - a for a, b in itertools.pairwise(times)] if times else []
    median = statistics.median(steps[:MEDIAN_WINDOW]) if steps else None
    gap = rules.max_gap if rules.max_gap is not None else (None if median is None else 5 * median)
    out = []  # (line, left, right, end time, duration)
    if cumulative:
        for (_, t0, l0, r0), (n, t1, l1, r1) in itertools.pairwise(accepted):
            out.append((n, _wrap(l1 - l0, rules), _wrap(r1 - r0, rules), t1, _dt(t0, t1)))
    else:
        previous = None
        for n, t, left, right in accepted:
            if t is not None and previous is None:
                previous = t - (median if median is not None else (rules.interval or 0.0))
            out.append((n, left, right, t, _dt(previous, t)))
            previous = t
    result = []
    for n, left, right, t, dt in out:
        span = dt if dt is not None else rules.interval
        if rules.max_pulse_rate is not None and span is not None:
            limit = rules.max_pulse_rate * max(span, 0.0) + 1.0
            if abs(left) > limit or abs(right) > limit:
                issues.append((n, "jump"))
                left = right = 0
        elif cumulative and rules.counter is None and max(abs(left), abs(right)) >= 2**15:
            issues.append((n, "step"))  # no jump limit, no wrapping counter: reported, kept
        if dt is not None and gap is not None and dt > gap:
            issues.append((n, "gap"))
        result.append((n, left, right, t))
    start = None
    if time_role and accepted:
        first = 0.0 if cumulative else (median if median is not None else rules.interval or 0.0)
        start = accepted[0][1] - first
    return result, sorted(issues), start


def _plain(text):
    """Written as a CSV parser reads numbers: ASCII, no blank inside, no ``_`` (Python's int()
    and float() take 1_000, other scripts' digits and a form feed; a CSV parser does not)."""
    if "_" in text or not text.isascii() or any(c.isspace() for c in text):
        raise ValueError(text)


def _count(text):
    _plain(text)
    value = float(text)
    if not (math.isfinite(value) and value == round(value) and abs(value) < EXACT):
        raise ValueError(text)
    return int(value)


def _time(text, role):
    _plain(text)
    if role == "stamp_ns":
        stamp = int(text)
        if not -(2**63) <= stamp < 2**63:  # stamps are 64-bit integers
            raise ValueError(text)
        return float(stamp // 10**9) + (stamp % 10**9) * 1e-9
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


def _wrap(step, rules):
    if rules.counter is None:
        return step
    bits, _ = COUNTERS[rules.counter]
    return (step + 2 ** (bits - 1)) % 2**bits - 2 ** (bits - 1)


def _dt(t0, t1):
    return None if t0 is None or t1 is None else t1 - t0


def read_all(path, rules, chunk_bytes=1 << 24):
    reader = LogReader(path, rules, chunk_bytes=chunk_bytes)
    chunks = list(reader)
    issues = sorted((i.line, i.kind) for c in chunks for i in c.issues)
    rows = []
    for c in chunks:
        times = c.times if c.times is not None else [None] * len(c)
        rows += zip(c.lines.tolist(), c.left.tolist(), c.right.tolist(), list(times), strict=True)
    start = next((c.start for c in chunks if len(c)), None)
    return rows, issues, start


FAULTS = [
    *("x", "", "nan", "inf", "1.5", "1_0", " 7 ", "1e3", "+4", "-0", "99999999999999999999"),
    *("\u0661\u0662", "\uff17", "7\x0c", "\xa07"),  # other scripts' digits, odd blanks
]


@st.composite
def logs(draw):
    cumulative = draw(st.booleans())
    time_role = draw(st.sampled_from([None, "t", "stamp_ns"]))
    counter = draw(st.sampled_from([None, "u16", "i16"])) if cumulative else None
    n = draw(st.integers(0, 30))
    names = ([time_role] if time_role else []) + (
        ["left_total", "right_total"] if cumulative else ["left", "right"]
    )
    lines = ["# a log", ",".join(names)]
    t, total = 0.0, [draw(st.integers(-40_000, 40_000)), 0]
    for _ in range(n):
        t += draw(st.sampled_from([0.05, 0.05, 0.05, 0.1, 0.5, -0.2, 0.0]))
        steps = [draw(st.integers(-30, 30)), draw(st.integers(-30, 30))]
        if draw(st.integers(0, 20)) == 0:
            steps[0] = draw(st.integers(-40_000, 40_000))  # a jump
        total = [a + b for a, b in zip(total, steps, strict=True)]
        if counter is not None and draw(st.integers(0, 3)):
            bits, low = COUNTERS[counter]
            shown = [(v - low) % 2**bits + low for v in total]
        else:
            shown = total if cumulative else steps
        stamp = str(round(t * 1e9) + 10**18) if time_role == "stamp_ns" else f"{t:.3f}"
        fields = ([stamp] if time_role else []) + [str(v) for v in shown]
        fault = draw(st.integers(0, 12))
        if fault == 0:
            fields[draw(st.integers(0, len(fields) - 1))] = draw(st.sampled_from(FAULTS))
        elif fault == 1:
            fields = fields[:-1]
        elif fault == 2:
            lines.append(draw(st.sampled_from(["", "# note", "   "])))
        lines.append(",".join(fields))
    rules = LogRules(
        counter=counter,
        max_pulse_rate=draw(st.sampled_from([None, 200.0, 900.0])),
        interval=draw(st.sampled_from([None, 0.0625])),  # exact in binary: see the live test
        max_gap=draw(st.sampled_from([None, 0.3])),
    )
    return "\n".join(lines) + draw(st.sampled_from(["\n", ""])), rules, cumulative, time_role


@settings(max_examples=60, deadline=None)
@given(case=logs(), chunk=st.sampled_from([48, 1 << 24]))
def test_the_reader_follows_the_rules_line_by_line(tmp_path_factory, case, chunk):
    text, rules, cumulative, time_role = case
    path = tmp_path_factory.mktemp("log") / "log.csv"
    path.write_text(text)
    want_rows, want_issues, want_start = reference(text, rules, cumulative, time_role)
    rows, issues, start = read_all(path, rules, chunk_bytes=chunk)
    assert issues == want_issues
    assert rows == want_rows  # counts, lines and times exactly
    if rows:
        assert start == want_start


@settings(max_examples=40, deadline=None)
@given(case=logs())
@example(  # the header without its line end: the file reader's header, not a cut line
    case=("# a log\nleft_total,right_total", LogRules(), True, None)
)
def test_the_live_stream_gives_the_file_readers_counts_and_issues(tmp_path_factory, case):
    text, rules, cumulative, time_role = case
    step = rules.interval if time_role is None else 0.0  # the host's clock, without a time
    if not cumulative or (step is None and rules.max_pulse_rate is not None):
        return  # a live robot sends counter readings; a file without times has no clock
    if step is None:  # a clock that moves on (a repeated time is skipped), far below any gap
        step = 2.0**-20
    path = tmp_path_factory.mktemp("log") / "log.csv"
    path.write_text(text)
    rows, issues, _ = read_all(path, rules)
    names = text.split("\n")[1].split(",")
    stream = CounterStream(rules, fields=tuple(names))
    got = []
    *whole, rest = text.split("\n")  # rest: what follows the last line end
    for number, line in enumerate(whole, start=1):
        reading = stream.feed(line, number, now=step * stream.readings)
        if reading is not None:
            got.append((number, *reading))
    stream.cut(rest, len(whole) + 1)
    stream.finish()
    assert sorted((i.line, i.kind) for i in stream.issues) == issues
    assert [(n, a, b) for n, _, a, b in got[1:]] == [r[:3] for r in rows]
    if time_role:
        assert [t for _, t, _, _ in got[1:]] == [r[3] for r in rows]


def test_a_gap_among_the_first_readings_waits_for_the_median(tmp_path):
    times = np.concatenate([[0.0, 2.0], 2.0 + 0.05 * np.arange(1, MEDIAN_WINDOW + 10)])
    text = "t,left_total,right_total\n" + "".join(f"{t:.2f},0,0\n" for t in times)
    path = tmp_path / "log.csv"
    path.write_text(text)
    _rows, issues, _ = read_all(path, LogRules(), chunk_bytes=64)
    assert issues == [(3, "gap")]  # found once 1000 steps gave the median, 0.05 s
    stream = CounterStream(LogRules(), fields=("t", "left_total", "right_total"))
    for number, line in enumerate(text.splitlines()[:50], start=1):
        stream.feed(line, number, 0.0)
    assert stream.issues == []  # not yet known
    assert [(i.line, i.kind) for i in stream.finish()] == [(3, "gap")]  # median of 48 steps


ODD = ["\u0661\u0662", "\uff11\uff12", "\u0663e2", "12\x0c", "\x0b12", "12\xa0", "1\xa02", "1_2"]
"""Values Python's int() or float() read but the file reader's CSV parser refuses: Arabic-Indic
and full-width digits, form feed, vertical tab and no-break space around or inside, ``_``."""


@pytest.mark.parametrize("role", ["t", "stamp_ns", "left_total"])
@pytest.mark.parametrize("separator", [",", " "])
def test_the_live_stream_refuses_the_values_the_file_reader_refuses(tmp_path, role, separator):
    names = ["stamp_ns" if role == "stamp_ns" else "t", "left_total", "right_total"]
    good = {"t": ["0.0", "0.1", "0.2"], "stamp_ns": ["0", "100000000", "200000000"]}[names[0]]
    for k, odd in enumerate(ODD):
        rows = [[good[0], "0", "0"], [good[1], "12", "5"], [good[2], "20", "10"]]
        rows[1][names.index(role)] = odd
        lines = [separator.join(names), *(separator.join(r) for r in rows)]
        path = tmp_path / f"log{k}.csv"
        path.write_text("\n".join(lines) + "\n")
        rows_read, issues, _ = read_all(path, LogRules())
        assert issues == [(3, "number")], odd
        stream = CounterStream(LogRules(), fields=tuple(names))
        got = [stream.feed(line, n, 0.0) for n, line in enumerate(lines, start=1)]
        assert got[2] is None, odd  # skipped, as the file reader skips it
        assert [(i.line, i.kind) for i in stream.issues] == issues, odd
        assert [r[1:3] for r in rows_read] == [got[3][1:]] == [(20, 10)]


@settings(max_examples=30, deadline=None)
@given(
    texts=st.lists(
        st.text(alphabet="0123456789+-.eEinfatyINFATY_ \t\x0c\xa0\u0661\uff11", max_size=7),
        min_size=1,
        max_size=300,
    )
)
def test_read_number_and_read_whole_are_the_file_readers_parse(texts):
    column = pl.Series(texts).str.strip_chars(" \t\r")
    floats = column.cast(pl.Float64, strict=False).to_list()
    wholes = column.cast(pl.Int64, strict=False).to_list()
    for text, want, whole in zip(texts, floats, wholes, strict=True):
        got = read_number(text)
        assert (math.isnan(got) and (want is None or math.isnan(want))) or got == want, text
        assert read_whole(text) == whole, text


@pytest.mark.parametrize(("unit", "per_second"), [("ms", 1000), ("us", 1_000_000)])
def test_a_t_column_in_ms_or_us_reads_as_the_same_log_in_seconds(tmp_path, unit, per_second):
    """The file reader and the live stream divide a millis()/micros() clock into seconds once:
    the times (to the bit, 1050 ms is the float 1.05), counts and issues of the same log in
    seconds, a repeated and a backward time included."""
    clock = [1050, 1300, 1300, 1550, 1500, 1800, 2050]  # ms; 1300 repeats, 1500 goes back
    left, right = [0, 7, 9, 14, 15, 21, 28], [0, 8, 9, 16, 17, 24, 32]
    header = "t,left_total,right_total\n"
    logs = {}
    for name, times in (
        ("s", [c / 1000 for c in clock]),
        (unit, [c * per_second // 1000 for c in clock]),
    ):
        path = tmp_path / f"{name}.csv"
        path.write_text(
            header + "".join(f"{t},{a},{b}\n" for t, a, b in zip(times, left, right, strict=True))
        )
        logs[name] = path
    rules = {name: LogRules(time_unit=name) for name in logs}
    read = {}
    for name, path in logs.items():
        chunks = list(LogReader(path, rules[name]))
        read[name] = (
            np.concatenate([c.times for c in chunks]).tolist(),
            np.concatenate([c.left for c in chunks]).tolist(),
            [(i.line, i.kind) for c in chunks for i in c.issues],
        )
        stream = CounterStream(rules[name], fields=("t", "left_total", "right_total"))
        lines = path.read_text().splitlines()
        fed = [stream.feed(text, k, now=0.0) for k, text in enumerate(lines, start=1)]
        read[name + " live"] = [r for r in fed if r is not None]
    assert read[unit] == read["s"]
    assert read["s"][0] == [1.3, 1.55, 1.8, 2.05] and read["s"][2] == [(4, "time"), (6, "time")]
    assert read[unit + " live"] == read["s live"]
    assert [r[0] for r in read["s live"]] == [1.05, 1.3, 1.55, 1.8, 2.05]
    with pytest.raises(ValueError, match="time_unit must be one of s, ms, us, got 'min'"):
        LogRules(time_unit="min")


@pytest.mark.parametrize("chunk", [64, 4 << 20])
def test_a_wrapping_clock_reads_as_the_same_clock_unwrapped(tmp_path, chunk):
    """micros() across its wrap at 2^32 us: the file reader (in small chunks or one) and the
    live stream give the times, counts and issues of the same log with the clock written
    unwrapped; a reading that is no 32-bit clock's is skipped and reported (rule 2), and a
    step back across the wrap is a time going backwards (rule 3)."""
    wrap = 2**32
    clock = [wrap - 100_000 + 50_000 * k for k in range(8)]  # passes 2^32 at k = 2
    clock[3] = clock[1]  # goes back across the wrap
    counts = [(7 * k, 8 * k) for k in range(8)]
    header = "t,left_total,right_total\n"

    def log(name, times):
        path = tmp_path / name
        rows = "".join(f"{t},{a},{b}\n" for t, (a, b) in zip(times, counts, strict=True))
        path.write_text(header + rows + "12.5,60,70\n" + f"{wrap},61,71\n")
        return path

    wrapped = log("wrapped.csv", [t % wrap for t in clock])
    unwrapped = log("unwrapped.csv", clock)
    results = {}
    for path, wraps in ((wrapped, True), (unwrapped, False)):
        rules = LogRules(time_unit="us", time_wraps=wraps)
        chunks = list(LogReader(path, rules, chunk_bytes=chunk))
        issues = [(i.line, i.kind) for c in chunks for i in c.issues]
        results[path.stem] = (
            np.concatenate([c.times for c in chunks]).tolist(),
            np.concatenate([c.left for c in chunks]).tolist(),
            issues,
        )
        stream = CounterStream(rules, fields=("t", "left_total", "right_total"))
        lines = path.read_text().splitlines()
        results[path.stem + " live"] = [
            stream.feed(text, k, now=0.0) for k, text in enumerate(lines, start=1)
        ]
    want = [(wrap - 100_000 + 50_000 * k) / 1e6 for k in (1, 2, 4, 5, 6, 7)]  # k = 3 went back
    assert results["wrapped"][0] == want and results["wrapped"][1] == [7, 7, 14, 7, 7, 7]
    assert results["wrapped"][2] == [(5, "time"), (10, "range"), (11, "range")]
    assert results["unwrapped"][0:2] == results["wrapped"][0:2]
    assert results["wrapped live"][:9] == results["unwrapped live"][:9]
    assert results["wrapped live"][9:] == [None, None]
