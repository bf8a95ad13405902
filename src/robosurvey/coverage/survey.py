"""Judging paths: every metric of one path, and planners compared on one area."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.budgets import check_detection, check_montecarlo, check_survey
from robosurvey.coverage.exact import DEFAULT_ORIENTATIONS, detection_probabilities
from robosurvey.coverage.grid import Grid, Target, check_cells, sensor_range_of
from robosurvey.coverage.metrics import (
    PathShape,
    expected_value,
    koopman_expected_time,
    paper_pn,
    path_shape,
    step_times,
)
from robosurvey.coverage.montecarlo import (
    MonteCarloResult,
    Rng,
    check_trials,
    empirical_cdf,
    simulate_detections,
)
from robosurvey.coverage.planners import (
    PLANNERS,
    Start,
    check_improvement,
    improvement,
    plan,
    planner_record,
)
from robosurvey.errors import expect
from robosurvey.robot import PAPER_ROBOT, RobotSpec, TurnKind

__all__ = [
    "MonteCarloSummary",
    "PathEvaluation",
    "SurveyComparison",
    "SweepResult",
    "compare_planners",
    "evaluate_path",
    "sweep_grids",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class MonteCarloSummary:
    """Monte Carlo estimate of a path's detection time.

    ``expected_steps``/``expected_s`` are means over the detected objects with their 95 %
    confidence intervals ``ci95_steps``/``ci95_s``; ``cdf`` ``(K,)`` is the empirical CDF.
    """

    trials: int
    detected_fraction: float
    expected_steps: float
    ci95_steps: tuple[float, float]
    expected_s: float
    ci95_s: tuple[float, float]
    cdf: NDArray[np.float64]

    @classmethod
    def from_result(
        cls, result: MonteCarloResult, times: NDArray[np.float64]
    ) -> MonteCarloSummary:
        """Summarise detection steps, with ``times`` ``(K,)`` mapping steps to seconds."""
        mean, lo, hi = result.expected()
        mean_s, lo_s, hi_s = result.expected(times)
        return cls(
            trials=result.trials,
            detected_fraction=result.detected_fraction,
            expected_steps=mean,
            ci95_steps=(lo, hi),
            expected_s=mean_s,
            ci95_s=(lo_s, hi_s),
            cdf=empirical_cdf(result, len(times)),
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return {
            "trials": self.trials,
            "detected_fraction": self.detected_fraction,
            "expected_detection_steps": self.expected_steps,
            "ci95": list(self.ci95_steps),
            "expected_detection_s": self.expected_s,
            "ci95_s": list(self.ci95_s),
        }


@dataclass(frozen=True, slots=True, kw_only=True)
class PathEvaluation:
    """Everything robosurvey measures of one path.

    Attributes
    ----------
    name
        Planner name, or a label for a path made elsewhere.
    cells
        ``(K, 2)`` the path.
    shape
        Steps, length, turns, revisits.
    coverage
        Fraction of the free area inside the path's sensor footprint.
    probabilities
        ``(K,)`` probability that step k detects the object (exact).
    times
        ``(K,)`` time at which each step is reached [s].
    expected_steps, expected_s
        Expected detection time given detection, in steps and seconds.
    efficiency
        Search efficiency, Koopman's limit over ``expected_steps`` (1.0 for an ideal
        searcher that never overlaps its track); NaN for a path that may miss the object
        (detection probability below :data:`COMPLETE`), whose ``expected_steps`` is a mean
        over the objects it finds, for one that sees everything at the start, and under a
        non-uniform prior (Koopman's limit assumes a uniform object, so it bounds nothing
        there; hold such a path against :func:`~robosurvey.coverage.optimum.optimum`).
    efficiency_time
        The same in seconds, where turning time counts against the path.
    pn
        The paper's P_n, one per new cell (:func:`~robosurvey.coverage.metrics.paper_pn`).
    montecarlo
        The independent Monte Carlo check, when asked for.
    """

    name: str
    cells: NDArray[np.int64]
    shape: PathShape
    coverage: float
    probabilities: NDArray[np.float64]
    times: NDArray[np.float64]
    expected_steps: float
    expected_s: float
    efficiency: float
    efficiency_time: float
    pn: NDArray[np.float64]
    montecarlo: MonteCarloSummary | None = None

    @property
    def cdf(self) -> NDArray[np.float64]:
        """``(K,)`` cumulative probability of detection at each step."""
        return np.cumsum(self.probabilities)

    @property
    def detection_probability(self) -> float:
        """Probability that the path detects the object at all."""
        return float(self.probabilities.sum())

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (the ``planners`` entries of ``robosurvey survey --json``)."""
        out: dict[str, Any] = {
            "name": self.name,
            "steps": self.shape.steps,
            "length_m": self.shape.length,
            "turns": self.shape.turns,
            "revisits": self.shape.revisits,
            "coverage": self.coverage,
            "detection_probability": self.detection_probability,
            "expected_detection_steps": self.expected_steps,
            "expected_detection_s": self.expected_s,
            "efficiency": self.efficiency,
            "efficiency_time": self.efficiency_time,
            "cdf": self.cdf.tolist(),
            "times_s": self.times.tolist(),
            "paper_pn": self.pn.tolist(),
        }
        if self.montecarlo is not None:
            out["montecarlo"] = self.montecarlo.to_dict()
        return out


