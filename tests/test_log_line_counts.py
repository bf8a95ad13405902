"""A block's line count and line numbers when the newlines are not counted.

The fast path of ``parse_block`` takes a block's line count from polars' row count: polars
refuses a line with too many or too few fields and reads a blank line (or one of blanks, or
of commas) as nulls, so a parse with no error and no null has a row for every line. These
tests hold polars to that, case by case, against the line-structure path (the block's lines
found in numpy, independently of polars), alone (in comma- and whitespace-separated logs)
and across blocks.
"""

import numpy as np
import pytest

import robosurvey.io.logs as logs
from robosurvey.io.logs import chunks
from robosurvey.io.logs.chunks import open_log, parse_block

ODD = {
    "blank": b"\n",
    "two blanks": b"\n\n",
    "blanks": b"   \n",
    "tab": b"\t\n",
    "crlf": b"0.12,5,6\r\n",
    "crlf blank": b"\r\n",
    "lone cr": b"0.12,5,6\r0.13,5,6\n",
    "cr line": b"\r\n\r\n",
    "commas": b",,\n",
    "one comma": b",\n",
    "nul": b"\x00\n",
    "quoted": b'"0.12",5,6\n',
    "quoted newline": b'"0.12\n",5,6\n',
    "extra field": b"0.12,5,6,7\n",
    "trailing comma": b"0.12,5,6,\n",
    "short": b"0.12,5\n",
    "blank value": b"0.12,,6\n",
    "space value": b"0.12, 5,6\n",
    "nan": b"nan,5,6\n",
    "inf": b"inf,5,6\n",
    "plus": b"+0.12,+5,6\n",
    "exponent": b"1.2e-1,5,6\n",
    "hex": b"0x1,5,6\n",
    "underscore": b"0.12,1_0,6\n",
    "out of range": b"0.12,70000,6\n",
    "negative": b"0.12,-5,6\n",
    "form feed": b"\x0c\n",
    "not utf-8": b"\xff\xfe\n",
    "bom": b"\xef\xbb\xbf0.12,5,6\n",
    "long": b"0.12,5," + b"6" * 5000 + b"\n",
}
GOOD = b"".join(b"%.2f,%d,%d\n" % (0.05 * k, k, 2 * k) for k in range(40))


def slow_path(monkeypatch):
    """parse_block with polars' typed parse refused: every block takes the line structure."""
    monkeypatch.setattr(chunks, "_typed", lambda *args: None)


def same_readings(a, b):
    np.testing.assert_array_equal(a.lines, b.lines)
    for x, y in ((a.time, b.time), (a.left, b.left), (a.right, b.right)):
        np.testing.assert_array_equal(np.asarray(x, float), np.asarray(y, float))


@pytest.mark.parametrize("sep", [b",", b" "])  # a whitespace log is made comma-separated first
@pytest.mark.parametrize("counter", ["u16", None])
@pytest.mark.parametrize("where", ["first", "middle", "last"])
@pytest.mark.parametrize("case", sorted(ODD))
def test_a_block_counts_its_lines_and_numbers_its_readings_as_the_line_structure_does(
    tmp_path, monkeypatch, case, where, counter, sep
):
    odd, good = ODD[case].replace(b",", sep), GOOD.replace(b",", sep)
    body = {"first": odd + good, "middle": good + odd + good, "last": good + odd}
    path = tmp_path / "log.csv"
    path.write_bytes(b"t,left_total,right_total\n".replace(b",", sep) + body[where])
    layout, blocks = open_log(path, {})
    assert layout.whitespace == (sep == b" ")
    block = next(blocks)
    readings, issues, count = parse_block(block, 2, layout, counter=counter)
    assert count == block.count(b"\n")
    slow_path(monkeypatch)
    want, want_issues, want_count = parse_block(block, 2, layout, counter=counter)
    assert count == want_count
    assert [(i.line, i.kind) for i in issues] == [(i.line, i.kind) for i in want_issues]
    same_readings(readings, want)


@pytest.mark.parametrize("chunk", [64, 700, 1 << 22])
def test_odd_lines_anywhere_keep_every_later_line_number(tmp_path, monkeypatch, chunk):
    """A log with every odd line at random places, read in blocks of several sizes: the
    issues and readings (their line numbers) are those of the line-structure path."""
    rng = np.random.default_rng(chunk)
    k = 0
    parts = []
    for case in rng.permutation(sorted(ODD)):
        for _ in range(int(rng.integers(0, 6))):  # good lines, their times increasing
            k += 1
            parts.append(b"%.2f,%d,%d\n" % (0.05 * k, k, 2 * k))
        parts.append(ODD[case])
    path = tmp_path / "log.csv"
    path.write_bytes(
        b"t,left_total,right_total\n"
        + b"".join(parts)
        + b"%.2f,1,2\n%.2f,1,2" % (0.05 * k + 8, 0.05 * k + 9)
    )

    def read():
        rules = logs.rules_for_robot(None, counter="u16")
        reader = logs.LogReader(path, rules, chunk_bytes=chunk)
        got = list(reader)
        return [(i.line, i.kind) for c in got for i in c.issues], np.concatenate(
            [c.lines for c in got]
        )

    issues, lines = read()
    slow_path(monkeypatch)
    want_issues, want_lines = read()
    assert issues == want_issues
    np.testing.assert_array_equal(lines, want_lines)
    last = path.read_bytes().count(b"\n") + 1  # the last line, without its newline: cut
    assert issues[-1] == (last, "cut") and lines[-1] == last - 1
