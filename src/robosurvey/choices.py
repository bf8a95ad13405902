"""The names a user chooses among, and the limits the command line states in its help.

They live here, in a module that imports only the standard library, so that the command line
builds its whole parser (and answers ``--help``) without importing numpy, the planners or the
file readers: a command pays for what it runs, not for every other command (see
``benchmarks/startup.py``). The modules that implement the choices take their names from here
and re-export them (``robosurvey.coverage.planners.PLANNERS`` is :data:`PLANNERS`), and each
checks that what it registers matches.
"""

from __future__ import annotations

from typing import Final, Literal, get_args

__all__ = [
    "COUNTERS",
    "DEFAULT_BEAM",
    "DEFAULT_BEAM_CELLS",
    "DRIVES",
    "FIT_METHODS",
    "MAX_FREE",
    "METHOD_NAMES",
    "PLANNERS",
    "THOROUGH_BEAM",
    "TIME_UNITS",
    "TURN_KINDS",
    "VALIDATION_NAMES",
    "CounterKind",
    "Drive",
    "MethodName",
    "PlannerName",
    "TimeUnit",
    "TurnKind",
]

PlannerName = Literal["lawnmower", "floodfill", "probabilistic"]
PLANNERS: Final[tuple[PlannerName, ...]] = get_args(PlannerName)
"""The planners' names, in the order the command line and the report list them
(:mod:`robosurvey.coverage.planners`)."""

DEFAULT_BEAM: Final = 512
"""The default widest beam (after 64 and 256), on maps of at most :data:`DEFAULT_BEAM_CELLS`
free cells: within 1 % of the exact optimum on every grid 4 x 4 .. 5 x 6 (worst +0.38 %; a
beam of 64 alone is +1.88 %, 256 +1.61 %), 0.2 s a map at the median, 0.5 s at most
(:mod:`robosurvey.coverage.planners.improve`)."""

DEFAULT_BEAM_CELLS: Final = 30
"""The largest map the default searches: beyond it a search costs seconds for little gain."""

THOROUGH_BEAM: Final = 1024
"""A beam that puts the planner within 1 % of the exact optimum on every grid 4 x 4 .. 5 x 6
(worst +0.11 %, about 0.4 s a map; ``benchmarks/optimum.py``), used by the report's optimum
section and by :func:`~robosurvey.coverage.optimum.optimum`'s upper bound."""

MAX_FREE: Final = 40
"""Free cells beyond which the optimum is refused outright (its states grow about 1.5x per
cell: 40 cells would hold some 2 x 10^7 states, 28 GB, for 25 minutes;
:mod:`robosurvey.coverage.optimum`)."""

TurnKind = Literal["pivot", "spin"]
"""``pivot``: turn on one wheel, the other inhibited (the paper's movement 2);
``spin``: turn on the spot, wheels in opposite directions (Borenstein's UMBmark)."""
TURN_KINDS: Final[tuple[str, ...]] = get_args(TurnKind)

Drive = Literal["closed-loop", "open-loop"]
"""How a robot drives a plan: steering by its odometry from waypoint to waypoint
(:func:`~robosurvey.odometry.waypoints.waypoint_program`), or by relative moves with nothing
to close the loop (:func:`~robosurvey.odometry.simulator.odometry_driven_program`)."""
DRIVES: Final[tuple[str, ...]] = get_args(Drive)

MethodName = Literal["paper", "midpoint", "euler", "exact", "recursive-half"]
METHOD_NAMES: Final[tuple[str, ...]] = get_args(MethodName)
"""The odometry methods' names (:data:`robosurvey.odometry.methods.METHODS`)."""

FIT_METHODS: Final[dict[str, tuple[str, str, str]]] = {
    "fit": ("constant", "start", "none"),
    "fit-scrub": ("scrub", "start", "none"),
    "fit-scrub-clock": ("scrub", "start", "drift"),
    "fit-scrub-ape": ("scrub", "aligned", "none"),
    "fit-scrub-ape-clock": ("scrub", "aligned", "drift"),
}
"""The whole-trajectory fits by name: (model, cost, clock) of
:func:`~robosurvey.odometry.trajectory_fit.fit_trajectories`."""

VALIDATION_NAMES: Final[tuple[str, ...]] = ("nominal", "umbmark", "lsq", *FIT_METHODS)
"""The calibration methods' names (:data:`robosurvey.odometry.validation.VALIDATION_METHODS`)."""

CounterKind = Literal["u16", "i16", "u32", "i32"]
COUNTERS: Final[dict[str, tuple[int, int]]] = {  # kind -> (bits, lowest value)
    "u16": (16, 0),
    "i16": (16, -(2**15)),
    "u32": (32, 0),
    "i32": (32, -(2**31)),
}
"""The encoder counters a log may hold (:mod:`robosurvey.io.logs`)."""

TimeUnit = Literal["s", "ms", "us"]
TIME_UNITS: Final[dict[str, int]] = {"s": 1, "ms": 1_000, "us": 1_000_000}
"""Units of a log's ``t`` column, each with how many of it make a second
(:mod:`robosurvey.io.logs`)."""
