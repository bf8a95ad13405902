"""``odometry run`` of a past commit, of this tree and polars' read + write of the same log,
timed as whole processes, interleaved (the rows of ``benchmarks/odometry_run.py``).

Not part of ``make bench`` (its name starts with ``_``): a tool for judging a change to the
command on a shared machine, where two runs minutes apart see different machines. The past
commit's package is copied out of git and put first on the path of its processes. Each
process's output goes to a file of its own, so both commands replace a file as the benchmark's
does; the two trajectories must be the same bytes.

Run: ``.venv/bin/python benchmarks/_compare_run.py COMMIT [RUNS] [INTERVALS]``
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _compare_logs import archived, command_line
from odometry_run import REFERENCE, ROBOT, write_log


def main(commit: str, runs: int, intervals: int) -> None:
    with tempfile.TemporaryDirectory() as folder:
        here = Path(folder)
        log, robot = here / "log.csv", here / "robot.toml"
        write_log(log, intervals)
        robot.write_text(ROBOT)
        source = archived(commit, here / "past")
        command = [sys.executable, "-c", "from robosurvey.cli import main; main()"]
        command += ["odometry", "run", str(log), "--robot", str(robot), "--counter", "u16"]
        command += ["--method", "midpoint", "--out"]
        cases = {
            commit[:12]: ([*command, str(here / "past.csv")], {"PYTHONPATH": str(source)}),
            "this tree": ([*command, str(here / "now.csv")], {}),
            "polars": ([sys.executable, "-c", REFERENCE, str(log), str(here / "ref.csv")], {}),
        }
        wall: dict[str, list[float]] = {key: [] for key in cases}
        print(f"load before: {os.getloadavg()}")
        for _ in range(runs):
            for key, (argv, env) in cases.items():
                start = time.perf_counter()
                subprocess.run(argv, check=True, capture_output=True, env={**os.environ, **env})
                wall[key].append(time.perf_counter() - start)
        print(f"load after: {os.getloadavg()}; {runs} runs each, best / median")
        same = (here / "past.csv").read_bytes() == (here / "now.csv").read_bytes()
        for key, times in wall.items():
            ratio = [a / b for a, b in zip(times, wall["polars"], strict=True)]
            print(
                f"{key:12s} {min(times):.3f} / {statistics.median(times):.3f} s; to polars "
                f"{min(ratio):.2f} / {statistics.median(ratio):.2f}; every run "
                + " ".join(f"{t:.2f}" for t in times)
            )
        print(f"the two trajectories are {'the same bytes' if same else 'DIFFERENT'}")


if __name__ == "__main__":
    command_line(main, __doc__, 9, 2_000_000)
