"""What each piece of work costs, estimated before it starts, and refused when it cannot fit.

One place for the estimates of the library's functions whose memory or time grows with a size
the caller chooses (Monte Carlo objects, the cells of a grid and the steps of a path, the
intervals of a simulated drive, UMBmark's squares, a mission's objects, a campaign's cases)
and of the commands built on them. Each ``check_*`` function here estimates the peak memory
and the duration from the sizes and hands them to the resource guard
(:mod:`robosurvey.resources`), which raises :class:`~robosurvey.errors.ResourceError` with the
estimate for work that needs more memory than is available or longer than
:data:`~robosurvey.resources.TIME_LIMIT`. The library's functions call them first, before they
allocate anything; the command-line handlers call the same functions (and the commands'
composite ones, :func:`check_survey`) before reading or computing anything, so the API and the
CLI refuse the same work with the same message.

The rates are measured on the project's reference machine (2 cores; peak resident memory by
``/usr/bin/time``, less the interpreter's) and rounded up, about 2x: the guard is meant to
stop the hopeless cases (``trials=10**13``, ``--rows 100000``, ``--side 1000km``), not to
budget tightly. A function added later adds its estimate here, with its measured rates.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Final

from robosurvey.resources import check_memory, check_time

if TYPE_CHECKING:
    from robosurvey.coverage.grid import Grid, Target
    from robosurvey.robot import RobotSpec, TurnKind

__all__ = [
    "check_detection",
    "check_field",
    "check_log",
    "check_mission",
    "check_montecarlo",
    "check_objects",
    "check_plan",
    "check_planner",
    "check_simulation",
    "check_square",
    "check_survey",
    "check_umbmark",
]

# survey: 14 s and 570 MB for 1000 x 1000 cells (exact model and three planners)
SURVEY_BYTES_PER_CELL: Final = 1024.0
SURVEY_SECONDS_PER_CELL: Final = 3e-5
# the exact model alone (coverage.exact.detection_probabilities), a lawn mower path entering
# each cell once (commit bfff321, nice 19 under load 2): 825 MB and 17.7 s for 3000 x 3000
# cells (9e6 steps and 9e6 cells; the planner's 290 MB apart), 258 MB for 1500 x 1500
# (`benchmarks/budgets.py`): 46-60 B and 1e-6 s for each step and each cell, at R = S / 2
DETECTION_BYTES_PER_STEP: Final = 128.0
DETECTION_SECONDS_PER_STEP: Final = 5e-6
# Monte Carlo (coverage.montecarlo.simulate_detections): about 1e7 object-footprint tests per
# second; 8.1 B per object held (its detection step; 444 MB for 5e7 objects on 4 x 4, of which
# 66 MB the fixed working set of its chunks), and the first steps of the grid's nodes and
# edges, padded (three int64 arrays and their copies)
MONTECARLO_SECONDS_PER_TEST: Final = 2e-7
MONTECARLO_BYTES_PER_OBJECT: Final = 16.0
MONTECARLO_BYTES_PER_CELL: Final = 64.0
# random objects (coverage.objects.random_objects): three float64 per object and the
# temporaries of drawing them
OBJECT_BYTES: Final = 96.0
FREE_CELL_BYTES: Final = 32.0  # the free cells' (row, col), int64
# plan: 8 s and 350 MB for the probabilistic planner on 1000 x 1000 (the command, with its
# output's text)
PLAN_BYTES_PER_CELL: Final = 512.0
PLAN_SECONDS_PER_CELL: Final = 2e-5
# a planner alone (coverage.planners.plan; nice 19, load 5, commit 740e8be): 33-36 MiB and
# 0.9-10.8 s (probabilistic, floodfill) on 1000 x 1000 cells with two blocked rectangles,
# 45 MiB open, 160 MiB for the lawn mower on 2000 x 2000: 35-47 B and up to 1.1e-5 s a cell
PLANNER_BYTES_PER_CELL: Final = 128.0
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
# a simulated drive (odometry.simulator.simulate), a straight of N intervals (commit bfff321,
# nice 19 under load 2): 339 MB and 1.6 s for 1e6, 1318 MB and 4.8 s for 4e6, 2603 MB and
# 11.3 s for 8e6: 330-355 B and 1.2-1.6e-6 s an interval
SIMULATION_BYTES_PER_INTERVAL: Final = 512.0
SIMULATION_SECONDS_PER_INTERVAL: Final = 5e-6
# UMBmark simulation: 2 s and 210 MB for two 4 km squares (820,000 intervals); 1.16 GB and
# 131 s for the default `umbmark simulate --side 10km` (20 runs of 1.02e6 intervals, nice 19,
# load 2): one run's simulation (about 345 B an interval) and the 10 runs of one UMBmark,
# held until its result is computed (about 70 B an interval each); the calibrations after
# it hold no more
UMBMARK_BYTES_PER_HELD_INTERVAL: Final = 128.0
UMBMARK_SECONDS_PER_RUN: Final = 1e-3
# an encoder log read whole (io.logs.read_encoder_log): peak memory 2.10-2.13 times the file
# (`make bench BENCH=logs`, 10M lines); read whole and integrated with the poses' covariances
# or drawn (`odometry run --wheel-noise` or `--plot`, a 53 MB log of 2e6 counter lines, nice
# 19, commit a7a61e6): 432 MB and 434 MB peak, 8.1 times the file (the streamed run without
# them: 180 MB whatever the file's size)
LOG_BYTES_PER_FILE_BYTE: Final = 3.0
LOG_INTEGRATED_BYTES_PER_FILE_BYTE: Final = 16.0


def _cells(grid: Grid) -> str:
    return f"{grid.rows} x {grid.cols} cells"


def _reach_factor(grid: Grid, target: Target, sensor_range: float | None) -> float:
    """How much more a footprint test costs than at R = S / 2 for a point: the footprints
    within reach of each step, ``(2 reach + 1)^2``, over the 9 of the paper's case."""
    from robosurvey.coverage.grid import sensor_range_of

    reach = (sensor_range_of(grid, sensor_range) + target.circumradius) / grid.cell_size
    return max(1.0, (2 * reach + 1) / 3) ** 2


