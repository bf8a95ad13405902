"""The surveying robot's mission: what the objects cost, and what closing the loop costs.

- ``run_mission`` on 8 x 8 cells with 200,000 hidden objects against the same mission with 10
  (wheel noise, so every report has its 95 % ellipse): the objects' detection and reports,
  done a hundred thousand at a time (was a Python loop per object: 1,000,000 objects took
  81 s end to end in ``robosurvey mission``). From the same runs, the cost of one object (the
  difference over the objects) against the budget that refuses missions too big for the
  machine (``robosurvey.budgets.MISSION_SECONDS_PER_OBJECT``), and the same on 64 x 64
  with 200,000 objects, where each occupied cell is tested against more poses.
- The detection alone (``first_contacts``) of the 5,000 objects of a detection curve against
  the true run's poses of a 64 x 64 mission, against the same on 8 x 8 (per object, CPU
  time): the cost of an object must not grow with the map (it did, 7.6x at the median, when
  every occupied bin scanned every pose and every object).
- A mission's ellipse coverage and its JSON document (``MissionResult.ellipse_coverage``,
  ``MissionResult.to_dict``) for 20,000 found-or-missed objects with their 95 % ellipses,
  against the mission itself (was one eigen-decomposition and one inside test per object:
  0.5 s and 1.2 s against a 0.58 s mission).
- ``run_mission`` closed loop (``waypoint_program``) against open loop on 16 x 16 cells, 10
  objects: the controller's many more moves (12x as many on 32 x 32) and their simulation.
- ``run_mission`` on 8 x 8 with a 1 m sensor range (``robosurvey mission --range 1m``), the
  exact model's explored footprints pruned to those that matter and its regions cached,
  against the same with every explored footprint's octagon united for every pattern (the
  model before; the probabilities agree to 1e-13, ``tests/test_exact_pruning.py``), caches
  emptied before each run.

Run: ``.venv/bin/python benchmarks/mission.py``
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

import robosurvey.coverage.exact as exact
from _bench import Row, Target, main, timed
from robosurvey.budgets import MISSION_SECONDS_PER_OBJECT
from robosurvey.coverage.grid import Grid
from robosurvey.coverage.objects import first_contacts, random_objects
from robosurvey.mission import MissionResult, run_mission
from robosurvey.odometry.simulator import RobotErrors
from robosurvey.robot import PAPER_ROBOT

OBJECTS = 200_000
LARGE_OBJECTS = 200_000
ELLIPSE_OBJECTS = 20_000
CURVE_OBJECTS = 5_000
NOISE = 1e-4
"""Wheel noise [m] of the simulated robot and of its estimate, so every report has an ellipse."""


def noisy(grid: Grid, objects: int) -> MissionResult:
    """The benchmark's mission: ``objects`` hidden objects, wheel noise known to the robot."""
    return run_mission(
        grid,
        PAPER_ROBOT,
        errors=RobotErrors(wheel_noise=NOISE),
        wheel_noise=NOISE,
        objects=objects,
        rng=1,
    )


def objects_rows(grid: Grid, objects: int) -> list[Row]:
    """The mission with ``objects`` against the same with 10, and the cost of one object
    (each run's difference over the objects) against the budget's rate."""
    shape = f"{grid.rows} x {grid.cols}"
    row = timed(
        f"mission, {shape}, {objects:,} objects",
        lambda: noisy(grid, objects),
        "the same mission with 10 objects",
        lambda: noisy(grid, 10),
    )
    pairs = zip(row.figures, row.references, strict=True)
    per_object = Row(
        name=f"mission, {shape}, cost of one object",
        unit="s",
        figures=tuple((f - r) / (objects - 10) for f, r in pairs),
        reference="MISSION_SECONDS_PER_OBJECT",
        references=(MISSION_SECONDS_PER_OBJECT,) * len(row.figures),
        targets=(Target(on="ratio", at_most=1.0),),
        note="the budget must not be below what an object costs",
    )
    return [row, per_object]


def detection_row() -> Row:
    """Detecting a curve's objects on the poses of a 64 x 64 mission against an 8 x 8 one,
    per object."""

    def detect(size: int) -> Callable[[], object]:
        grid = Grid(rows=size, cols=size, cell_size=0.3)
        result = run_mission(grid, PAPER_ROBOT, objects=0, curve_objects=10, rng=1)
        sample = random_objects(grid, CURVE_OBJECTS, np.random.default_rng(2))
        poses, reach = result.simulation.poses, grid.cell_size / 2
        return lambda: first_contacts(sample, result.target, poses, reach, grid.cell_size)

    return timed(
        f"detection of {CURVE_OBJECTS:,} objects, 64 x 64 mission (one thread)",
        detect(64),
        "the same on 8 x 8",
        detect(8),
        targets=(Target(on="ratio", at_most=2.0),),
        note="the same objects per map, so the ratio is that of the cost of one object",
        clock="cpu",
    )


def _cold(every_footprint: bool) -> Callable[[], object]:
    """The wide-range mission from empty caches, pruned or with every footprint."""
    grid = Grid(rows=8, cols=8, cell_size=0.3)
    pruned = exact._relevant_boxes

    def every(boxes: list[exact.Box], new: exact.Box, reach: float) -> tuple[exact.Box, ...]:
        return tuple(exact._merge_boxes(boxes))

    def run() -> object:
        for cache in (exact._pattern_probability, exact._new_region, exact._mean_area_inside):
            cache.cache_clear()
        exact._relevant_boxes = every if every_footprint else pruned  # type: ignore[assignment]
        try:
            return run_mission(grid, PAPER_ROBOT, sensor_range=1.0, objects=10, rng=1)
        finally:
            exact._relevant_boxes = pruned

    return run


def rows() -> list[Row]:
    small, large = Grid(rows=8, cols=8, cell_size=0.3), Grid(rows=16, cols=16, cell_size=0.3)
    result = noisy(small, ELLIPSE_OBJECTS)
    return [
        timed(
            f"ellipse coverage, 8 x 8, {ELLIPSE_OBJECTS:,} objects",
            lambda: result.ellipse_coverage,
            "the mission itself",
            lambda: noisy(small, ELLIPSE_OBJECTS),
        ),
        timed(
            f"mission JSON (to_dict), 8 x 8, {ELLIPSE_OBJECTS:,} objects",
            result.to_dict,
            "the mission itself",
            lambda: noisy(small, ELLIPSE_OBJECTS),
        ),
        *objects_rows(small, OBJECTS),
        *objects_rows(Grid(rows=64, cols=64, cell_size=0.3), LARGE_OBJECTS),
        detection_row(),
        timed(
            "mission, 16 x 16, closed loop, 10 objects",
            lambda: run_mission(large, PAPER_ROBOT, objects=10, rng=1),
            "the same mission open loop",
            lambda: run_mission(large, PAPER_ROBOT, objects=10, rng=1, drive="open-loop"),
        ),
        timed(
            "mission, 8 x 8, 1 m sensor range, 10 objects",
            _cold(every_footprint=False),
            "the same, every explored footprint united (before)",
            _cold(every_footprint=True),
            note="cold caches each run",
        ),
    ]


if __name__ == "__main__":
    main(rows)
