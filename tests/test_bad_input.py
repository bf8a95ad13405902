"""Every command, every class of bad input: exit 2, one line naming the bad value, no traceback,
and every file that was there before byte-for-byte unchanged (and no file added).

The cases are rows of tables:

- :data:`BASE`: one valid command line per command; generated rows change one thing in it.
  A new command adds its line here, and the generators below give it every numeric option
  (NaN, infinities, negative, huge, not a number, empty), every output option (folders,
  read-only files, missing or non-folder parents, /proc, unsupported suffixes, symbolic-link
  loops, its own inputs) and every input option (binary, non-UTF-8, empty, folders, loops,
  missing files) automatically, by reading its parser.
- :data:`CASES`: hand-written rows for what only the meaning can tell (malformed file
  contents, absurd or impossible values, work too big for the machine). Add a
  ``Case(argv, names)`` row: ``names`` is the text the one error line must contain.

Every row runs in a fresh folder holding :data:`FILES` (plus a few special files). The counts
(cases, clean) are printed at the end of the test session (see ``conftest.py``).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from robosurvey.cli import build_parser, main
from robosurvey.cli.common import OneLineParser

TALLY: dict[str, int] = {"cases": 0, "clean": 0}
"""How many rows ran and how many ended cleanly (read by conftest's summary)."""

ROBOT = (
    'width = "15cm"\nwheel_diameter = "5cm"\nresolution = "0.544cm"\nspeed = "60rpm"\n'
    'interval = "0.25s"\n'
)
LOG = "t,left,right\n0,1,1\n0.25,2,2\n0.5,3,3\n0.75,3,4\n"
ERRORS = "direction,x_error_m,y_error_m\n" + "cw,0.01,0.02\n" * 5 + "ccw,-0.01,0.03\n" * 5

FILES: dict[str, bytes] = {
    "robot.toml": ROBOT.encode(),
    "log.csv": LOG.encode(),
    "errors.csv": ERRORS.encode(),
    "path.csv": b"row,col\n0,0\n0,1\n0,2\n1,2\n1,1\n1,0\n2,0\n2,1\n2,2\n",
    "camp.toml": b'[campaign]\nstudy = "survey"\n[fixed]\ntrials = 0\n[axes]\nrows = [2, 3]\n',
    "garbage.bin": bytes(range(256)) * 8,
    "latin1.csv": "row,col\n0,0\n# caf\u00e9\n".encode("latin-1"),
    "empty.csv": b"",
    "blank.csv": b"\n\n  \n",
    "ro.json": b"precious",
    "ro.png": b"precious",
    "ro.csv": b"precious",
    "ro.tum": b"precious",
    "ro.toml": b"precious",
}
READ_ONLY = ("ro.json", "ro.png", "ro.csv", "ro.tum", "ro.toml")
SHIPPED = Path(__file__).resolve().parents[1] / "src/robosurvey/data/optiodom"
SQUARES = sorted((SHIPPED / "square-230620202317").glob("*_run-*.csv"))

BASE: dict[str, list[str]] = {
    "survey": ["survey", "--rows", "3", "--cols", "3", "--trials", "10", "--quiet"],
    "plan": ["plan", "--rows", "3", "--cols", "3", "--out", "p.csv"],
    "field": ["field", "--rows", "3", "--cols", "3"],
    "optimum": ["optimum", "--rows", "2", "--cols", "3"],
    "mission": ["mission", "--rows", "3", "--cols", "3", "--objects", "2"],
    "odometry square": ["odometry", "square"],
    "odometry bound": ["odometry", "bound"],
    "odometry run": ["odometry", "run", "log.csv", "--robot", "paper", "--out", "t.tum"],
    "odometry live": ["odometry", "live", "--port", "/dev/null/x", "--robot", "paper"],
    "odometry bag": [
        *("odometry", "bag", "bag", "--left-joint", "l", "--right-joint", "r"),
        *("--robot", "paper"),
    ],
    "umbmark simulate": ["umbmark", "simulate", "--runs", "2"],
    "umbmark calibrate": [
        *("umbmark", "calibrate", "--errors", "errors.csv", "--side", "4m", "--robot", "paper")
    ],
    "calibrate lsq": ["calibrate", "lsq", "--runs", *map(str, SQUARES), "--format", "optiodom"],
    "calibrate fit": ["calibrate", "fit", "--sets", "square-230620202317"],
    "calibrate validate": ["calibrate", "validate", "--sets", "square-230620202317"],
    "campaign run": ["campaign", "run", "camp.toml", "--out", "cdir", "--quiet"],
    "campaign summary": ["campaign", "summary", "adir"],
    "campaign studies": ["campaign", "studies"],
    "report": ["report", "--out", "rep", "--quick", "--quiet"],
}


@dataclass(frozen=True)
class Case:
    """One bad command line: ``names`` must appear in the one error line."""

    argv: list[str]
    names: str
    files: dict[str, bytes] = field(default_factory=dict)
    setup: Callable[[Path], None] | None = None

    def id(self) -> str:
        text = " ".join(self.argv)
        return text if len(text) < 90 else text[:87] + "..."


# --- generated rows ----------------------------------------------------------------------
def _commands(parser: argparse.ArgumentParser, prefix: str = "") -> Iterator[tuple[str, Any]]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _commands(sub, f"{prefix} {name}".strip())
            return
    yield prefix, parser


BAD_NUMBERS = ["nan", "inf", "-inf", "-1", "1e400", "abc", "", "9" * 400, "1_0"]
"""``1_0``: Python's int() and float() read it as 10, a user never means that."""
SIGNED = {"--grid-angle"}
"""Numeric options for which a negative value is allowed (so "-1" is not a bad row)."""
EXCLUSIVE = {"--area": ["--rows", "--cols"], "--runs": ["--sets", "--errors"]}
"""Options a generated row drops when it sets the key (they cannot be given together)."""
NEEDS = {"--runs": ["--format", "optiodom"]}
"""Options a generated row adds when it sets the key."""


def _without(argv: list[str], option: str) -> list[str]:
    if option not in argv:
        return argv
    i = argv.index(option)
    j = i + 1
    while j < len(argv) and not argv[j].startswith("-"):
        j += 1
    return argv[:i] + argv[j:]


def _replace(argv: list[str], option: str, value: str) -> list[str]:
    out = list(argv)
    if option in out:
        out[out.index(option) + 1] = value
        return out
    return [*out, option, value]


def _value_options() -> Iterator[tuple[str, str]]:
    """(command, option) of every option whose value goes through a type (not a path)."""
    for command, parser in _commands(build_parser()):
        for action in parser._actions:
            name = getattr(action.type, "__name__", "")
            if not action.option_strings or not callable(action.type) or name in ("Path", "str"):
                continue
            yield command, action.option_strings[-1]


def _numeric_rows() -> Iterator[Case]:
    for command, option in _value_options():
        for value in BAD_NUMBERS:
            if value == "-1" and option in SIGNED:
                continue
            yield Case(_replace(BASE[command], option, value), option)


NEGATIVE = "-1,0"
"""A value that starts with a minus and a digit but is no plain number: argparse 3.11 took it
for an unknown option ("expected one argument"); it must reach the option's own check."""


def _negative_rows() -> Iterator[Case]:
    for command, option in _value_options():
        argv = BASE[command]
        if option != "--start":
            yield Case(_replace(argv, option, NEGATIVE), f"{NEGATIVE!r}")
            continue
        # a well-formed cell outside the grid, given after a space or an =
        shape = "x".join(argv[argv.index(o) + 1] for o in ("--rows", "--cols"))
        names = f"start cell (-1, 0) is outside the {shape} grid"
        yield Case(_replace(argv, option, NEGATIVE), names)
        yield Case([*argv, f"--start={NEGATIVE}"], names)


OUTPUT_TARGETS = {
    "adir": "is a folder",
    "/proc/robosurvey-test{ext}": "cannot write in /proc",
    "garbage.bin/x{ext}": "garbage.bin is not a folder",
    "missing/deeper/x{ext}": "does not exist",
    "ro{ext}": "is read-only",
    "loop{ext}": "symbolic links",
    "x.unsupported": "not supported",
    "x{ext}/": "ends in a slash, which names a folder",  # it wrote the file x{ext}
}


def _output_rows() -> Iterator[Case]:
    for command, parser in _commands(build_parser()):
        for declared in parser.get_default("_robosurvey_outputs") or ():
            kind = declared.kind
            ext = next(iter(kind.formats), ".json")
            for target, reason in OUTPUT_TARGETS.items():
                if kind.shape != "file" and target in (
                    "ro{ext}",
                    "x.unsupported",
                    "adir",
                    "x{ext}/",
                ):
                    continue
                if not kind.formats and target == "x.unsupported":
                    continue
                argv = _replace(BASE[command], declared.option, target.format(ext=ext))
                if declared.option == "--bag-out":
                    argv += ["--write-odometry", "/odom"]
                yield Case(argv, reason if kind.shape == "file" else declared.option)
            if command == "odometry run":
                yield Case(_replace(BASE[command], "--out", "log.csv"), "is also an input")


INPUT_VALUES = {
    "garbage.bin": "garbage.bin",
    "latin1.csv": "latin1.csv",
    "empty.csv": "empty.csv",
    "adir": "adir",
    "loop": "loop",
    "missing.csv": "missing.csv",
}


def _input_rows() -> Iterator[Case]:
    for command, parser in _commands(build_parser()):
        for dest in parser.get_default("_robosurvey_inputs") or ():
            action = next(a for a in parser._actions if a.dest == dest)
            if dest == "data":
                continue  # covered in CASES: a folder, not a file
            for value, names in INPUT_VALUES.items():
                if command == "odometry bag" and dest == "bag" and value == "adir":
                    continue  # a folder is what a rosbag2 is: covered in CASES
                if dest in ("robot", "built") and value == "latin1.csv":
                    names = "latin1.csv"
                if action.option_strings:
                    option = action.option_strings[-1]
                    argv = list(BASE[command])
                    for other in EXCLUSIVE.get(option, []):
                        argv = _without(argv, other)
                    argv = _replace(argv, option, value)
                    if option in NEEDS and NEEDS[option][0] not in argv:
                        argv += NEEDS[option]
                    if action.nargs == "+":
                        option = action.option_strings[-1]
                        i = argv.index(option)
                        rest = [a for a in argv[i + 1 :] if not a.endswith(".csv")]
                        argv = [*argv[: i + 1], value, *rest]
                else:  # the positional: the first non-option after the command words
                    words = len(command.split())
                    argv = list(BASE[command])
                    argv[words] = value
                yield Case(argv, names)


# --- hand-written rows -------------------------------------------------------------------
def _write_bag(folder: Path, left: list[float], right: list[float]) -> None:
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    t = store.types
    with Writer(folder / "bag", version=9) as writer:
        conn = writer.add_connection(
            "/joint_states", "sensor_msgs/msg/JointState", typestore=store
        )
        for k, (a, b) in enumerate(zip(left, right, strict=True)):
            msg = t["sensor_msgs/msg/JointState"](
                header=t["std_msgs/msg/Header"](
                    stamp=t["builtin_interfaces/msg/Time"](sec=k, nanosec=0), frame_id=""
                ),
                name=["l", "r"],
                position=np.array([a, b]),
                velocity=np.zeros(2),
                effort=np.zeros(2),
            )
            writer.write(conn, k + 1, store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


def _bag_with(left: list[float], right: list[float]) -> Callable[[Path], None]:
    return lambda folder: _write_bag(folder, left, right)


def _robot(**changes: str) -> bytes:
    lines = dict(line.split(" = ", 1) for line in ROBOT.strip().splitlines())
    lines.update({k: f'"{v}"' if not v.startswith(("[", "{")) else v for k, v in changes.items()})
    return "".join(f"{k} = {v}\n" for k, v in lines.items()).encode()


RUN = ["odometry", "run", "bad.csv", "--robot", "paper", "--out", "t.tum"]
SURVEY = BASE["survey"]
UMB = ["umbmark", "calibrate", "--errors", "bad.csv", "--side", "4m", "--robot", "paper"]
PATH = [*SURVEY, "--path", "bad.csv"]
CAMPAIGN = ["campaign", "run", "c.toml", "--out", "cdir", "--quiet"]

CASES: list[Case] = [
    # output problems across outputs
    Case([*SURVEY, "--json", "out.json", "--plot", "adir"], "--plot adir"),
    Case([*SURVEY, "--json", "same.json", "--plot", "-", "--json", "-"], "standard output"),
    Case(["umbmark", "simulate", "--json", "a.toml", "--write-spec", "a.toml"], "same file"),
    Case(["umbmark", "simulate", "--robot", "robot.toml", "--write-spec", "robot.toml"], "input"),
    Case(["report", "--out", "garbage.bin", "--quick"], "not a folder"),
    Case(["report", "--data", "adir", "--quick", "--out", "rep"], "holds no OptiOdom runs"),
    Case(["report", "--data", "garbage.bin", "--quick", "--out", "rep"], "not a folder"),
    Case([*BASE["odometry bag"], "--write-odometry", "/o", "--bag-out", "adir"], "exists"),
    # covariance: a wheel noise is needed, and only CSV has the columns
    Case([*BASE["odometry run"], "--covariance"], "--covariance needs a wheel noise"),
    Case([*BASE["odometry run"], "--wheel-noise", "1e-5m"], "only a CSV trajectory has"),
    Case([*BASE["odometry bag"], "--covariance"], "--covariance needs a wheel noise"),
    Case([*BASE["calibrate validate"], "--coverage"], "at least 2 data sets"),
    Case([*BASE["calibrate validate"], "--methods", ","], "--methods ',' names no method"),
    Case(  # a log without times has no gaps: --max-gap was ignored without a word
        [
            "odometry",
            "run",
            "untimed.csv",
            "--robot",
            "paper",
            "--out",
            "t.tum",
            "--max-gap",
            "1s",
        ],
        "--max-gap: untimed.csv has no time column",
        {"untimed.csv": b"left,right\n1,1\n2,2\n"},
    ),
    # --columns: both wheels from one column, or both kinds of count, were read silently
    Case([*BASE["odometry run"], "--columns", "left=left,right=left"], "'left' two roles"),
    Case(
        [*BASE["odometry run"], "--columns", "left=left,left_total=right"], "left and left_total"
    ),
    Case([*BASE["odometry run"], "--columns", "t=t,t=left"], "--columns gives t twice (t, left)"),
    Case(
        [
            *("calibrate", "validate", "--sets", "square-230620202317", "square-231220200029"),
            *("--methods", "nominal", "--delta", "100000"),
        ],
        "delta 100000 frames is as long as the shortest run (231220200029_run-04) or longer",
    ),
    # path files
    Case(PATH, "line 2", {"bad.csv": b"row,col\n99999999999999999999999,0\n"}),
    Case(PATH, "line 3", {"bad.csv": b"row,col\n0,0\nnan,1\n"}),
    Case(PATH, "line 3", {"bad.csv": b"row,col\n0,0\n0,\n"}),
    Case(PATH, "line 2", {"bad.csv": b"row,col\n-1,0\n"}),
    Case(PATH, "line 3", {"bad.csv": b"row,col\n0,0\n2,2\n"}),
    Case(PATH, "bad.csv", {"bad.csv": b"row,col\n"}),
    Case(PATH, "bad.csv", {"bad.csv": b"x,y\n0,0\n"}),
    Case(PATH, "line 2", {"bad.csv": b"row,col\n0.5,0\n"}),
    Case(PATH, "bad.csv", {"bad.csv": b"\xef\xbb\xbfrow,col\n\x00\n"}),
    # robot files
    Case([*SURVEY, "--robot", "bad.toml"], "width", {"bad.toml": _robot(width="-15cm")}),
    Case([*SURVEY, "--robot", "bad.toml"], "width", {"bad.toml": _robot(width="1e300m")}),
    Case([*SURVEY, "--robot", "bad.toml"], "width", {"bad.toml": _robot(width="nanm")}),
    Case([*SURVEY, "--robot", "bad.toml"], "speed", {"bad.toml": _robot(speed="1e9rpm")}),
    Case([*SURVEY, "--robot", "bad.toml"], "interval", {"bad.toml": _robot(interval="1e-300s")}),
    Case([*SURVEY, "--robot", "bad.toml"], "resolution", {"bad.toml": _robot(resolution="1km")}),
    Case([*SURVEY, "--robot", "bad.toml"], "bad.toml", {"bad.toml": b"width = [1, 2\n"}),
    Case([*SURVEY, "--robot", "bad.toml"], "wheel_diameter", {"bad.toml": b'width = "1m"\n'}),
    Case(
        [*SURVEY, "--robot", "bad.toml"],
        "left_scale",
        {"bad.toml": ROBOT.encode() + b"left_scale = 1e300\n"},
    ),
    Case(
        [*SURVEY, "--robot", "bad.toml"],
        "pulses_per_revolution",
        {
            "bad.toml": ROBOT.replace(
                'resolution = "0.544cm"', "pulses_per_revolution = 1e400"
            ).encode()
        },
    ),
    Case([*SURVEY, "--robot", "nosuchpreset"], "nosuchpreset"),
    # return-error files
    Case(UMB, "line 2", {"bad.csv": b"direction,x_error_m,y_error_m\ncw,nan,0\n"}),
    Case(UMB, "line 2", {"bad.csv": b"direction,x_error_m,y_error_m\ncw,inf,0\n"}),
    Case(UMB, "line 2", {"bad.csv": b"direction,x_error_m,y_error_m\nup,0,0\n"}),
    Case(UMB, "line 3", {"bad.csv": b"direction,x_error_m,y_error_m\ncw,0,0\ncw,0\n"}),
    Case(
        UMB, "100", {"bad.csv": b"direction,x_error_m,y_error_m\n" + b"cw,100,0\nccw,100,0\n" * 2}
    ),
    Case(UMB, "bad.csv", {"bad.csv": b"direction,x_error_m,y_error_m\n"}),
    Case(UMB, "line 1", {"bad.csv": b"x,y\n"}),
    Case(["umbmark", "calibrate", "--errors", "errors.csv", "--side", "1e300m"], "--side"),
    # encoder logs
    Case(RUN, "bad.csv", {"bad.csv": b"t,left,right\n"}),
    Case([*RUN, "--strict"], "line 2", {"bad.csv": b"t,left,right\n0,nan,1\n0.25,1,1\n"}),
    Case([*RUN, "--strict"], "line 2", {"bad.csv": b"t,left,right\n0,inf,1\n0.25,1,1\n"}),
    Case(RUN, "bad.csv", {"bad.csv": b"t,left_total,right_total\n0,0,0\n0.25,1e30,1e30\n"}),
    Case(
        RUN,
        "bad.csv",
        {"bad.csv": b"t,left_total,right_total\n0,0,0\n0.25,99999999999999999999999,1\n"},
    ),
    Case(RUN, "bad.csv", {"bad.csv": b"a,b\n1,2\n"}),
    Case(  # 138 m backwards in 0.25 s, without a word
        [*RUN, "--strict"],
        "line 3: counter step (-65525, 1) pulses is 32768 or more",
        {"bad.csv": b"t,left_total,right_total\n0,65530,0\n0.25,5,1\n"},
    ),
    Case(  # it was "not a whole number"
        [*RUN, "--strict"],
        "line 3: stamp_ns 99999999999999999999 is beyond 64-bit integer nanoseconds",
        {"bad.csv": b"stamp_ns,left,right\n0,1,1\n99999999999999999999,1,1\n"},
    ),
    Case(  # it was "column names must differ"
        RUN,
        "bad.csv: line 1: lines end in a carriage return alone (classic Mac text)",
        {"bad.csv": b"t,left,right\r0,1,1\r0.25,1,1\r"},
    ),
    Case(RUN, "found no column names", {"bad.csv": b"\xef\xbb\xbf\n"}),
    # campaign files
    Case(  # "not enough memory; try a smaller size"
        CAMPAIGN,
        "axis rows: { from = 1, to = 100000000000, step = 1 } is 100000000000 values",
        {
            "c.toml": b'[campaign]\nstudy = "survey"\n[axes]\n'
            b"rows = {from = 1, to = 100000000000}\n"
        },
    ),
    Case(
        CAMPAIGN,
        "axis cell: count must be a whole number from 1 to 1,000,000",
        {
            "c.toml": b'[campaign]\nstudy = "survey"\n[axes]\ncell = {from = 0.2, to = 0.5, '
            b"count = 100000000000}\n"
        },
    ),
    Case(  # "no such file"
        CAMPAIGN,
        "adir' is a folder, not a file",
        {"c.toml": b'[campaign]\nstudy = "survey"\n[axes]\narea = ["adir"]\n'},
    ),
    Case(  # accepted, then every case failed as it ran: RobotErrors' range, as --ed's
        CAMPAIGN,
        "c.toml: ed = 1000000000.0: must be in [0.5, 2], got 1000000000.0",
        {"c.toml": b'[campaign]\nstudy = "umbmark"\n[axes]\ned = [1e9]\n'},
    ),
    Case(
        CAMPAIGN,
        "bump_heading = 4: must be in [0, 3.14159], got 4",
        {
            "c.toml": b'[campaign]\nstudy = "mission"\n[fixed]\nbump_heading = 4\n'
            b"[axes]\nrows = [3]\n"
        },
    ),
    Case(  # it made a folder named '-'
        ["campaign", "run", "camp.toml", "--out", "-", "--quiet"],
        "--out -: a campaign's results are a folder, not standard output",
    ),
    Case(  # it was read by stamp_ns without a word
        RUN,
        "bad.csv: line 1: the log has two time columns, 't' (t, seconds) and 'stamp_ns'",
        {"bad.csv": b"t,stamp_ns,left,right\n0,0,1,1\n0.25,250000000,1,1\n"},
    ),
    Case([*RUN, "--strict"], "line 3", {"bad.csv": b"t,left,right\n0,1,1\n0.2"}),
    Case(RUN, "no usable readings", {"bad.csv": b"t,left,right\nnan,nan,nan\n"}),
    Case([*RUN, "--strict"], "line 3", {"bad.csv": b"t,left,right\n0,1,1\nx,y,z\n0.5,1,1\n"}),
    Case([*RUN, "--columns", "left=nosuch"], "nosuch", {"bad.csv": LOG.encode()}),
    Case([*RUN, "--columns", "garbage"], "garbage", {"bad.csv": LOG.encode()}),
    Case(
        [*RUN[:-4], "--robot", "paper", "--method", "nosuch", "--out", "t.tum"],
        "nosuch",
        {"bad.csv": LOG.encode()},
    ),
    # ROS bags
    Case(BASE["odometry bag"], "'l' is nan", setup=_bag_with([0.0, float("nan"), 1.0], [0, 1, 2])),
    Case(BASE["odometry bag"], "'l' is inf", setup=_bag_with([0.0, float("inf"), 1.0], [0, 1, 2])),
    Case(BASE["odometry bag"], "bag", setup=_bag_with([0.0], [0.0])),
    Case(BASE["odometry bag"], "bag", setup=lambda d: (d / "bag").mkdir()),
    Case(
        [*BASE["odometry bag"], "--joint-states", "/nope"],
        "/nope",
        setup=_bag_with([0, 1], [0, 1]),
    ),
    Case(
        ["odometry", "bag", "bag", "--left-joint", "x", "--right-joint", "r", "--robot", "paper"],
        "'x'",
        setup=_bag_with([0, 1], [0, 1]),
    ),
    # recorded runs
    Case(
        ["umbmark", "calibrate", "--runs", "x_run-01.csv", "--format", "optiodom"],
        "metadata",
        {"x_run-01.csv": b"1,2,3,4,5,6\n"},
    ),
    Case(
        ["umbmark", "calibrate", "--runs", "run.csv", "--format", "optiodom"],
        "run.csv",
        {"run.csv": b"1,2,3,4,5,6\n"},
    ),
    Case(["umbmark", "calibrate", "--runs", str(SQUARES[0])], "--format"),
    Case(  # 10^8 empty pieces a run: it ran out of time and memory
        [*BASE["calibrate lsq"], "--pieces", "100000000"],
        "pieces 100000000 is more than the 1812 intervals of run 230620202317_run-01",
    ),
    Case(["umbmark", "calibrate", "--errors", "errors.csv"], "--side"),
    # absurd or impossible values
    Case([*SURVEY, "--cell", "1e-300"], "--cell"),
    Case([*SURVEY, "--cell", "1e300"], "--cell"),
    Case([*SURVEY, "--cell", "1e-300m"], "--cell"),
    Case([*SURVEY, "--object", "100x100"], "object"),
    Case([*SURVEY, "--object", "nanxnan"], "object"),
    Case([*SURVEY, "--object", "infx1"], "object"),
    Case([*SURVEY, "--object", "-1x1"], "object length dx must be non-negative"),
    Case([*SURVEY, "--object", "1x1x1"], "object"),
    # a unit on one side only: refused, saying how to write it (7.5 would be cells)
    Case([*SURVEY, "--object", "15cmx7.5"], "'15cmx7.5' gives one side a unit"),
    Case([*BASE["mission"], "--object", "5cmx0.25"], "or 15cmx7.5cm"),
    # a side that does not read as a length: the message names the option and its text
    Case([*SURVEY, "--object", "15cmx7.5in"], "--object '15cmx7.5in': unknown unit 'in'"),
    Case([*SURVEY, "--object", "1_0x1"], "--object '1_0x1': expected a number written plainly"),
    Case(
        [*BASE["plan"], "--budget", "1e300"], "budget must be a number of seconds from 0 to 1e+09"
    ),
    Case([*BASE["plan"], "--budget", "2parsecs"], "unknown unit 'parsecs' for time"),
    Case(  # it was ignored without a word
        [*BASE["plan"], "--planner", "lawnmower", "--budget", "5", "--beam", "8"],
        "budget 5 s and beam 8 steer the probabilistic planner's improvement step; the "
        "lawnmower planner has none",
    ),
    Case(  # mission had no --budget, and survey ignored it without a word
        [*BASE["mission"], "--planner", "floodfill", "--budget", "1s"],
        "budget 1 s steers the probabilistic planner's improvement step; the floodfill planner",
    ),
    Case(
        [*SURVEY, "--planners", "lawnmower,floodfill", "--beam", "8"],
        "the lawnmower, floodfill planners have none",
    ),
    Case([*SURVEY, "--path", "path.csv", "--budget", "1"], "improvement step; no planner runs"),
    Case([*SURVEY, "--object", "0.5x0.2_5"], "got '0.2_5'"),
    Case([*SURVEY, "--grid-angle", "400"], "'400': must be within one turn (-360 to 360"),
    Case([*SURVEY, "--grid-angle", "90degrees"], "unknown unit 'degrees' for angle"),
    Case([*SURVEY, "--object", "\u0661x1"], "got '\u0661'"),
    Case([*SURVEY, "--object", "infx1"], "must be finite, got 'inf'"),
    Case([*SURVEY, "--range", "100m"], "range"),
    Case([*SURVEY, "--planners", "nosuch"], "nosuch"),
    Case([*SURVEY, "--planners", ","], "--planners"),
    Case(["plan", "--planner", "nosuch"], "nosuch"),
    Case(["mission", "--planner", "nosuch"], "nosuch"),
    Case(["mission", "--method", "nosuch"], "nosuch"),
    Case(["odometry", "square", "--methods", "nosuch"], "nosuch"),
    Case(["umbmark", "simulate", "--ed", "1e9"], "--ed"),
    Case(["umbmark", "simulate", "--eb", "1e9"], "--eb"),
    Case(["umbmark", "simulate", "--ed", "1e-9"], "--ed"),
    Case(["mission", "--ed", "1e6", "--rows", "3", "--cols", "3"], "--ed"),
    Case(["mission", "--bump-heading", "1e300", "--rows", "3", "--cols", "3"], "--bump-heading"),
    Case(["mission", "--bump-rate", "2", "--rows", "3", "--cols", "3"], "--bump-rate"),
    Case(["odometry", "square", "--side", "1e300m"], "side"),
    # too big for the machine
    Case(["survey", "--rows", "100000", "--cols", "100000"], "memory"),
    Case(["survey", "--rows", "10000", "--cols", "10000"], "memory"),
    Case(["plan", "--rows", "100000", "--cols", "100000"], "memory"),
    Case(["mission", "--rows", "5000", "--cols", "5000"], "mission over 5000 x 5000"),
    Case(["mission", "--objects", "10000000"], "10000000 objects"),
    Case(["survey", "--trials", "1000000000"], "1000000000 Monte Carlo objects"),
    Case(["umbmark", "simulate", "--side", "1000km"], "UMBmark"),
    Case(["umbmark", "simulate", "--runs", "100000000"], "UMBmark"),
    Case(["odometry", "square", "--side", "1000km"], "square"),
    # the command line itself
    Case(["nosuchcommand"], "nosuchcommand"),
    Case(["survey", "--nosuchoption"], "--nosuchoption"),
    Case(["odometry"], "COMMAND"),
]

ALL = [*_numeric_rows(), *_negative_rows(), *_output_rows(), *_input_rows(), *CASES]


# --- running a row -----------------------------------------------------------------------
def _workspace(folder: Path, case: Case) -> None:
    for name, data in {**FILES, **case.files}.items():
        (folder / name).write_bytes(data)
    for name in READ_ONLY:
        (folder / name).chmod(0o444)
    (folder / "adir").mkdir()
    (folder / "adir" / "inside.txt").write_text("kept")
    for name in ("loop", *(f"loop{e}" for e in (".json", ".png", ".csv", ".tum", ".toml"))):
        (folder / name).symlink_to(name)
    if case.setup is not None:
        case.setup(folder)


def _snapshot(folder: Path) -> dict[str, tuple[int, bytes | str]]:
    state: dict[str, tuple[int, bytes | str]] = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            path = Path(root) / name
            info = path.lstat()
            if path.is_symlink():
                content: bytes | str = os.readlink(path)
            elif path.is_dir():
                content = "dir"
            else:
                content = path.read_bytes()
            state[str(path.relative_to(folder))] = (info.st_mode, content)
    return state


@pytest.mark.parametrize("case", ALL, ids=Case.id)
def test_bad_input_is_one_clean_line(case, tmp_path, monkeypatch, capsys):
    if any(a == "bag" for a in case.argv[:3]) or case.setup is not None:
        pytest.importorskip("rosbags")
    monkeypatch.chdir(tmp_path)
    _workspace(tmp_path, case)
    before = _snapshot(tmp_path)
    TALLY["cases"] += 1
    status = main(case.argv)
    out, err = capsys.readouterr()
    lines = [line for line in err.splitlines() if line.strip()]
    assert status == 2, (status, err)
    assert "Traceback" not in err
    assert len(lines) == 1, err
    assert lines[0].startswith("robosurvey") and " error: " in lines[0], lines[0]
    assert case.names in lines[0], lines[0]
    assert out == ""
    assert _snapshot(tmp_path) == before, "a file was changed, removed or added"
    TALLY["clean"] += 1


SUBPROCESS_CASES = [
    ["survey", "--rows", "5", "--cols", "6", "--json", "adir"],
    ["survey", "--rows", "5", "--cols", "6", "--seed", "-1"],
    ["survey", "--rows", "5", "--cols", "6", "--robot", "garbage.bin"],
    ["plan", "--rows", "5", "--cols", "6", "--out", "garbage.bin/x.csv"],
    ["survey", "--rows", "5", "--cols", "6", "--plot", "out.txt"],
]


@pytest.mark.parametrize("argv", SUBPROCESS_CASES, ids=" ".join)
def test_the_installed_entry_point_fails_cleanly(argv, tmp_path):
    _workspace(tmp_path, Case(argv, ""))
    before = _snapshot(tmp_path)
    TALLY["cases"] += 1
    done = subprocess.run(
        [sys.executable, "-m", "robosurvey", *argv],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and done.stdout == ""
    assert _snapshot(tmp_path) == before
    TALLY["clean"] += 1


def test_every_command_has_a_base_line():
    commands = {name for name, _ in _commands(build_parser())}
    assert commands == set(BASE), "add the new command's valid command line to BASE"
    assert isinstance(build_parser(), OneLineParser)


# --- the Python API ----------------------------------------------------------------------
def _api_rows() -> list[tuple[str, Callable[[], Any], str]]:
    """(id, call, text): each call must raise a ValueError whose message holds the text."""
    from robosurvey.coverage.exact import detection_cdf
    from robosurvey.coverage.grid import Grid, Target
    from robosurvey.coverage.montecarlo import simulate_detections
    from robosurvey.coverage.planners import plan, plan_turns
    from robosurvey.coverage.survey import compare_planners
    from robosurvey.io.logs import LogRules
    from robosurvey.io.trajectories import tum_text
    from robosurvey.mission import run_mission
    from robosurvey.odometry.evaluation import ape, final_position_error, rpe, trajectory_errors
    from robosurvey.odometry.methods import integrate
    from robosurvey.odometry.simulator import RobotErrors, straight
    from robosurvey.odometry.streaming import Odometry
    from robosurvey.odometry.umbmark import simulate_umbmark, umbmark_result
    from robosurvey.robot import PAPER_ROBOT as S
    from robosurvey.units import parse_length, parse_time

    g = Grid(rows=3, cols=3, cell_size=0.3)
    t = Target(dx=0.15, dy=0.075)
    p = plan("lawnmower", g, t)
    nan, inf = float("nan"), float("inf")
    counts = np.array([1, 2, 3])
    zeros = np.zeros((3, 3))
    with_nan = np.array([[0.0, 0, 0], [nan, 0, 0], [1, 0, 0]])

    def grid(**kw: Any) -> Callable[[], Any]:
        return lambda: Grid(**{"rows": 2, "cols": 2, "cell_size": 0.3, **kw})

    return [
        ("Grid rows '3'", grid(rows="3"), "rows must be a positive integer, got '3'"),
        ("Grid rows 3.5", grid(rows=3.5), "got 3.5"),
        ("Grid rows True", grid(rows=True), "got True"),
        ("Grid cell nan", grid(cell_size=nan), "cell size must be positive and finite, got nan"),
        ("Grid free 1-D", grid(free=np.ones(4, bool)), "grid's shape (2, 2), got (4,)"),
        # new: a 2 or a NaN in a mask was read as free
        ("Grid free 2", grid(free=np.array([[1, 1], [1, 2]])), "the free mask holds 2"),
        ("Grid free nan", grid(free=np.array([[1, nan], [1, 1]])), "the free mask holds nan"),
        ("Grid free none", grid(free=np.zeros((2, 2), bool)), "the free mask has no free cell"),
        ("Grid prior nan", grid(prior=np.array([[1, nan], [1, 1]])), "got nan at cell (0, 1)"),
        ("Grid prior -1", grid(prior=np.array([[1, -1], [1, 1.0]])), "got -1.0 at cell (0, 1)"),
        ("Grid prior 0", grid(prior=np.zeros((2, 2))), "the prior sums to zero"),
        ("Target nan", lambda: Target(dx=nan, dy=0.1), "object length dx must be"),
        ("path 1-D", lambda: detection_cdf(np.array([0, 1]), g, t), "got shape (2,)"),
        ("path 0.5", lambda: detection_cdf(np.array([[0, 0], [0, 0.5]]), g, t), "integers"),
        ("path outside", lambda: detection_cdf(np.array([[0, 0], [0, 5]]), g, t), "(0, 5)"),
        ("path jump", lambda: detection_cdf(np.array([[0, 0], [2, 2]]), g, t), "4-neighbour"),
        ("range nan", lambda: detection_cdf(p, g, t, sensor_range=nan), "got nan"),
        ("plan nope", lambda: plan("nope", g, t), "unknown planner 'nope'"),
        # new: (0.5, 0) was taken as (0, 0)
        ("plan start 0.5", lambda: plan("lawnmower", g, t, start=(0.5, 0)), "got (0.5, 0)"),
        ("plan start out", lambda: plan("lawnmower", g, t, start=(5, 5)), "(5, 5) is outside"),
        ("plan beam 2.5", lambda: plan("probabilistic", g, t, beam=2.5), "got 2.5"),
        # new: a wrong type was an AttributeError ('NoneType' object has no attribute ...)
        ("plan grid None", lambda: plan("lawnmower", None, t), "grid must be a Grid, got None"),
        ("plan target str", lambda: plan("lawnmower", g, "1x1"), "target must be a Target"),
        ("plan robot str", lambda: plan("lawnmower", g, t, robot="paper"), "a RobotSpec, got"),
        ("cdf grid None", lambda: detection_cdf(p, None, t), "grid must be a Grid, got None"),
        ("cdf target str", lambda: detection_cdf(p, g, "x"), "target must be a Target, got str"),
        ("mc target str", lambda: simulate_detections(p, g, "x", trials=3), "must be a Target"),
        ("compare grid", lambda: compare_planners(None, t), "grid must be a Grid, got None"),
        ("mission errors", lambda: run_mission(g, S, errors={"ed": 1}), "a RobotErrors, got dict"),
        ("mission spec", lambda: run_mission(g, None), "spec must be a RobotSpec, got None"),
        ("counts spec", lambda: integrate(counts, counts, None), "spec must be a RobotSpec"),
        # new: the API ignored a budget or beam given to a planner without an improvement step
        (
            "plan lawnmower budget",
            lambda: plan("lawnmower", g, t, budget=1),
            "budget 1 s steers the probabilistic planner's improvement step; the lawnmower",
        ),
        (
            "turns floodfill beam",
            lambda: plan_turns("floodfill", g, t, beam=8),
            "beam 8 steers the probabilistic planner's improvement step; the floodfill planner",
        ),
        (
            "compare beam",
            lambda: compare_planners(g, t, planners=["lawnmower"], beam=8),
            "beam 8 steers",
        ),
        ("trials -1", lambda: simulate_detections(p, g, t, trials=-1), "got -1"),
        ("counts 2-D", lambda: integrate(np.ones((3, 2), int), np.ones((3, 2), int), S), "1-D"),
        ("counts lengths", lambda: integrate(counts, counts[:2], S), "3 and 2"),
        ("counts nan", lambda: integrate(np.array([1.0, nan]), np.ones(2), S), "interval 1"),
        ("counts inf", lambda: integrate(np.array([1.0, inf]), np.ones(2), S), "got inf"),
        ("counts 1.5", lambda: integrate(np.array([1.5, 2]), np.ones(2), S), "got 1.5"),
        ("counts bool", lambda: integrate(np.array([True]), np.array([True]), S), "dtype bool"),
        ("stream nan", lambda: Odometry(S).update_signed(nan, 1), "got nan"),
        # new: NaN poses gave "SVD did not converge", or a NaN error without a word
        ("ape nan", lambda: ape(with_nan, zeros), "the estimate's pose 1 is not finite"),
        ("final nan", lambda: final_position_error(zeros, with_nan), "reference's pose 1"),
        ("rpe delta 0", lambda: rpe(zeros, zeros, 0), "got 0"),
        ("errors delta 3", lambda: trajectory_errors(zeros, zeros, delta=3), "give at most 2"),
        ("umbmark nan", lambda: umbmark_result(np.array([[nan, 0]]), np.zeros((1, 2))), "finite"),
        ("umbmark none", lambda: umbmark_result(np.zeros((0, 2)), np.zeros((0, 2))), "got none"),
        ("umbmark runs 0", lambda: simulate_umbmark(S, errors=RobotErrors(), runs=0), "got 0"),
        ("RobotErrors ed", lambda: RobotErrors(ed=1e9), "ed must be between 0.5 and 2"),
        ("straight nan", lambda: straight(S, nan), "got nan"),
        ("length None", lambda: parse_length(None), "cannot read length None"),  # type: ignore[arg-type]
        ("time True", lambda: parse_time(True), "got True"),
        ("LogRules gap", lambda: LogRules(max_gap=-1.0), "max_gap must be positive"),
        ("mission 2.5", lambda: run_mission(g, S, objects=2.5), "got 2.5"),  # type: ignore[arg-type]
        # new: a NaN was written into the file as 'nan'
        ("TUM nan", lambda: tum_text(np.array([0.0, nan]), np.zeros((2, 3))), "row 1 (t nan"),
        ("TUM inf", lambda: tum_text(np.zeros(2), np.array([[0, 0, 0], [0, inf, 0]])), "row 1"),
    ]


API_ROWS = _api_rows()


@pytest.mark.parametrize(("name", "call", "text"), API_ROWS, ids=[r[0] for r in API_ROWS])
def test_bad_api_input_is_a_value_error_naming_it(name, call, text):
    TALLY["cases"] += 1
    with pytest.raises(ValueError, match=re.escape(text)) as raised:
        call()
    wrong_type = re.search(r"must be a [A-Z]\w*, got", str(raised.value)) is not None
    assert isinstance(raised.value, TypeError) == wrong_type  # a wrong type: a TypeError too
    TALLY["clean"] += 1