def check_detection(grid: Grid, target: Target, *, steps: int, sensor_range: float | None) -> None:
    """The exact model (:func:`~robosurvey.coverage.exact.detection_probabilities`) of a path
    of ``steps`` steps on ``grid``."""
    size = float(steps) + float(grid.rows) * grid.cols
    what = f"the exact detection model of a {steps}-step path on {_cells(grid)}"
    check_memory(size * DETECTION_BYTES_PER_STEP, what)
    factor = _reach_factor(grid, target, sensor_range)
    check_time(size * DETECTION_SECONDS_PER_STEP * factor, what)


def check_montecarlo(
    grid: Grid, target: Target, *, trials: int, sensor_range: float | None
) -> None:
    """The Monte Carlo (:func:`~robosurvey.coverage.montecarlo.simulate_detections`) of
    ``trials`` objects on ``grid`` (its time from its object-footprint tests,
    :func:`~robosurvey.coverage.montecarlo.montecarlo_tests`)."""
    from robosurvey.coverage.montecarlo import montecarlo_tests  # it calls this module

    tests = montecarlo_tests(grid, target, trials=trials, sensor_range=sensor_range)
    what = f"a Monte Carlo of {trials} objects on {_cells(grid)}"
    cells = float(grid.rows) * grid.cols
    check_memory(
        float(trials) * MONTECARLO_BYTES_PER_OBJECT + cells * MONTECARLO_BYTES_PER_CELL, what
    )
    check_time(tests * MONTECARLO_SECONDS_PER_TEST, what)


def check_objects(grid: Grid, count: int) -> None:
    """``count`` random objects drawn at once on ``grid``
    (:func:`~robosurvey.coverage.objects.random_objects`: they, and the free cells listed)."""
    cells = float(grid.rows) * grid.cols
    check_memory(
        float(count) * OBJECT_BYTES + cells * FREE_CELL_BYTES,
        f"{count} random objects on {_cells(grid)}",
    )


def check_survey(
    grid: Grid, target: Target, *, sensor_range: float | None, trials: int, paths: int
) -> None:
    """``survey``: the exact model on every path, and the Monte Carlo of ``trials`` objects."""
    from robosurvey.coverage.montecarlo import montecarlo_tests  # it calls this module

    cells = float(grid.rows) * grid.cols
    what = f"a survey of {_cells(grid)}"
    check_memory(cells * SURVEY_BYTES_PER_CELL, what)
    tests = montecarlo_tests(grid, target, trials=trials, sensor_range=sensor_range) * paths
    seconds = (
        cells
        * SURVEY_SECONDS_PER_CELL
        * max(paths, 1)
        / 3
        * _reach_factor(grid, target, sensor_range)
    )
    seconds += tests * MONTECARLO_SECONDS_PER_TEST
    check_time(seconds, what + (f" with {trials} Monte Carlo objects per path" if trials else ""))


def _check_per_cell(grid: Grid, what: str, *, memory: float, seconds: float) -> None:
    """Work of ``memory`` bytes and ``seconds`` for each cell of ``grid``."""
    cells = float(grid.rows) * grid.cols
    what = f"{what} of {_cells(grid)}"
    check_memory(cells * memory, what)
    check_time(cells * seconds, what)


def check_plan(grid: Grid) -> None:
    """``plan``: one planner's path, and the text of it written out."""
    _check_per_cell(grid, "a plan", memory=PLAN_BYTES_PER_CELL, seconds=PLAN_SECONDS_PER_CELL)


