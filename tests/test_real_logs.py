"""Issue 11's failure: a spec calibrated on the shipped squares must integrate the shipped
free-path and circle runs without dropping an interval (its nominal speed is not a limit),
and a stated maximum wheel speed rejects intervals loudly, with their count and lines."""

import csv
import re

import numpy as np
import pytest

from robosurvey.data import optiodom_runs
from robosurvey.io.optiodom import read_run
from robosurvey.odometry.methods import integrate
from robosurvey.robot import load_robot

SQUARES = "square-230620202317"


def write_counter_log(run, path):
    """An OptiOdom run's ticks as a microcontroller's counter log: ``t,left_total,right_total``
    (the cumulative ticks at each of the run's times)."""
    totals = np.vstack([[0, 0], np.cumsum(run.ticks, axis=0)])
    with path.open("w", newline="") as handle:
        out = csv.writer(handle)
        out.writerow(["t", "left_total", "right_total"])
        for t, (left, right) in zip(run.times.tolist(), totals.tolist(), strict=True):
            out.writerow([repr(t), left, right])


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """The spec ``umbmark calibrate --write-spec`` writes from the shipped squares."""
    from robosurvey.cli import main

    spec_path = tmp_path_factory.mktemp("spec") / "s.toml"
    argv = ["umbmark", "calibrate", "--runs", *map(str, optiodom_runs(SQUARES))]
    assert main([*argv, "--format", "optiodom", "--write-spec", str(spec_path)]) == 0
    return spec_path


def test_a_stated_top_speed_rejects_loudly(cli, tmp_path, calibrated):
    run = read_run(optiodom_runs("free-030120210001")[0])
    log, out = tmp_path / "log.csv", tmp_path / "traj.csv"
    write_counter_log(run, log)
    spec = load_robot(calibrated)
    ticks_per_s = np.abs(run.ticks).max(axis=1) / np.diff(run.times)
    fastest_rpm = ticks_per_s.max() / spec.pulses_per_revolution * 60
    # above the run's fastest wheel: nothing rejected
    above = tmp_path / "above.toml"
    above.write_text(calibrated.read_text() + f'max_wheel_speed = "{fastest_rpm * 1.01}rpm"\n')
    status, _, err = cli("odometry", "run", str(log), "--robot", str(above), "--out", str(out))
    assert status == 0 and "REJECTED" not in err and "jump" not in err
    written = np.loadtxt(out, delimiter=",", skiprows=1, usecols=(0, 1, 2, 3))
    poses = integrate(run.ticks[:, 0], run.ticks[:, 1], spec, method="paper")
    np.testing.assert_array_equal(written[:, 1:], poses)  # unchanged, to the last bit
    np.testing.assert_array_equal(written[:, 0], run.times)
    # 30 rpm, below it: every interval faster than 30 rpm (plus a pulse) is rejected, loudly
    below = tmp_path / "below.toml"
    below.write_text(calibrated.read_text() + 'max_wheel_speed = "30rpm"\n')
    limit = 30 / 60 * spec.pulses_per_revolution * np.diff(run.times) + 1
    expected = np.flatnonzero(np.abs(run.ticks).max(axis=1) > limit)
    assert 0 < len(expected) < len(run.ticks)
    status, _, err = cli("odometry", "run", str(log), "--robot", str(below), "--out", str(out))
    assert status == 0
    warning = next(line for line in err.splitlines() if "REJECTED" in line)
    assert f"{len(expected)} interval(s) REJECTED as impossible jumps" in warning
    lines = [int(n) for n in re.findall(r"\d+", warning.split("lines")[1])]
    assert lines == (expected + 3)[:20].tolist()  # line 1 header, 2 the first reading
    assert f"impossible jump (not integrated): {len(expected)}" in err
