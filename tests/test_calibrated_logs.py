"""A spec calibrated on the shipped squares integrates faster runs, whole (issue 11).

The spec ``--write-spec`` writes states the calibration runs' fastest wheel speed as its
nominal ``speed``; the log reader's jump limit is the spec's stated ``max_wheel_speed`` only,
so a free path or a circle driven faster than the squares loses no interval.
"""

import numpy as np
import pytest

from robosurvey.data import optiodom_runs
from robosurvey.io.optiodom import read_optiodom
from robosurvey.odometry.methods import integrate
from robosurvey.robot import load_robot

SQUARES = ("square-231220200029", "square-231220200045", "square-231220200048")
RUN_FILES = [str(p) for s in SQUARES for p in optiodom_runs(s)]


def _log(run, path):
    """The run's ticks as a cumulative counter log, t,left_total,right_total."""
    totals = np.vstack([[0, 0], np.cumsum(run.ticks, axis=0)])
    lines = [f"{t:.6f},{a},{b}\n" for t, (a, b) in zip(run.times, totals.tolist(), strict=True)]
    path.write_text("t,left_total,right_total\n" + "".join(lines))
    return path


@pytest.fixture(scope="module")
def faster_runs():
    free = read_optiodom(optiodom_runs("free-030120210001"))[2]
    circle = read_optiodom(optiodom_runs("circular-231220200121")[:1])[2]
    return [*free, *circle]


@pytest.mark.parametrize(
    "calibrate",
    [
        ("calibrate", "fit", "--model", "constant", "--sets", *SQUARES),
        ("calibrate", "lsq", "--format", "optiodom", "--runs", *RUN_FILES),
        ("umbmark", "calibrate", "--format", "optiodom", "--runs", *RUN_FILES),
    ],
    ids=["fit", "lsq", "umbmark"],
)
def test_a_square_calibrated_spec_integrates_faster_runs_whole(
    cli, tmp_path, faster_runs, calibrate
):
    spec_file = tmp_path / "spec.toml"
    status, _, _ = cli(*calibrate, "--write-spec", str(spec_file))
    assert status == 0
    spec = load_robot(spec_file)
    squares = [r for s in SQUARES for r in read_optiodom(optiodom_runs(s))[2]]
    fastest_square = max(int(np.abs(r.ticks).max()) for r in squares)
    assert spec.max_wheel_speed is None  # nothing the reader could take for a limit
    assert "max_wheel_speed" not in spec_file.read_text()
    # the runs are faster than any square: the old jump limit (1.5 x the nominal speed) cut them
    assert any(np.abs(r.ticks).max() > 1.5 * fastest_square for r in faster_runs)
    for run in faster_runs:
        log, out = _log(run, tmp_path / f"{run.name}.csv"), tmp_path / f"{run.name}_odom.csv"
        status, _, err = cli(
            "odometry", "run", str(log), "--robot", str(spec_file), "--method", "midpoint",
            "--out", str(out),
        )  # fmt: skip
        assert status == 0 and "jump" not in err and "reject" not in err, err
        assert f"{len(run.ticks)} intervals read" in err
        table = np.loadtxt(out, delimiter=",", skiprows=1, usecols=(1, 2, 3))
        expected = integrate(run.ticks[:, 0], run.ticks[:, 1], spec, method="midpoint")
        np.testing.assert_allclose(table, expected, rtol=1e-8, atol=1e-8)
