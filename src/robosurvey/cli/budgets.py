"""What each command's work costs, estimated before it starts, and refused when it cannot fit.

Each function here estimates the peak memory and the duration of one command's work from its
sizes, and hands them to the resource guard (:mod:`robosurvey.resources`), which refuses work
that needs more memory than is available or longer than :data:`~robosurvey.resources.TIME_LIMIT`
with a message giving the estimate. Handlers call them first, before computing anything.

The rates are measured on the project's reference machine (2 cores, commit 737975b, peak
resident memory by ``/usr/bin/time``, less the interpreter's 80 MB) and rounded up, about
2x: the guard is meant to stop the hopeless cases (``--rows 100000``, ``--side 1000km``), not
to budget tightly. A command added later adds its function here, with its measured rates.
"""

from __future__ import annotations

import math
from typing import Final

from robosurvey.coverage.grid import Grid, Target, sensor_range_of
from robosurvey.coverage.montecarlo import montecarlo_tests
from robosurvey.resources import check_memory, check_time
from robosurvey.robot import RobotSpec

__all__ = [
    "check_field",
    "check_mission",
    "check_plan",
    "check_square",
    "check_survey",
    "check_umbmark",
]

# survey: 14 s and 570 MB for 1000 x 1000 cells (exact model and three planners)
SURVEY_BYTES_PER_CELL: Final = 1024.0
SURVEY_SECONDS_PER_CELL: Final = 3e-5
# Monte Carlo: about 1e7 object-footprint tests per second
MONTECARLO_SECONDS_PER_TEST: Final = 2e-7
# plan: 8 s and 350 MB for the probabilistic planner on 1000 x 1000
PLAN_BYTES_PER_CELL: Final = 512.0
PLAN_SECONDS_PER_CELL: Final = 2e-5
# mission: 22 s and 100 MB for 100 x 100 cells; 120 MB for 100000 objects
MISSION_BYTES_PER_CELL: Final = 16384.0
MISSION_SECONDS_PER_CELL: Final = 4e-3
MISSION_BYTES_PER_OBJECT: Final = 2048.0
# each object, best / median of 5 (`benchmarks/mission.py`: the mission with 200,000 objects
# less the same with 10, wheel noise known; commit 85cb618, load 2.9 on 2 cores): 1.21e-5 /
# 1.33e-5 s on 8 x 8, 1.32e-5 / 2.17e-5 s on 64 x 64 (7.7e-6 s on 8 x 8 on a quiet machine).
# Since each object is tested only against the poses near it (coverage.objects.first_contacts,
# load 5 on 2 cores): 1.06e-5 / 1.35e-5 s on 8 x 8, 2.3e-6 / 9.7e-6 s on 64 x 64; the
# detection alone costs an object 1.49x as much on 64 x 64 as on 8 x 8 (was 23.5x). Was 1.2e-4.
MISSION_SECONDS_PER_OBJECT: Final = 4e-5
# its JSON (`robosurvey mission --wheel-noise 1e-4m --objects N`, /usr/bin/time, quiet
# machine): 1.58 GB peak and 19.4 s for 400,000 objects against 0.416 GB and 5.2 s without
# --json: 2.9 kB and 3.6e-5 s more per object, about half of it making the values JSON-ready
# (numpy to Python, NaN to null), half the text. Set at about twice that. Was 10240 B and
# 1.6e-4 s while the dump was indented throughout (Python's json then never uses its
# compiled encoder).
MISSION_JSON_BYTES_PER_OBJECT: Final = 6144.0
MISSION_JSON_SECONDS_PER_OBJECT: Final = 8e-5
# field: --cells 9 s and 220 MB, --plot 15 s and 245 MB for 1000 x 1000 cells (with other
# work on the machine; commit 3cff154)
FIELD_CELLS_BYTES_PER_CELL: Final = 512.0
FIELD_CELLS_SECONDS_PER_CELL: Final = 2e-5
FIELD_PLOT_BYTES_PER_CELL: Final = 512.0
FIELD_PLOT_SECONDS_PER_CELL: Final = 3e-5
# UMBmark simulation: 2 s and 210 MB for two 4 km squares (820,000 intervals)
UMBMARK_BYTES_PER_INTERVAL: Final = 512.0
UMBMARK_SECONDS_PER_INTERVAL: Final = 5e-6
UMBMARK_SECONDS_PER_RUN: Final = 1e-3


def _cells(grid: Grid) -> str:
    return f"{grid.rows} x {grid.cols} cells"


