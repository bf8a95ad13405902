"""The log reader's results pinned bit for bit: digests of every array (values and dtypes) and
of every issue (line, kind, message) on generated logs with every kind of problem, read whole
and in small chunks. The digests were taken from the reader before it was made faster
(commit 997847f; the per-interval log with times from main at d87ac2d, whose rule 3 gives a
repeated time's pulses to the next interval); a speed-up must not change a bit of what the
caller sees."""

import dataclasses
import hashlib
import mmap

import numpy as np
import pytest

from robosurvey.io.logs import COUNTERS, EncoderLog, LogReader, LogRules, read_encoder_log
from robosurvey.io.logs.columns import Columns, fresh_array
from robosurvey.robot import PAPER_ROBOT
from robosurvey.units import RPM

FAULTS = ("x", "nan", "inf", "1.5", "", "1_0", "+4", " 7 ", "2e1")


def faulty_log(seed, n, *, cumulative, time_role, counter=None, whitespace=False):
    """A log of ``n`` readings with every kind of problem the rules report: wrong column
    counts, values that are not numbers, counter readings out of range, times that go back or
    repeat, jumps, gaps, blank and comment lines (``time_role``: None, ``t`` or ``stamp_ns``)."""
    rng = np.random.default_rng(seed)
    dt = np.full(n, 0.05)
    dt[rng.integers(0, n, n // 400)] = rng.choice([0.26, 0.3, 3.0], n // 400)  # gaps
    dt[rng.integers(0, n, n // 500)] = -0.2  # backwards
    dt[rng.integers(0, n, n // 600)] = 0.0  # repeats
    t = np.round(np.cumsum(dt) + 100.0, 3)
    steps = rng.integers(-15, 16, (n, 2))
    jumps = rng.integers(0, n, n // 300)
    steps[jumps, jumps % 2] = rng.choice([22, -23, 20_000], len(jumps))  # jumps, small and large
    if cumulative:
        values = np.cumsum(steps, axis=0) + 30_000
        if counter is not None:
            bits, low = COUNTERS[counter]
            values = (values - low) % 2**bits + low
            values[rng.integers(0, n, n // 700), 1] = low + 2**bits + 5  # out of range
    else:
        values = steps
    names = [time_role] if time_role else []
    names += ["left_total", "right_total"] if cumulative else ["left", "right"]
    rows = [[str(a), str(b)] for a, b in values.tolist()]
    if time_role == "t":
        stamps = [f"{x:.3f}" for x in t.tolist()]
    elif time_role == "stamp_ns":
        stamps = [str(1_700_000_000_000_000_000 + round(x * 1e9)) for x in t.tolist()]
    if time_role:
        rows = [[s, *r] for s, r in zip(stamps, rows, strict=True)]
    for k in rng.integers(0, n, n // 250):  # values that are not numbers
        rows[k][rng.integers(0, len(names))] = FAULTS[rng.integers(0, len(FAULTS))]
    for k in rng.integers(0, n, n // 350):  # wrong column counts
        rows[k] = rows[k][:-1] if rng.integers(0, 2) else [*rows[k], "9"]
    sep = " " if whitespace else ","
    lines = ["# a pinned log", sep.join(names)]
    extra = set(rng.integers(0, n, n // 450).tolist())
    for k, row in enumerate(rows):
        if k in extra:
            lines.append(("", "# a note", "   ")[k % 3])
        lines.append(sep.join(row))
    return "\n".join(lines) + "\n"


def digest(log):
    """One digest of everything the caller sees of ``log`` (arrays: dtype, shape, whether
    writable, values)."""
    h = hashlib.sha256()
    for values in (log.left, log.right, log.lines, log.times):
        if values is None:
            h.update(b"none")
            continue
        h.update(f"{values.dtype.str}{values.shape}{values.flags.writeable}".encode())
        h.update(np.ascontiguousarray(values).tobytes())
    for issue in log.issues:
        h.update(f"{issue.line}|{issue.kind}|{issue.message}\n".encode())
    h.update(str(log.cumulative).encode())
    return h.hexdigest()[:16]


ROBOT = dataclasses.replace(PAPER_ROBOT, encoder="quadrature", max_wheel_speed=900 * RPM)
LIMIT = LogRules(max_pulse_rate=400.0, interval=0.05)
CASES = {
    # name: (log arguments, rules, pinned digest)
    "u16 counters, t, 300k lines (two blocks)": (
        {"seed": 1, "n": 300_000, "cumulative": True, "time_role": "t", "counter": "u16"},
        LogRules(counter="u16", max_pulse_rate=400.0),
        "55d9d75e7b72c624",
    ),
    "i16 counters, stamp_ns": (
        {"seed": 2, "n": 6000, "cumulative": True, "time_role": "stamp_ns", "counter": "i16"},
        LogRules(counter="i16", max_pulse_rate=400.0, max_gap=1.0),
        "a1ae678a0203d491",
    ),
    "u32 counters, whitespace": (
        {"seed": 3, "n": 6000, "cumulative": True, "time_role": "t", "counter": "u32"},
        LogRules(counter="u32", max_pulse_rate=400.0),
        "2c44fe6fef248aca",
    ),
    "unwrapped counters, no times": (
        {"seed": 4, "n": 6000, "cumulative": True, "time_role": None},
        LIMIT,
        "1584f5c8dd76ba88",
    ),
    "counts per interval, t": (
        {"seed": 5, "n": 6000, "cumulative": False, "time_role": "t"},
        LIMIT,
        "abbbc130bdeb1202",
    ),
    "counts per interval, no times": (
        {"seed": 6, "n": 6000, "cumulative": False, "time_role": None},
        LIMIT,
        "0fd40031767f9ab5",
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_readers_results_are_unchanged_bit_for_bit(tmp_path, name):
    arguments, rules, pinned = CASES[name]
    path = tmp_path / "log.csv"
    path.write_text(faulty_log(**arguments, whitespace="whitespace" in name))
    whole = EncoderLog.gather(LogReader(path, rules))
    assert {name: digest(whole)} == {name: pinned}
    small = 4096 if arguments["n"] < 10_000 else 1 << 16
    chunked = EncoderLog.gather(LogReader(path, rules, chunk_bytes=small))
    assert digest(chunked) == pinned


def test_the_public_reading_is_unchanged(tmp_path):
    """Through the public function, with a robot's jump limit (its top wheel speed)."""
    path = tmp_path / "log.csv"
    path.write_text(faulty_log(7, 20_000, cumulative=True, time_role="t", counter="u16"))
    log = read_encoder_log(path, counter="u16", spec=ROBOT)
    assert any(i.kind == "jump" for i in log.issues)
    assert digest(log) == "5a9dc522f811cd51"


def test_the_whole_logs_arrays_grow_when_the_first_chunk_was_sparse(tmp_path):
    """The arrays are sized from the first chunk's density: a first chunk of long comments
    and few readings sizes them short, and they grow without losing a value."""
    path = tmp_path / "log.csv"
    text = faulty_log(8, 3000, cumulative=True, time_role="t", counter="u16")
    lines = text.split("\n")  # a comment, the header, then readings: notes after three
    notes = [f"# {'a long note ' * 15}{k}" for k in range(20)]
    path.write_text("\n".join(lines[:5] + notes + lines[5:]))
    rules = LogRules(counter="u16", max_pulse_rate=400.0)
    whole = EncoderLog.gather(LogReader(path, rules))
    grown = EncoderLog.gather(LogReader(path, rules, chunk_bytes=4096))
    assert digest(grown) == digest(whole)
    assert len(whole.left) > 2900


def test_columns_hand_out_slots_that_keep_their_values_as_the_arrays_grow():
    columns = Columns(lambda n: 1)  # sized for one interval: every take grows the arrays
    taken = []
    for k in range(1, 6):
        slots = columns.take(k, timed=True)
        slots.left[:] = slots.right[:] = slots.lines[:] = np.arange(k) + 10 * k
        slots.times[:] = np.arange(k) + 0.5 * k
        taken.append(slots)
    result = columns.result(start=-1.0)
    want = np.concatenate([np.arange(k) + 10 * k for k in range(1, 6)])
    for values in (result.left, result.right, result.lines):
        np.testing.assert_array_equal(values, want)
    times = np.concatenate([[-1.0], *[np.arange(k) + 0.5 * k for k in range(1, 6)]])
    np.testing.assert_array_equal(result.times, times)
    np.testing.assert_array_equal(taken[0].left, [10])  # an early slot still holds its value
    assert Columns(lambda n: n).result(start=None) is None


def test_large_arrays_are_fresh_writable_memory():
    values = fresh_array(np.int64, 1 << 18)  # 2 MiB: mapped where the platform can
    if hasattr(mmap, "MAP_ANONYMOUS"):
        assert isinstance(values.base, memoryview)  # of its own mmap, not numpy's allocator
        assert isinstance(values.base.obj, mmap.mmap)
    values[:] = np.arange(1 << 18)
    assert values.flags.writeable and values.dtype == np.int64 and values[-1] == (1 << 18) - 1
    assert fresh_array(np.int64, 1000).base is None  # small: np.empty
