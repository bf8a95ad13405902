import math

import numpy as np
import pytest

from robosurvey.data import OPTIODOM_SETS, optiodom_runs, optiodom_set
from robosurvey.errors import LogFormatError
from robosurvey.io.optiodom import read_metadata, read_optiodom, read_run
from robosurvey.odometry.runs import DRIVE, SPIN, STILL, motion_breaks, motion_classes


def _copy_set(tmp_path, name, replace=("", "")):
    folder = tmp_path / name
    folder.mkdir()
    for path in optiodom_set(name).iterdir():
        text = path.read_text()
        if path.name.endswith("_metadata.csv"):
            text = text.replace(*replace)
        (folder / path.name).write_text(text)
    return folder


def test_wheel_diameters_are_read_right_wheel_first(tmp_path):
    # OptiOdom's MATLAB code reads Di(1) as the right wheel
    folder = _copy_set(tmp_path, "square-231220200045", ("Di,0.084,0.084", "Di,0.085,0.083"))
    meta = read_metadata(folder / "231220200045_metadata.csv")
    assert meta.wheel_diameters == (0.083, 0.085)  # (left, right)
    spec, side, runs = read_optiodom(sorted(folder.glob("*_run-*.csv")))
    assert spec.wheel_diameters == pytest.approx((0.083, 0.085), rel=1e-12)
    assert side == 1.7 and runs[0].side == 1.7
    # the right wheel's ticks (column 5) travel by the right diameter
    left, right = spec.meters_per_pulse
    assert right / left == pytest.approx(0.085 / 0.083, rel=1e-12)


def test_runs_are_labelled_with_their_set_and_path_type_and_pooled():
    names = ("square-231220200045", "circular-250620202104", "free-030120210001")
    paths = [p for name in names for p in optiodom_runs(name)]
    spec, side, runs = read_optiodom(paths)
    assert [r.data_set for r in runs] == [n for n in names for _ in optiodom_runs(n)]
    assert {r.path_type for r in runs} == {"square", "circular", "free"}
    assert side == 1.7 and {r.side for r in runs if r.path_type != "square"} == {None}
    assert spec.resolution == pytest.approx(math.pi * 0.084 / (43.7 * 64), rel=1e-12)


def test_bad_metadata_is_named(tmp_path):
    folder = _copy_set(tmp_path, "square-231220200045", ("Li,0.2", "Li,-0.2"))
    with pytest.raises(LogFormatError, match=r"metadata Li must be positive, got -0\.2"):
        read_optiodom(sorted(folder.glob("*_run-*.csv")))


@pytest.mark.parametrize("written", ["4_3.7", "\u0664\u0663.7"])
def test_a_metadata_number_is_written_plainly(tmp_path, written):
    """float() read ngear 4_3.7 as 43.7 (and Arabic-Indic digits): the project's plain
    number reader refuses them, naming the line, as every other file reader does."""
    folder = _copy_set(tmp_path, "square-231220200045", ("ngear,43.7", f"ngear,{written}"))
    with pytest.raises(LogFormatError, match=r"line \d+: ngear must be numbers, got"):
        read_metadata(folder / "231220200045_metadata.csv")


def test_tick_counts_beyond_exact_floats_are_named(tmp_path):
    # found by tests/test_fuzz_readers.py: 1.01e19 ticks overflowed the int64 cast
    meta = "Di,0.1,0.1\nngear,1\nencRes,1024\nLi,0.3\nL,1\n"
    (tmp_path / "x_metadata.csv").write_text(meta)
    run = tmp_path / "x_run-01.csv"
    run.write_text("0,0,0,0,0,0\n1,0.1,0,0,10,10\n2,0.2,0,0,10,101e+17\n")
    with pytest.raises(LogFormatError, match=r"line 3: tick counts must be within"):
        read_optiodom([run])
    run.write_text("0,0,0,0,0,0\n1,0.1,0,0,10,10\n2,0.2,0,0,9007199254740992,10\n")
    assert read_run(run).ticks[-1, 1] == 2**53  # (left, right): the file holds right first


