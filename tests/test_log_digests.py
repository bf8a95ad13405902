"""The log reader's results pinned bit for bit: digests of every array (values and dtypes) and
of every issue (line, kind, message) on generated logs with every kind of problem, read whole
and in small chunks. The digests were taken from the reader before it was made faster
(commit 997847f); a speed-up must not change a bit of what the caller sees."""

import dataclasses
import hashlib

import numpy as np
import pytest

from robosurvey.io.logs import COUNTERS, EncoderLog, LogReader, LogRules, read_encoder_log
from robosurvey.robot import PAPER_ROBOT
from robosurvey.units import RPM

FAULTS = ("x", "nan", "inf", "1.5", "", "1_0", "+4", " 7 ", "2e1")


def faulty_log(seed, n, *, cumulative, time_role, counter=None, whitespace=False):
    """A log of ``n`` readings with every kind of problem the rules report: wrong column
    counts, values that are not numbers, counter readings out of range, times that go back or
    repeat, jumps, gaps, blank and comment lines (``time_role``: None, ``t`` or ``stamp_ns``)."""
    rng = np.random.default_rng(seed)
    dt = np.full(n, 0.05)
    dt[rng.integers(0, n, n // 400)] = 3.0  # gaps
    dt[rng.integers(0, n, n // 500)] = -0.2  # backwards
    dt[rng.integers(0, n, n // 600)] = 0.0  # repeats
    t = np.round(np.cumsum(dt) + 100.0, 3)
    steps = rng.integers(-15, 16, (n, 2))
    steps[rng.integers(0, n, n // 300), 0] = 20_000  # jumps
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
        "a87b0313f6578ce8",
    ),
    "i16 counters, stamp_ns": (
        {"seed": 2, "n": 6000, "cumulative": True, "time_role": "stamp_ns", "counter": "i16"},
        LogRules(counter="i16", max_pulse_rate=400.0, max_gap=1.0),
        "b55dc7bf3537657a",
    ),
    "u32 counters, whitespace": (
        {"seed": 3, "n": 6000, "cumulative": True, "time_role": "t", "counter": "u32"},
        LogRules(counter="u32", max_pulse_rate=400.0),
        "a5b90367acf7aebe",
    ),
    "unwrapped counters, no times": (
        {"seed": 4, "n": 6000, "cumulative": True, "time_role": None},
        LIMIT,
        "012641166bc4a6f4",
    ),
    "counts per interval, t": (
        {"seed": 5, "n": 6000, "cumulative": False, "time_role": "t"},
        LIMIT,
        "229d4d1e95211360",
    ),
    "counts per interval, no times": (
        {"seed": 6, "n": 6000, "cumulative": False, "time_role": None},
        LIMIT,
        "23b8e918b0f399a1",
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
    assert digest(log) == "4460a8aec85e3084"
