"""The resource guard's estimates (``robosurvey.budgets``) against the memory the work takes.

Each row runs one library function at a size that fits, in a fresh process, and compares the
peak resident memory it adds (the process's peak after the call less its resident memory just
before, so the inputs built first do not count) with the estimate the guard makes for that
call. The ratio measured / estimated must stay at most 1 (the guard never lets through work
that needs more than it said); far below 1 the guard refuses work that would have fitted
(the estimates are meant to be about 2x generous).

Run: ``.venv/bin/python benchmarks/budgets.py`` (or ``make bench BENCH=budgets``); about a
minute and a half, 2 GB at most.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from typing import Any

from _bench import Row, Target, table

CASES: dict[str, str] = {
    "montecarlo": "simulate_detections, 2e7 objects on 4 x 4",
    "exact": "detection_probabilities, lawn mower on 1500 x 1500",
    "simulate": "simulate, a straight of 4e6 intervals",
    "umbmark": "calibrate_simulated, 2 km squares, 5 runs, 1 iteration",
    "plan": "plan floodfill, 1000 x 1000",
}


def _rss() -> float:
    """Resident memory now [bytes]."""
    with open("/proc/self/statm", encoding="ascii") as handle:
        return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _one(kind: str) -> dict[str, float]:
    """Run one case in this process: the estimate and the memory the call adds [bytes]."""
    import robosurvey.budgets as budgets
    from robosurvey.coverage.exact import detection_probabilities
    from robosurvey.coverage.grid import Grid, Target
    from robosurvey.coverage.montecarlo import simulate_detections
    from robosurvey.coverage.planners import plan
    from robosurvey.coverage.planners.lawnmower import boustrophedon
    from robosurvey.odometry.simulator import RobotErrors, simulate, straight
    from robosurvey.odometry.umbmark import calibrate_simulated
    from robosurvey.robot import PAPER_ROBOT

    estimates: list[float] = []

    def record(needed: float, what: str, **_: Any) -> None:
        estimates.append(needed)

    budgets.check_memory = record  # type: ignore[assignment]
    target = Target(dx=0.5, dy=0.25)
    if kind == "montecarlo":
        grid = Grid(rows=4, cols=4, cell_size=1.0)
        cells = plan("lawnmower", grid)
        estimates.clear()
        base = _rss()
        simulate_detections(cells, grid, target, trials=20_000_000, rng=1)
    elif kind == "exact":
        grid = Grid(rows=1500, cols=1500, cell_size=1.0)
        cells = boustrophedon(1500, 1500)
        base = _rss()
        detection_probabilities(cells, grid, target)
    elif kind == "simulate":
        program = [straight(PAPER_ROBOT, 4e6 * PAPER_ROBOT.d_max)]
        base = _rss()
        simulate(program, PAPER_ROBOT)
    elif kind == "umbmark":
        base = _rss()
        calibrate_simulated(PAPER_ROBOT, errors=RobotErrors(), side=2000.0)
        estimates[1:] = []  # the whole calibration's, not its runs' own
    else:
        grid = Grid(rows=1000, cols=1000, cell_size=1.0)
        base = _rss()
        plan("floodfill", grid)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {"estimate": estimates[0], "added": peak - base}


def rows() -> list[Row]:
    out = []
    for kind, label in CASES.items():
        done = subprocess.run(
            [sys.executable, __file__, "--one", kind],
            check=True,
            capture_output=True,
            text=True,
        )
        found = json.loads(done.stdout.strip().splitlines()[-1])
        out.append(
            Row.once(
                f"guard: {label}",
                "MiB",
                found["added"] / 2**20,
                "its estimate",
                found["estimate"] / 2**20,
                targets=(Target(on="ratio", at_most=1.0),),
                note="measured peak added / robosurvey.budgets estimate",
            )
        )
    return out


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--one":
        print(json.dumps(_one(sys.argv[2])))
    else:
        print(table(rows()))