def check_survey(
    grid: Grid, target: Target, *, sensor_range: float | None, trials: int, paths: int
) -> None:
    """``survey``: the exact model on every path, and the Monte Carlo of ``trials`` objects."""
    cells = float(grid.rows) * grid.cols
    what = f"a survey of {_cells(grid)}"
    check_memory(cells * SURVEY_BYTES_PER_CELL, what)
    tests = montecarlo_tests(grid, target, trials=trials, sensor_range=sensor_range) * paths
    # the exact model clips every footprint within reach of each step: (2 reach + 1)^2 of them
    r = sensor_range_of(grid, sensor_range)
    reach = (r + target.circumradius) / grid.cell_size
    seconds = (
        cells * SURVEY_SECONDS_PER_CELL * max(paths, 1) / 3 * max(1.0, (2 * reach + 1) / 3) ** 2
    )
    seconds += tests * MONTECARLO_SECONDS_PER_TEST
    check_time(seconds, what + (f" with {trials} Monte Carlo objects per path" if trials else ""))


def check_plan(grid: Grid) -> None:
    """``plan``: one planner's path."""
    cells = float(grid.rows) * grid.cols
    check_memory(cells * PLAN_BYTES_PER_CELL, f"a plan of {_cells(grid)}")
    check_time(cells * PLAN_SECONDS_PER_CELL, f"a plan of {_cells(grid)}")


def check_field(grid: Grid, *, cells: bool, plot: bool) -> None:
    """``field``: writing every cell (``--cells``) and drawing every cell (``--plot``); the
    description alone costs nothing per cell of an open grid."""
    n = float(grid.rows) * grid.cols
    for wanted, option, memory, seconds in (
        (cells, "--cells", FIELD_CELLS_BYTES_PER_CELL, FIELD_CELLS_SECONDS_PER_CELL),
        (plot, "--plot", FIELD_PLOT_BYTES_PER_CELL, FIELD_PLOT_SECONDS_PER_CELL),
    ):
        if wanted:
            what = f"field {option} of {_cells(grid)}"
            check_memory(n * memory, what)
            check_time(n * seconds, what)


def check_mission(grid: Grid, *, objects: int, json: bool = False) -> None:
    """``mission``: the simulated drive over every cell and the ``objects`` hidden ones (and,
    with ``json``, a JSON document that lists every object)."""
    cells = float(grid.rows) * grid.cols
    what = f"a mission over {_cells(grid)} with {objects} objects" + (" as JSON" if json else "")
    per_object = MISSION_BYTES_PER_OBJECT + (MISSION_JSON_BYTES_PER_OBJECT if json else 0.0)
    check_memory(cells * MISSION_BYTES_PER_CELL + objects * per_object, what)
    seconds = MISSION_SECONDS_PER_OBJECT + (MISSION_JSON_SECONDS_PER_OBJECT if json else 0.0)
    check_time(cells * MISSION_SECONDS_PER_CELL + objects * seconds, what)


def check_square(spec: RobotSpec, *, side: float, methods: int) -> None:
    """``odometry square``: one square of ``side``, integrated by ``methods`` methods."""
    intervals = 4 * side / spec.d_max + 4 * spec.turn_time("pivot", math.pi / 2) / spec.needed(
        "interval", "simulating"
    )
    what = f"a square of {side:g} m"
    check_memory(intervals * (UMBMARK_BYTES_PER_INTERVAL + 128 * methods), what)
    check_time(intervals * UMBMARK_SECONDS_PER_INTERVAL * (1 + methods), what)


def check_umbmark(spec: RobotSpec, *, side: float, runs: int, iterations: int) -> None:
    """``umbmark simulate``: ``runs`` squares of ``side`` per direction, before and after each
    of up to ``iterations`` calibrations."""
    per_run = 4 * side / spec.d_max + 4 * spec.turn_time("spin", math.pi / 2) / spec.needed(
        "interval", "simulating"
    )
    total_runs = 2.0 * runs * (iterations + 1)
    what = f"UMBmark with {runs} runs per direction of {side:g} m squares"
    # one run's arrays at a time, plus the stored results of all (about 40 B per interval)
    check_memory(per_run * (UMBMARK_BYTES_PER_INTERVAL + 64 * total_runs), what)
    seconds = total_runs * (per_run * UMBMARK_SECONDS_PER_INTERVAL + UMBMARK_SECONDS_PER_RUN)
    check_time(seconds, what)