RUN = "0,0,0,0,0,0\n0.05,0.1,0,0,10,10\n0.1,0.2,0,0,10,10\n0.15,0.3,0,0,10,10\n"


@pytest.mark.parametrize(
    ("line_3", "message"),
    [
        ("0.05,0.2,0,0,10,10", r"line 3: the time 0.05 s is not after the line before's 0.05 s"),
        ("0.01,0.2,0,0,10,10", r"line 3: the time 0.01 s is not after"),
        ("0.1,0.2,0,0,1_0,10", r"line 3: not all numbers"),  # float() reads 10
        ("0.1,0.2,0,0,\u0661\u0660,10", r"line 3: not all numbers"),  # float() reads 10
        ("0.1,0.2,0,0,9.5,10", r"line 3: tick counts must be integers"),
        ("0.1,inf,0,0,10,10", r"line 3: values must be finite"),
    ],
)
def test_a_malformed_run_line_is_named_by_its_line(tmp_path, line_3, message):
    run = tmp_path / "x_run-01.csv"
    lines = RUN.splitlines()
    run.write_text("\n".join([*lines[:2], line_3, *lines[3:]]) + "\n")
    with pytest.raises(LogFormatError, match=message):
        read_run(run)
    run.write_text("\n\n" + "\n".join([*lines[:2], line_3, *lines[3:]]) + "\n")
    with pytest.raises(LogFormatError, match=message.replace("line 3", "line 5")):
        read_run(run)  # blank lines counted: the file's line, not the row's


def test_motion_classes_and_breaks_by_hand():
    ticks = np.array([[0, 0]] * 3 + [[4, 0]] + [[5, 5]] * 8 + [[0, 3]] + [[-5, 5]] * 6)
    classes = motion_classes(ticks)
    assert classes[:3].tolist() == [STILL] * 3
    assert classes[3] == DRIVE  # one wheel starting: the motion nearest it
    assert classes[12] == DRIVE and classes[13] == SPIN  # a tie goes to the motion before
    assert motion_breaks(ticks) == [13]
    assert motion_breaks(ticks, min_intervals=7) == []  # the turn is too short to stand alone
    with pytest.raises(ValueError, match="min_intervals"):
        motion_breaks(ticks, min_intervals=0)


@pytest.mark.parametrize("name", OPTIODOM_SETS)
def test_real_runs_cut_into_their_legs_and_turns(name):
    _, _, runs = read_optiodom(optiodom_runs(name))
    for run in runs:
        pieces = run.motion_pieces()
        assert sum(len(p.ticks) for p in pieces) == len(run.ticks)
        np.testing.assert_array_equal(pieces[0].truth[0], run.truth[0])
        np.testing.assert_array_equal(pieces[-1].truth[-1], run.truth[-1])
        if name.startswith("square-2312"):  # no stops: 4 legs and 4 turns on the spot
            assert len(pieces) == 8
            turns = [abs(math.degrees(p.heading_change)) for p in pieces]
            assert all(80 < t < 95 for t in turns[1::2]) and all(t < 5 for t in turns[::2])
        elif name.startswith(("circular", "ivanjko")):
            assert len(pieces) == 1


def test_a_run_is_cut_into_at_most_one_piece_an_interval():
    """calibrate lsq --pieces 100000000 built 10^8 empty pieces a run (it ran out of time and
    memory); more pieces than intervals is now refused, naming the run and the most allowed."""
    _, _, runs = read_optiodom(optiodom_runs("square-230620202317")[:1])
    run = runs[0]
    n = len(run.ticks)
    pieces = run.pieces(n)
    assert len(pieces) == n and all(len(p.ticks) == 1 for p in pieces)
    with pytest.raises(
        ValueError,
        match=rf"pieces {n + 1} is more than the {n} intervals of "
        rf"run {run.name}; give at most {n}",
    ):
        run.pieces(n + 1)
