"""Every reader of a user's file, fed random bytes and random valid-looking lines, raises only
the project's errors (no numpy warning, no foreign exception) or returns what it read."""

import contextlib
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robosurvey.coverage.grid import Grid
from robosurvey.errors import RobosurveyError
from robosurvey.io.logs import CounterStream, read_encoder_log, rules_for_robot
from robosurvey.io.optiodom import read_metadata, read_optiodom, read_run
from robosurvey.io.paths import read_path_csv
from robosurvey.io.returns import read_return_errors
from robosurvey.robot import PAPER_ROBOT, load_robot

FUZZ = settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)

FIELDS = st.one_of(
    st.integers(-(2**70), 2**70).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["", " ", "nan", "inf", "-inf", "1e400", "0x10", "1_000", "--1", "é", "#"]),
    st.text(alphabet="abcxyz01.-+e", max_size=6),
)


def lines_of(headers: list[str]) -> st.SearchStrategy[bytes]:
    """A header from ``headers`` (or garbage) and lines of random fields and separators."""
    row = st.tuples(st.lists(FIELDS, max_size=8), st.sampled_from([",", " ", "\t", ";"]))
    body = st.lists(row.map(lambda r: r[1].join(r[0])), max_size=12)
    header = st.one_of(st.sampled_from(headers), st.text(max_size=20))
    ending = st.sampled_from(["\n", "\r\n", "\r", ""])
    return st.tuples(header, body, ending).map(
        lambda t: (t[2].join([t[0], *t[1]]) + t[2]).encode("utf-8", "surrogatepass")
    )


def _check(read: Callable[[Path], Any], data: bytes, name: str = "input.csv") -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_bytes(data)
        with contextlib.suppress(RobosurveyError):
            read(path)


GRID = Grid(rows=4, cols=4, cell_size=0.3)
READERS: dict[str, tuple[Callable[[Path], Any], list[str], str]] = {
    "path": (lambda p: read_path_csv(p, GRID), ["row,col", "step,row,col,x_m,y_m"], "p.csv"),
    "returns": (read_return_errors, ["direction,x_error_m,y_error_m"], "e.csv"),
    "log": (
        lambda p: read_encoder_log(p, spec=PAPER_ROBOT),
        ["t,left,right", "t,left_total,right_total", "stamp_ns left right", "left,right"],
        "log.csv",
    ),
    "log u16": (
        lambda p: read_encoder_log(p, spec=PAPER_ROBOT, counter="u16"),
        ["t,left_total,right_total"],
        "log.csv",
    ),
    "optiodom run": (read_run, ["1,2,3,4,5,6"], "x_run-01.csv"),
    "optiodom metadata": (read_metadata, ["Di,0.1,0.1", "ngear,1", "encRes,1024", "L,1"], "m.csv"),
    "robot": (
        load_robot,
        ['width = "15cm"', 'speed = "60rpm"', "pulses_per_revolution = 28"],
        "r.toml",
    ),
}


@pytest.mark.parametrize("name", READERS)
@FUZZ
@given(data=st.binary(max_size=600))
def test_readers_survive_random_bytes(name, data):
    read, _, file_name = READERS[name]
    _check(read, data, file_name)


@pytest.mark.parametrize("name", READERS)
@FUZZ
@given(data=st.data())
def test_readers_survive_random_valid_looking_lines(name, data):
    read, headers, file_name = READERS[name]
    _check(read, data.draw(lines_of(headers)), file_name)


@FUZZ
@given(lines=st.lists(st.lists(FIELDS, max_size=4).map(",".join), max_size=10))
def test_the_live_stream_survives_any_line(lines):
    stream = CounterStream(rules_for_robot(PAPER_ROBOT), fields=("t", "left_total", "right_total"))
    for k, line in enumerate(lines, start=1):
        try:
            result = stream.feed(line, k, float(k))
        except RobosurveyError:
            continue
        if result is not None:
            t, left, right = result
            assert np.isfinite(t) and isinstance(left, int) and isinstance(right, int), result


@FUZZ
@given(data=st.data())
def test_recorded_runs_with_random_metadata_fail_cleanly(data):
    meta = data.draw(lines_of(["Di,0.1,0.1\nngear,1\nencRes,1024\nLi,0.3\nL,1"]))
    run = data.draw(lines_of(["0,0,0,0,0,0\n1,0.1,0,0,10,10"]))
    with tempfile.TemporaryDirectory() as folder:
        (Path(folder) / "x_metadata.csv").write_bytes(meta)
        (Path(folder) / "x_run-01.csv").write_bytes(run)
        with contextlib.suppress(RobosurveyError):
            read_optiodom([Path(folder) / "x_run-01.csv"])