def evaluate_path(
    cells: NDArray[np.int64],
    grid: Grid,
    target: Target,
    *,
    name: str = "path",
    sensor_range: float | None = None,
    robot: RobotSpec = PAPER_ROBOT,
    turn: TurnKind = "pivot",
    trials: int = 0,
    rng: Rng = None,
    orientations: int = DEFAULT_ORIENTATIONS,
    progress: bool = False,
) -> PathEvaluation:
    """Measure a path: shape, exact detection curve, expected times, efficiency, P_n, Monte Carlo.

    Parameters
    ----------
    cells
        ``(K, 2)`` path of ``(row, col)``, starting at any free cell.
    grid, target
        The area and the hidden object.
    name
        Label of the path.
    sensor_range
        R [m]; ``None`` for S / 2.
    robot, turn
        Speed and turn time that turn steps into seconds.
    trials
        Monte Carlo objects (0: none).
    rng
        Seed or Generator for the Monte Carlo objects.
    orientations
        Orientation samples of the exact average.
    progress
        Progress bar on stderr during Monte Carlo.

    Raises
    ------
    ResourceError
        The exact model or the Monte Carlo is too big for the memory available or the time
        limit (:mod:`robosurvey.budgets`); raised before either starts.
    """
    cells = check_cells(cells, grid)
    target.check_fits(grid)
    r = sensor_range_of(grid, sensor_range)
    # the Monte Carlo's size refused before the exact model's work, not after it
    check_detection(grid, target, steps=len(cells), sensor_range=r)
    if trials:
        check_montecarlo(grid, target, trials=check_trials(trials), sensor_range=r)
    probabilities = detection_probabilities(
        cells, grid, target, sensor_range=r, orientations=orientations
    )
    coverage = float(
        detection_probabilities(cells, grid, Target(dx=0, dy=0), sensor_range=r).sum()
    )
    times = step_times(cells, grid, robot, turn=turn)
    expected_s = expected_value(probabilities, times)
    expected_steps = expected_value(probabilities, np.arange(len(cells), dtype=np.float64))
    # efficiency compares with a search that finds every uniformly placed object: it means
    # something only for a path that does too (a partial path's E[T] is a mean over the
    # objects it finds) and for a uniform prior (under a prior Koopman's limit is no bound)
    complete = float(probabilities.sum()) >= COMPLETE and grid.is_uniform
    limit_s = koopman_expected_time(grid, target, r, robot.straight_speed)
    limit_steps = limit_s * robot.straight_speed / grid.cell_size
    mc = None
    if trials:
        result = simulate_detections(
            cells, grid, target, trials=trials, sensor_range=r, rng=rng, progress=progress
        )
        mc = MonteCarloSummary.from_result(result, times)
    return PathEvaluation(
        name=name,
        cells=cells,
        shape=path_shape(cells, grid),
        coverage=coverage,
        probabilities=probabilities,
        times=times,
        expected_steps=expected_steps,
        expected_s=expected_s,
        efficiency=limit_steps / expected_steps if complete and expected_steps > 0 else math.nan,
        efficiency_time=limit_s / expected_s if complete and expected_s > 0 else math.nan,
        pn=paper_pn(cells, grid, target),
        montecarlo=mc,
    )


