"""One rule for blank and comment lines (io.text.is_skipped), the same verdict from every text
reader: a line is skipped by all of them or is a bad line to all of them."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.coverage.grid import Grid
from robosurvey.errors import RobosurveyError
from robosurvey.io.fields import read_cell_values, read_shapes
from robosurvey.io.logs import CounterStream, read_encoder_log, rules_for_robot
from robosurvey.io.optiodom import read_metadata, read_run
from robosurvey.io.paths import read_path_csv
from robosurvey.io.returns import read_return_errors
from robosurvey.io.text import is_skipped, skipped_lines
from robosurvey.robot import PAPER_ROBOT

# lines the old readers disagreed on: blanks before '#' made a bad line in a comma log's
# block reader and in an OptiOdom run, a comment everywhere else
LINES = [
    "",
    "   ",
    "\t",
    " \r",
    "#",
    "# a note",
    "  # a note",
    "\t# a note",
    " \t #,1,2",
    "#1,2,3",
    "x # a note",
    "1,2 # a note",
    ",,",
    ", ,",
    "\x0c",
    '"#",1',
    "junk",
]

GRID = Grid(rows=4, cols=4, cell_size=0.3)


def _path(tmp, line):
    return read_path_csv(_file(tmp, "p.csv", f"row,col\n0,0\n{line}\n0,1\n"), GRID).tolist()


def _returns(tmp, line):
    body = f"direction,x_error_m,y_error_m\ncw,0.01,0.02\n{line}\nccw,0.01,0.0\n"
    return [a.tolist() for a in read_return_errors(_file(tmp, "e.csv", body))]


def _run(tmp, line):
    body = f"0,0,0,0,0,0\n0.05,0.1,0,0,10,10\n{line}\n0.1,0.2,0,0,10,10\n"
    return read_run(_file(tmp, "x_run-01.csv", body)).ticks.tolist()


def _metadata(tmp, line):
    body = f"ngear,1\nencRes,1024\n{line}\nLi,0.3\nDi,0.1,0.1\nL,1\n"
    return read_metadata(_file(tmp, "x_metadata.csv", body))


def _log(separator):
    def read(tmp, line):
        rows = ["t,left,right", "0,0,0", line, "0.25,1,2", "0.5,1,2"]
        if separator != ",":
            rows = [r.replace(",", separator) if r != line else r for r in rows]
        log = read_encoder_log(_file(tmp, "log.csv", "\n".join(rows) + "\n"), spec=PAPER_ROBOT)
        if log.issues:
            raise RobosurveyError(str(log.issues[0]))
        return log.left.tolist(), log.right.tolist()

    return read


def _live(tmp, line):
    stream = CounterStream(rules_for_robot(PAPER_ROBOT), fields=("t", "left_total", "right_total"))
    got = [stream.feed(text, n, 0.0) for n, text in enumerate(["0,0,0", line, "0.25,1,2"], 1)]
    if stream.issues:
        raise RobosurveyError(str(stream.issues[0]))
    return [g for g in got if g is not None]


def _mask(tmp, line):
    return read_cell_values(_file(tmp, "m.csv", f"1,1\n{line}\n1,0\n"), kind="mask").tolist()


def _wkt(tmp, line):
    body = f"POLYGON ((0 0, 1 0, 1 1, 0 1, 0 0))\n{line}\nPOLYGON ((2 0, 3 0, 3 1, 2 1, 2 0))\n"
    return str(read_shapes(_file(tmp, "a.wkt", body)))


def _file(tmp, name, text):
    path = tmp / name
    path.write_bytes(text.encode())
    return path


READERS = {
    "path csv": _path,
    "return errors": _returns,
    "optiodom run": _run,
    "optiodom metadata": _metadata,
    "comma log": _log(","),
    "whitespace log": _log(" "),
    "live counter stream": _live,
    "mask csv": _mask,
    "wkt": _wkt,
}


def verdict(read, tmp, line):
    """'skipped' when the file reads as it does without the line, else 'bad'."""
    try:
        got = read(tmp, line)
    except RobosurveyError:
        return "bad"
    return "skipped" if got == read(tmp, "# placeholder") else "bad"


@pytest.mark.parametrize("line", LINES)
def test_every_reader_gives_a_line_the_rules_verdict(tmp_path, line):
    want = "skipped" if is_skipped(line) else "bad"
    got = {name: verdict(read, tmp_path, line) for name, read in READERS.items()}
    for name, found in got.items():
        if name == "optiodom metadata" and not is_skipped(line):
            continue  # metadata ignores the rows it does not look up: only skips are seen
        assert found == want, f"{name} reads {line!r} as {found}, the rule says {want}"


def test_the_rule_can_come_out_both_ways():
    assert {is_skipped(line) for line in LINES} == {True, False}
    assert is_skipped("  # a note") and not is_skipped("1,2 # a note")


@settings(max_examples=200, deadline=None, database=None)
@given(st.lists(st.text(alphabet=" \t\r#,x1\x0c", max_size=8), min_size=1, max_size=20))
def test_the_block_rule_is_the_line_rule(lines):
    block = ("\n".join(lines) + "\n").encode()
    buf = np.frombuffer(block, dtype=np.uint8)
    ends = np.flatnonzero(buf == 10)
    starts = np.concatenate([[0], ends[:-1] + 1])
    assert skipped_lines(buf, starts, ends).tolist() == [is_skipped(x) for x in lines]
    assert [is_skipped(x.encode()) for x in lines] == [is_skipped(x) for x in lines]
