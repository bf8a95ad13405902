"""``robosurvey odometry run`` end to end against polars reading and writing the same data.

Target (issue 12): a 2,000,000-interval counter log, CSV in and CSV out, end to end at most
2 s and at most 2x the reference: a Python process that reads the same log with polars and
writes the same number of rows of four float columns (t, x, y, theta) with polars. Both are
timed as whole processes (interpreter start and imports included), both with compiled
bytecode.

Run: ``.venv/bin/python benchmarks/odometry_run.py [INTERVALS]``
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from _bench import Row, Target, cached_bytecode, main, process, timed

INTERVALS = 2_000_000
ROBOT = (
    'width = "20cm"\nwheel_diameter = "84mm"\npulses_per_revolution = 2796.8\n'
    'speed = "100rpm"\ninterval = "50ms"\nencoder = "quadrature"\nmax_wheel_speed = "300rpm"\n'
)
REFERENCE = """
import sys, polars as pl
log = pl.read_csv(sys.argv[1])
left = log["left_total"].cast(pl.Float64)
out = pl.DataFrame({"t": log["t"], "x": left.cum_sum(), "y": left * 0.5, "theta": left * 0.25})
out.write_csv(sys.argv[2])
"""


def write_log(path: Path, intervals: int) -> None:
    """A u16 counter log at 20 Hz: ``t,left_total,right_total``."""
    rng = np.random.default_rng(7)
    t = np.arange(intervals + 1) * 0.05
    left = np.cumsum(rng.integers(-40, 41, intervals + 1)) % 65536
    right = np.cumsum(rng.integers(-40, 41, intervals + 1)) % 65536
    import polars as pl

    pl.DataFrame({"t": t, "left_total": left, "right_total": right}).write_csv(path)


def rows(intervals: int = INTERVALS) -> list[Row]:
    with tempfile.TemporaryDirectory() as folder:
        here = Path(folder)
        log, robot = here / "log.csv", here / "robot.toml"
        write_log(log, intervals)
        robot.write_text(ROBOT)
        cli = Path(sys.executable).with_name("robosurvey")
        ours = [str(cli), "odometry", "run", str(log), "--robot", str(robot), "--counter", "u16"]
        ours += ["--method", "midpoint", "--out", str(here / "traj.csv")]
        theirs = [sys.executable, "-c", REFERENCE, str(log), str(here / "ref.csv")]

        # Both processes read compiled bytecode, as an installed package does (this
        # workplace sets PYTHONDONTWRITEBYTECODE, under which robosurvey's sources were
        # compiled again in every run and polars', installed compiled, were not).
        env = cached_bytecode(here / "pyc")
        process(ours, env)()  # warm-up: fills the bytecode folder

        row = timed(
            f"odometry run, {intervals / 1e6:g}M intervals CSV to CSV, end to end",
            process(ours, env),
            "polars read + write (a process)",
            process(theirs, env),
            targets=(Target(on="figure", at_most=2.0), Target(on="ratio", at_most=2.0)),
        )
        lines = sum(1 for _ in (here / "traj.csv").open()) - 1
        assert lines == intervals + 1, lines
    return [row]


if __name__ == "__main__":
    main(lambda: rows(int(sys.argv[1]) if len(sys.argv) > 1 else INTERVALS))
