import dataclasses
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.errors import LogFormatError
from robosurvey.io.logs import (
    COUNTERS,
    CounterStream,
    EncoderLog,
    LogReader,
    parse_columns,
    read_encoder_log,
    rules_for_robot,
)
from robosurvey.odometry.methods import integrate
from robosurvey.odometry.simulator import arc, pivot, simulate, straight
from robosurvey.odometry.streaming import Odometry
from robosurvey.robot import PAPER_ROBOT
from robosurvey.units import RPM

QUAD = dataclasses.replace(PAPER_ROBOT, encoder="quadrature")
LIMITED = dataclasses.replace(PAPER_ROBOT, max_wheel_speed=120 * RPM)
"""The paper's robot with a stated top wheel speed: 120 rpm is 57.7 pulses/s, so at most
15 pulses in a quarter second (14.4 + 1)."""


def simulated_counts():
    program = [straight(QUAD, 1.0), pivot(QUAD, 1.5), arc(QUAD, 0.4, -3.0), straight(QUAD, -0.5)]
    return simulate(program, QUAD)


def counter_log(path, sim, kind, offset, *, whitespace=False, stamp_ns=False):
    bits, low = COUNTERS[kind]
    totals = np.vstack([[0, 0], np.cumsum(sim.counts, axis=0)]) + offset
    wrapped = (totals - low) % 2**bits + low
    sep = " " if whitespace else ","
    time_name = "stamp_ns" if stamp_ns else "t"
    lines = [sep.join([time_name, "left_total", "right_total"])]
    for t, (a, b) in zip(sim.times, wrapped.tolist(), strict=True):
        stamp = str(1_700_000_000_000_000_000 + round(t * 1e9)) if stamp_ns else f"{t:.3f}"
        lines.append(sep.join([stamp, str(a), str(b)]))
    path.write_text("\n".join(lines) + "\n")


@settings(max_examples=16, deadline=None)
@given(
    kind=st.sampled_from(sorted(COUNTERS)),
    offset=st.integers(-(2**33), 2**33),
    whitespace=st.booleans(),
)
def test_wrapping_counters_unwrap_to_the_simulators_pulses(
    tmp_path_factory, kind, offset, whitespace
):
    sim = simulated_counts()
    path = tmp_path_factory.mktemp("log") / "log.txt"
    counter_log(path, sim, kind, offset, whitespace=whitespace)
    log = read_encoder_log(path, counter=kind, spec=QUAD)
    assert log.issues == ()
    np.testing.assert_array_equal(log.left, sim.counts[:, 0])
    np.testing.assert_array_equal(log.right, sim.counts[:, 1])
    np.testing.assert_allclose(log.times, sim.times, atol=5e-4)
    poses = integrate(log.left, log.right, QUAD)
    np.testing.assert_array_equal(poses, integrate(sim.counts[:, 0], sim.counts[:, 1], QUAD))


def test_nanosecond_stamps_and_renamed_columns(tmp_path):
    sim = simulated_counts()
    path = tmp_path / "log.csv"
    counter_log(path, sim, "u32", 5, stamp_ns=True)
    text = path.read_text().replace("left_total", "enc_l").replace("right_total", "enc_r")
    path.write_text(text)
    log = read_encoder_log(
        path, columns=parse_columns("left_total=enc_l,right_total=enc_r"), counter="u32"
    )
    np.testing.assert_array_equal(log.left, sim.counts[:, 0])
    np.testing.assert_allclose(log.times - 1.7e9, sim.times, atol=1e-6)


LOG = """\
# a microcontroller log
t,left_total,right_total
0.00,65530,100
0.25,65534,104
0.50,2,108
0.75,6,112,9
1.00,x,116
0.90,10,116
1.25,14,120
2.25,18,124
2.50,4000,128
2.75,4004,132
"""