COMPLETE: Final = 1 - 1e-9
"""Detection probability from which a path counts as exploring the whole area."""


@dataclass(frozen=True, slots=True, kw_only=True)
class SurveyComparison:
    """Planners (or given paths) evaluated on one area, beside Koopman's limit.

    ``planner_records`` holds, for each of the first evaluations (those a planner made), the
    planner and the options it ran with, as ``plan --out`` and ``mission --json`` record them
    (:func:`~robosurvey.coverage.planners.planner_record`); the given paths after them have
    none.
    """

    grid: Grid
    target: Target
    sensor_range: float
    robot: RobotSpec
    limit_s: float
    evaluations: tuple[PathEvaluation, ...]
    planner_records: tuple[dict[str, Any], ...] = ()

    @property
    def limit_steps(self) -> float:
        """Koopman's expected detection time in steps (moves of one cell)."""
        return self.limit_s * self.robot.straight_speed / self.grid.cell_size

    def by_name(self, name: str) -> PathEvaluation:
        """The evaluation of the planner or path called ``name``."""
        for evaluation in self.evaluations:
            if evaluation.name == name:
                return evaluation
        raise KeyError(name)

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``robosurvey survey --json``."""
        return {
            "grid": {
                "rows": self.grid.rows,
                "cols": self.grid.cols,
                "cell_size_m": self.grid.cell_size,
            },
            "object": {"dx_m": self.target.dx, "dy_m": self.target.dy},
            "sensor_range_m": self.sensor_range,
            "robot": self.robot.name,
            "limit": {
                "expected_detection_steps": self.limit_steps,
                "expected_detection_s": self.limit_s,
            },
            "planners": [
                {**e.to_dict(), **(record or {})}
                for e, record in itertools.zip_longest(self.evaluations, self.planner_records)
            ],
        }


def compare_planners(
    grid: Grid,
    target: Target,
    *,
    planners: Sequence[str] = PLANNERS,
    paths: Sequence[tuple[str, NDArray[np.int64]]] = (),
    sensor_range: float | None = None,
    robot: RobotSpec = PAPER_ROBOT,
    turn: TurnKind = "pivot",
    trials: int = 0,
    rng: Rng = None,
    progress: bool = False,
    start: Start | None = None,
    budget: float | None = None,
    beam: int | None = None,
) -> SurveyComparison:
    """Plan with each named planner, add the given ``(name, cells)`` paths, evaluate them all.

    ``start`` goes to :func:`~robosurvey.coverage.planners.plan`, and ``budget`` and ``beam``
    to the planners with an improvement step (refused when none of ``planners`` has one,
    :func:`~robosurvey.coverage.planners.check_improvement`). The Monte Carlo runs share one
    generator, seeded once from ``rng``, so a seed gives the same numbers on every run.
    The whole comparison's size is refused before the first plan when it is too big
    (:func:`~robosurvey.budgets.check_survey`, the estimate of ``robosurvey survey``).
    """
    check_improvement(planners, budget=budget, beam=beam)
    expect(grid, Grid, "grid")
    expect(target, Target, "target").check_fits(grid)
    r = sensor_range_of(grid, sensor_range)
    if trials:
        check_trials(trials)
    check_survey(grid, target, sensor_range=r, trials=trials, paths=len(planners) + len(paths))
    generator = np.random.default_rng(rng)
    items = [
        (
            name,
            plan(
                name,
                grid,
                target,
                sensor_range=r,
                start=start,
                **improvement(name, budget=budget, beam=beam),
            ),
        )
        for name in planners
    ]
    items += list(paths)
    evaluations = tuple(
        evaluate_path(
            cells,
            grid,
            target,
            name=name,
            sensor_range=r,
            robot=robot,
            turn=turn,
            trials=trials,
            rng=generator,
            progress=progress,
        )
        for name, cells in items
    )
    return SurveyComparison(
        grid=grid,
        target=target,
        sensor_range=r,
        robot=robot,
        limit_s=koopman_expected_time(grid, target, r, robot.straight_speed),
        evaluations=evaluations,
        planner_records=tuple(
            planner_record(name, start=start, **improvement(name, budget=budget, beam=beam))
            for name in planners
        ),
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class SweepResult:
    """The probabilistic planner against the better of lawn mower and flood fill on many grids.

    ``margins`` maps ``(rows, cols)`` to ``(best baseline - probabilistic) / best baseline`` of
    the exact expected detection step; ``not_better`` counts grids where it is not positive
    (for a point object, where the planners tie, grids where it is negative).
    """

    target: Target
    margins: dict[tuple[int, int], float]

    @classmethod
    def from_expected_steps(
        cls, target: Target, expected: Mapping[tuple[int, int], Mapping[str, float]]
    ) -> SweepResult:
        """The margins from each grid's exact expected detection step per planner
        (``expected[(rows, cols)]["lawnmower"]``, ``...["floodfill"]``,
        ``...["probabilistic"]``), however they were computed (here, or by a campaign)."""
        margins = {}
        for grid, e in expected.items():
            base = min(e["lawnmower"], e["floodfill"])
            margins[grid] = (base - e["probabilistic"]) / base
        return cls(target=target, margins=margins)

    @property
    def not_better(self) -> int:
        """Grids where the probabilistic planner does not win (point object: loses)."""
        if self.target.is_point:
            return sum(m < -1e-12 for m in self.margins.values())
        return sum(m <= 1e-12 for m in self.margins.values())

    @property
    def worse(self) -> int:
        """Grids where the probabilistic planner is worse than the better baseline."""
        return sum(m < -1e-12 for m in self.margins.values())

    @property
    def smallest(self) -> tuple[float, tuple[int, int]]:
        """The smallest margin and the grid where it occurs."""
        grid = min(self.margins, key=lambda k: self.margins[k])
        return self.margins[grid], grid

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        margin, (rows, cols) = self.smallest
        return {
            "object_m": [self.target.dx, self.target.dy],
            "grids": len(self.margins),
            "not_better": self.not_better,
            "worse": self.worse,
            "smallest_margin": margin,
            "smallest_at": [rows, cols],
        }


def sweep_grids(target: Target, sides: range, *, cell_size: float = 1.0) -> SweepResult:
    """Every grid ``rows x cols`` with ``rows <= cols`` taken from ``sides`` (planners plan a
    transposed grid as the transpose, so the rest is the same). ``target`` is in metres."""
    expected: dict[tuple[int, int], dict[str, float]] = {}
    for rows in sides:
        for cols in sides:
            if cols < rows:
                continue
            grid = Grid(rows=rows, cols=cols, cell_size=cell_size)
            e = expected.setdefault((rows, cols), {})
            for name in PLANNERS:
                cells = plan(name, grid, target)
                p = detection_probabilities(cells, grid, target)
                e[name] = expected_value(p, np.arange(len(p), dtype=np.float64))
    return SweepResult.from_expected_steps(target, expected)