def check_planner(grid: Grid) -> None:
    """:func:`~robosurvey.coverage.planners.plan`: one planner's path."""
    _check_per_cell(grid, "a plan", memory=PLANNER_BYTES_PER_CELL, seconds=PLAN_SECONDS_PER_CELL)


def check_field(grid: Grid, *, cells: bool, plot: bool) -> None:
    """``field``: writing every cell (``--cells``) and drawing every cell (``--plot``); the
    description alone costs nothing per cell of an open grid."""
    for wanted, option, memory, seconds in (
        (cells, "--cells", FIELD_CELLS_BYTES_PER_CELL, FIELD_CELLS_SECONDS_PER_CELL),
        (plot, "--plot", FIELD_PLOT_BYTES_PER_CELL, FIELD_PLOT_SECONDS_PER_CELL),
    ):
        if wanted:
            _check_per_cell(grid, f"field {option}", memory=memory, seconds=seconds)


def check_mission(grid: Grid, *, objects: int, json: bool = False) -> None:
    """``mission`` and :func:`~robosurvey.mission.run_mission`: the simulated drive over every
    cell and the ``objects`` hidden ones (and, with ``json``, a JSON document that lists every
    object)."""
    cells = float(grid.rows) * grid.cols
    what = f"a mission over {_cells(grid)} with {objects} objects" + (" as JSON" if json else "")
    per_object = MISSION_BYTES_PER_OBJECT + (MISSION_JSON_BYTES_PER_OBJECT if json else 0.0)
    check_memory(cells * MISSION_BYTES_PER_CELL + objects * per_object, what)
    seconds = MISSION_SECONDS_PER_OBJECT + (MISSION_JSON_SECONDS_PER_OBJECT if json else 0.0)
    check_time(cells * MISSION_SECONDS_PER_CELL + objects * seconds, what)


def check_simulation(intervals: float, duration: float) -> None:
    """A simulated drive (:func:`~robosurvey.odometry.simulator.simulate`) of ``intervals``
    encoder intervals, ``duration`` seconds of driving."""
    what = f"a simulated drive of {duration:.4g} s ({intervals:.3g} intervals)"
    check_memory(intervals * SIMULATION_BYTES_PER_INTERVAL, what)
    check_time(intervals * SIMULATION_SECONDS_PER_INTERVAL, what)


def _square_intervals(spec: RobotSpec, side: float, turns: TurnKind) -> float:
    """Encoder intervals of one square of ``side`` [m] (four sides, four turns)."""
    interval = spec.needed("interval", "simulating")
    return 4 * side / spec.d_max + 4 * spec.turn_time(turns, math.pi / 2) / interval


def check_square(spec: RobotSpec, *, side: float, methods: int) -> None:
    """``odometry square`` and :func:`~robosurvey.odometry.square.run_square`: one square of
    ``side``, integrated by ``methods`` methods."""
    intervals = _square_intervals(spec, side, "pivot")
    what = f"a square of {side:g} m"
    check_memory(intervals * (SIMULATION_BYTES_PER_INTERVAL + 128 * methods), what)
    check_time(intervals * SIMULATION_SECONDS_PER_INTERVAL * (1 + methods), what)


def check_umbmark(spec: RobotSpec, *, side: float, runs: int, iterations: int) -> None:
    """``umbmark simulate`` and the simulated UMBmark of :mod:`robosurvey.odometry.umbmark`:
    ``runs`` squares of ``side`` per direction, before and after each of up to ``iterations``
    calibrations (0: one UMBmark)."""
    per_run = _square_intervals(spec, side, "spin")
    total_runs = 2.0 * runs * (iterations + 1)
    what = f"UMBmark with {runs} runs per direction of {side:g} m squares"
    # one run's arrays at a time, plus the runs of one UMBmark
    held = UMBMARK_BYTES_PER_HELD_INTERVAL * 2 * runs
    check_memory(per_run * (SIMULATION_BYTES_PER_INTERVAL + held), what)
    seconds = total_runs * (per_run * SIMULATION_SECONDS_PER_INTERVAL + UMBMARK_SECONDS_PER_RUN)
    check_time(seconds, what)


def check_log(size: float, what: str, *, integrated: bool = False) -> None:
    """Reading a whole encoder log of ``size`` bytes
    (:func:`~robosurvey.io.logs.read_encoder_log`), and with ``integrated`` its poses and
    their covariances or figure (``odometry run --wheel-noise`` or ``--plot``)."""
    rate = LOG_INTEGRATED_BYTES_PER_FILE_BYTE if integrated else LOG_BYTES_PER_FILE_BYTE
    check_memory(size * rate, f"reading {what} ({size:.3g} bytes)")