def test_malformed_lines_are_reported_and_skipped_and_nothing_after_is_lost(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text(LOG)
    log = read_encoder_log(path, counter="u16", spec=LIMITED, max_gap=0.5)
    issues = [(i.line, i.kind) for i in log.issues]
    assert issues == [(6, "columns"), (7, "number"), (10, "gap"), (11, "jump")]
    # the readings of lines 3, 4, 5, 8, 9, 10, 11, 12 give 7 intervals; line 8 (t = 0.90)
    # is after line 5 (0.50) once lines 6 and 7 are gone, so time does not go backwards
    np.testing.assert_array_equal(log.lines, [4, 5, 8, 9, 10, 11, 12])
    np.testing.assert_array_equal(log.left, [4, 4, 8, 4, 4, 0, 4])  # the jump is not integrated
    np.testing.assert_array_equal(log.right, [4, 4, 8, 4, 4, 0, 4])
    assert log.skipped == 2
    assert log.summary() == (
        "7 intervals read; wrong column count: 1, not a number: 1, "
        "impossible jump (not integrated): 1, gap: 1"
    )
    with pytest.raises(LogFormatError, match="line 6: expected 3 columns, got 4"):
        read_encoder_log(path, counter="u16", spec=LIMITED, strict=True)


def test_a_log_of_one_interval_says_so_in_the_singular(tmp_path):
    """The summary said '1 intervals read'."""
    path = tmp_path / "log.csv"
    path.write_text("t,left_total,right_total\n0,0,0\n0.25,3,3\n")
    assert read_encoder_log(path).summary() == "1 interval read"


def test_without_a_stated_top_speed_no_interval_is_rejected(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text(LOG)
    log = read_encoder_log(path, counter="u16", spec=PAPER_ROBOT, max_gap=0.5)
    assert [(i.line, i.kind) for i in log.issues] == [(6, "columns"), (7, "number"), (10, "gap")]
    np.testing.assert_array_equal(log.left, [4, 4, 8, 4, 4, 3982, 4])
    # the nominal speed (60 rpm, 7.2 pulses an interval) is not a limit; a stated one is
    assert PAPER_ROBOT.p_max < 8 and LIMITED.max_pulse_rate * 0.25 + 1 == pytest.approx(
        15.43, abs=0.01
    )


def test_time_going_backwards_is_skipped(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("t,left,right\n0.25,1,1\n0.5,2,2\n0.4,3,3\n0.75,4,4\n")
    log = read_encoder_log(path)
    assert [(i.line, i.kind) for i in log.issues] == [(4, "time")]
    np.testing.assert_array_equal(log.left, [1, 2, 4])
    np.testing.assert_allclose(log.times, [0.0, 0.25, 0.5, 0.75])


def test_an_unwrapped_counter_shows_as_a_jump(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("left_total,right_total\n65534,0\n65535,1\n0,2\n1,3\n")
    log = read_encoder_log(path, spec=LIMITED)  # no --counter given
    assert [(i.line, i.kind) for i in log.issues] == [(4, "jump")]
    assert "counter that wrapped" in log.issues[0].message
    assert "max_wheel_speed 120 rpm" in log.issues[0].message
    np.testing.assert_array_equal(log.left, [1, 0, 1])  # rejected, not integrated
    fixed = read_encoder_log(path, spec=LIMITED, counter="u16")
    np.testing.assert_array_equal(fixed.left, [1, 1, 1])


def test_counter_values_outside_the_counter_are_skipped_and_reported(tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("left_total,right_total\n1,1\n70000,2\n3,3\n")
    log = read_encoder_log(path, counter="u16")
    assert [(i.line, i.kind) for i in log.issues] == [(3, "range")]
    assert "does not fit a u16 counter (0 to 65535)" in log.issues[0].message
    np.testing.assert_array_equal(log.left, [2])
    with pytest.raises(LogFormatError, match="line 3: counter reading"):
        read_encoder_log(path, counter="u16", strict=True)


def test_streaming_reader_agrees_with_the_batch_reader(tmp_path):
    sim = simulated_counts()
    path = tmp_path / "log.csv"
    counter_log(path, sim, "i16", 30_000)
    text = path.read_text().splitlines()
    text.insert(5, "not,a,reading")
    path.write_text("\n".join(text) + "\n")
    batch = read_encoder_log(path, counter="i16", spec=QUAD)
    poses = integrate(batch.left, batch.right, QUAD)
    rules = rules_for_robot(QUAD, counter="i16")
    stream = CounterStream(rules, fields=("t", "left_total", "right_total"))
    streamed = [stream.feed(line, n, 0.0) for n, line in enumerate(text, start=1)]
    readings = [item for item in streamed if item is not None]
    np.testing.assert_array_equal([r[1] for r in readings[1:]], batch.left)
    np.testing.assert_array_equal([r[2] for r in readings[1:]], batch.right)
    np.testing.assert_array_equal([r[0] for r in readings], batch.times)
    odometry = Odometry(QUAD)
    got = [odometry.pose] + [odometry.update_signed(a, b) for _, a, b in readings[1:]]
    np.testing.assert_array_equal(got, poses)  # the streaming odometry agrees bitwise
    assert [(i.line, i.kind) for i in stream.issues] == [(6, "number")]
    assert [(i.line, i.kind) for i in batch.issues] == [(6, "number")]


@pytest.mark.parametrize(
    ("content", "kwargs", "message"),
    [
        ("", {}, "empty log"),
        ("a,b\n1,2\n", {}, "expected columns left,right"),
        ("left,right\n", {}, "no usable readings"),
        ("left,right\n1,2\n", {"columns": {"left": "L"}}, "column 'L' (for left) not found"),
        ("left,right\n1,2\n", {"counter": "u64"}, "counter must be one of"),
    ],
)
def test_bad_logs(tmp_path, content, kwargs, message):
    path = tmp_path / "log.csv"
    path.write_text(content)
    with pytest.raises(LogFormatError, match=message.replace("(", r"\(").replace(")", r"\)")):
        read_encoder_log(path, **kwargs)
    with pytest.raises(LogFormatError, match="cannot read log"):
        read_encoder_log(tmp_path / "missing.csv")
    with pytest.raises(LogFormatError, match="role=name"):
        parse_columns("left")


def test_a_negative_count_from_a_single_channel_encoder_names_its_line(tmp_path):
    """Single-channel encoders count without sign (rule 7): the reader refuses a negative
    count per interval, naming the file's line whatever chunk it falls in."""
    from robosurvey.io.logs import EncoderLog, LogReader

    path = tmp_path / "log.csv"
    rows = [f"{0.25 * i:g},{-3 if i == 148 else 2},3" for i in range(200)]
    path.write_text("t,left,right\n" + "\n".join(rows) + "\n")  # row i on line i + 2
    expected = re.escape(
        f"{path}: line 150: counts (-3, 3) include a negative one, but the robot 'paper' has a "
        "single-channel encoder"
    )
    with pytest.raises(LogFormatError, match=expected) as raised:
        read_encoder_log(path, spec=PAPER_ROBOT)
    assert raised.value.line == 150
    with pytest.raises(LogFormatError, match=expected):
        EncoderLog.gather(LogReader(path, rules_for_robot(PAPER_ROBOT), chunk_bytes=256))
    # signed encoders, or no robot, read it
    for spec in (QUAD, None):
        log = read_encoder_log(path, spec=spec)
        assert log.left[148] == -3 and log.lines[148] == 150 and log.issues == ()
    # cumulative counters are differenced: their steps are signed whatever the encoder
    totals = tmp_path / "totals.csv"
    totals.write_text("t,left_total,right_total\n0,10,10\n0.25,12,13\n0.5,9,16\n")
    log = read_encoder_log(totals, spec=PAPER_ROBOT)
    np.testing.assert_array_equal(log.left, [2, -3])


@pytest.mark.parametrize("counter", ["u16", "i16", "u32", "i32"])
def test_counter_readings_are_parsed_in_the_counters_type_and_one_past_its_range_reported(
    tmp_path, counter
):
    from robosurvey.io.logs import COUNTERS
    from robosurvey.io.logs.chunks import open_log, parse_block

    bits, low = COUNTERS[counter]
    high = low + 2**bits - 1
    good = f"left_total,right_total\n{high - 1},{low}\n{high},{low + 1}\n{low},{high}\n"
    path = tmp_path / "log.csv"
    path.write_text(good)
    layout, blocks = open_log(path, {})
    readings, _, count = parse_block(next(blocks), 2, layout, counter=counter)
    kind = {"u": "uint", "i": "int"}[counter[0]]
    assert count == 3 and readings.left.dtype == np.dtype(f"{kind}{bits}")
    log = read_encoder_log(path, counter=counter)
    assert log.issues == ()
    np.testing.assert_array_equal(log.left, [1, 1])  # high - 1 -> high -> low: wraps by one
    np.testing.assert_array_equal(log.right, [1, -2])  # low + 1 -> high: wraps back by two
    assert log.left.dtype == np.int64 and log.right.dtype == np.int64
    path.write_text(good + f"{high + 1},{high}\n{low},{low - 1}\n{low + 1},{high}\n")
    log = read_encoder_log(path, counter=counter)
    assert [(i.line, i.kind) for i in log.issues] == [(5, "range"), (6, "range")]
    np.testing.assert_array_equal(log.left, [1, 1, 1])
    np.testing.assert_array_equal(log.right, [1, -2, 0])


@pytest.mark.parametrize("chunk", [64, 5000, 1 << 22])
def test_a_log_read_through_a_pipe_gives_what_the_file_gives(tmp_path, chunk):
    import os
    import threading

    from robosurvey.io.logs import EncoderLog, LogReader, rules_for_robot

    path = tmp_path / "log.csv"
    counter_log(path, simulated_counts(), "u16", 65000)
    lines = path.read_text().splitlines()
    lines.insert(20, "# " + "a note longer than the look-ahead " * 300)  # 10 kB
    lines.insert(50, "1.0,2")  # a line short of a column, line 51
    path.write_text("\n".join(lines))  # and the last line without its newline: cut
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    feeder = threading.Thread(target=lambda: pipe.write_bytes(path.read_bytes()))
    feeder.start()
    rules = rules_for_robot(QUAD, counter="u16")
    piped = EncoderLog.gather(LogReader(pipe, rules, chunk_bytes=chunk))
    feeder.join()
    read = EncoderLog.gather(LogReader(path, rules, chunk_bytes=chunk))
    assert [(i.line, i.kind) for i in piped.issues] == [(51, "columns"), (len(lines), "cut")]
    assert piped.issues == read.issues and len(read.left) == len(lines) - 5
    for name in ("left", "right", "lines", "times"):
        np.testing.assert_array_equal(getattr(piped, name), getattr(read, name))


CUT = "t,left_total,right_total\n0.05,2000,2000\n0.10,2020,2022\n0.15,2040,20"
"""A serial capture stopped while the robot printed its fourth line: ``20`` of ``2042``."""


def _read_piped(path, tmp_path, **kwargs):
    import os
    import threading

    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    feeder = threading.Thread(target=lambda: pipe.write_bytes(path.read_bytes()))
    feeder.start()
    chunks = list(LogReader(pipe, rules_for_robot(None), **kwargs))
    feeder.join()
    pipe.unlink()
    return chunks


def test_a_last_line_without_a_line_end_is_reported_and_not_integrated(tmp_path):
    """The cut line's 20 was integrated as -2002 pulses, silently: now it is reported by its
    line and not used, in the whole log, and chunk by chunk when the cut line is a block of
    its own (the chunk before it ends at a line end, which is not a cut), from a file and
    from a pipe."""
    path = tmp_path / "cut.csv"
    path.write_text(CUT)
    log = read_encoder_log(path)
    assert [(i.line, i.kind) for i in log.issues] == [(4, "cut")]
    assert "line 4: no line end: the log may have been cut" in str(log.issues[0])
    assert log.left.tolist() == [20] and log.right.tolist() == [22] and log.skipped == 1
    assert log.summary() == "1 interval read; last line without a line end (not used): 1"
    boundary = CUT.rfind("\n") + 1  # the first block ends at the last line end
    for chunks in (
        list(LogReader(path, rules_for_robot(None), chunk_bytes=boundary)),
        _read_piped(path, tmp_path, chunk_bytes=boundary),
    ):
        assert len(chunks) == 2 and not chunks[0].issues and len(chunks[1]) == 0
        assert [(i.line, i.kind) for i in chunks[1].issues] == [(4, "cut")]
        assert [c.left.tolist() for c in chunks] == [[20], []]
    with pytest.raises(LogFormatError, match="line 4: no line end"):
        read_encoder_log(path, strict=True)


def test_a_whole_last_line_without_a_line_end_is_not_used_either(tmp_path):
    """A number cut short cannot be told from a whole one: a last line that looks whole is
    reported and not used too; with its line end it is read, and a log whose every line
    ends is read as before. A last comment or blank line without a line end is no issue."""
    path = tmp_path / "log.csv"
    whole = CUT + "42"
    path.write_text(whole)
    log = read_encoder_log(path)
    assert [(i.line, i.kind) for i in log.issues] == [(4, "cut")] and log.left.sum() == 20
    path.write_text(whole + "\n")
    log = read_encoder_log(path)
    assert log.issues == () and log.left.tolist() == [20, 20] and log.right.sum() == 42
    for last in ("# stopped", "   "):
        path.write_text(whole + "\n" + last)
        assert read_encoder_log(path, strict=True).left.tolist() == [20, 20]
    path.write_text(whole.replace(",", " "))  # whitespace-separated
    assert [(i.line, i.kind) for i in read_encoder_log(path).issues] == [(4, "cut")]


def test_a_log_with_two_time_columns_uses_the_one_named(tmp_path):
    """A log with both t and stamp_ns was read by stamp_ns without a word (even when
    --columns named t): now refused unless one is named, and the named one is used."""
    path = tmp_path / "both.csv"
    path.write_text(
        "t,stamp_ns,left,right\n0,5000000000,1,1\n0.25,5500000000,2,2\n0.5,6000000000,3,3\n"
    )
    with pytest.raises(
        LogFormatError,
        match=r"line 1: the log has two time columns, 't' \(t, seconds\) and 'stamp_ns' "
        r"\(stamp_ns, nanoseconds\); name the one to use: --columns stamp_ns=stamp_ns or "
        r"--columns t=t",
    ):
        read_encoder_log(path)
    by_t = read_encoder_log(path, columns={"t": "t"})
    by_stamp = read_encoder_log(path, columns={"stamp_ns": "stamp_ns"})
    assert by_t.times.tolist() == [-0.25, 0.0, 0.25, 0.5]
    assert by_stamp.times.tolist() == [4.5, 5.0, 5.5, 6.0]
    renamed = tmp_path / "renamed.csv"
    renamed.write_text(path.read_text().replace("t,stamp_ns", "time,stamp_ns", 1))
    assert read_encoder_log(renamed, columns={"t": "time"}).times.tolist() == [
        -0.25,
        0.0,
        0.25,
        0.5,
    ]


def test_a_stamp_beyond_64_bits_is_named_with_its_line(tmp_path):
    """A stamp_ns beyond int64 was reported as "not a whole number": the file reader (whole
    and in chunks) and the live stream now name the value and the line, and say the range."""
    big, small = "99999999999999999999", "-9223372036854775809"
    lines = [
        "stamp_ns,left_total,right_total",
        "1000000000,0,0",
        f"{big},1,1",
        "1250000000,2,2",
        f"{small},3,3",
        "1.5,4,4",  # not whole: the general message, as before
        "1500000000,5,5",
    ]
    path = tmp_path / "log.csv"
    path.write_text("\n".join(lines) + "\n")
    wanted = [
        (
            3,
            f"stamp_ns {big} is beyond 64-bit integer nanoseconds (-9223372036854775808 to "
            "9223372036854775807, the years 1677 to 2262)",
        ),
        (5, f"stamp_ns {small} is beyond 64-bit integer nanoseconds"),
        (6, "a value is not a number, or a count or stamp_ns is not a whole number"),
    ]
    stream = CounterStream(rules_for_robot(QUAD), fields=("stamp_ns", "left_total", "right_total"))
    for n, line in enumerate(lines, start=1):
        stream.feed(line, n, 0.0)
    for issues in (
        read_encoder_log(path).issues,
        EncoderLog.gather(LogReader(path, rules_for_robot(QUAD), chunk_bytes=40)).issues,
        stream.issues,
    ):
        assert [i.line for i in issues] == [3, 5, 6]
        assert all(i.kind == "number" for i in issues)
        for issue, (line, text) in zip(issues, wanted, strict=True):
            assert str(issue).startswith(f"line {line}: {text}"), str(issue)
    assert read_encoder_log(path).left.tolist() == [2, 3]  # the lines around them are kept
    with pytest.raises(LogFormatError, match=f"line 3: stamp_ns {big} is beyond"):
        read_encoder_log(path, strict=True)


def test_a_counter_step_no_16_bit_counter_makes_is_reported(tmp_path):
    """With no jump limit and no --counter, a u16 counter wrapping from 65530 to 5 moved the
    paper robot 138 m back in 0.25 s without a word: now a 'step' issue (rule 5), integrated as
    read; 32767 is no issue, and a wrapping counter or a jump limit settle it as before."""
    path = tmp_path / "log.csv"
    path.write_text("t,left_total,right_total\n0,65530,0\n0.25,5,32767\n0.5,6,-1\n0.75,7,32767\n")
    log = read_encoder_log(path)
    assert [(i.line, i.kind) for i in log.issues] == [(3, "step"), (4, "step"), (5, "step")]
    assert str(log.issues[0]).startswith(
        "line 3: counter step (-65525, 32767) pulses is 32768 or more, more than a 16-bit "
        "counter can step"
    )
    assert log.left.tolist() == [-65525, 1, 1]  # integrated as read
    assert "counter step of 2^15 or more (integrated): 3" in log.summary()
    quiet = tmp_path / "quiet.csv"
    quiet.write_text("t,left_total,right_total\n0,0,0\n0.25,32767,-32767\n0.5,0,0\n")
    assert read_encoder_log(quiet).issues == ()
    wrapped = tmp_path / "u16.csv"
    wrapped.write_text("t,left_total,right_total\n0,65530,0\n0.25,5,1\n")
    assert read_encoder_log(wrapped, counter="u16").left.tolist() == [11]
    assert [i.kind for i in read_encoder_log(wrapped, spec=LIMITED).issues] == ["jump"]
    with pytest.raises(LogFormatError, match="line 3: counter step"):
        read_encoder_log(wrapped, strict=True)
