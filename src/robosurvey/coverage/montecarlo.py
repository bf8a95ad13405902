"""Monte Carlo check of the detection model: random objects tested against the path.

An implementation independent of :mod:`robosurvey.coverage.exact`: it draws objects from the
grid's object model (:func:`~robosurvey.coverage.objects.random_objects`: the cell from the
prior, the centre uniform inside it, the orientation uniform in ``[0, pi)``) and tests each
against the node squares and edge rectangles of the path by the separating-axis theorem, with
no polygon clipping and no patterns. The first step at which any footprint touching the object was
reached is its detection step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robosurvey.budgets import check_montecarlo
from robosurvey.coverage.footprint import NEVER, first_steps
from robosurvey.coverage.grid import Grid, Target, check_cells, sensor_range_of
from robosurvey.coverage.objects import objects_meet_boxes, random_objects
from robosurvey.errors import InputError, expect
from robosurvey.progress import progress_bar

__all__ = [
    "MonteCarloResult",
    "check_trials",
    "empirical_cdf",
    "montecarlo_tests",
    "simulate_detections",
]

Rng = np.random.Generator | int | None
_CHUNK = 1 << 16  # objects tested at once, at most
_CHUNK_TESTS = 1 << 20  # object-box tests held at once (about 100 bytes each)


def _reach(grid: Grid, target: Target, sensor_range: float) -> int:
    """Cells from an object's cell to the farthest footprint that can touch it, capped at the
    grid's size (footprints farther out lie outside the area and never touch an object)."""
    reach = math.floor(0.5 + (sensor_range + target.circumradius) / grid.cell_size)
    return min(reach, max(grid.rows, grid.cols))


def check_trials(trials: object) -> int:
    """``trials`` as an int if it is a positive whole number of objects, else
    :class:`~robosurvey.errors.InputError` naming it."""
    if isinstance(trials, bool) or not isinstance(trials, int | np.integer) or trials < 1:
        raise InputError(f"trials must be a positive integer, got {trials!r}")
    return int(trials)


def montecarlo_tests(
    grid: Grid, target: Target, *, trials: int, sensor_range: float | None = None
) -> float:
    """Object-footprint tests :func:`simulate_detections` makes for ``trials`` objects (its
    time is about proportional; memory stays bounded, objects are tested in chunks)."""
    r = sensor_range_of(grid, sensor_range)
    reach = _reach(grid, target, r)
    boxes = (2 * reach + 1) ** 2
    if 2 * r < grid.cell_size:
        boxes += 2 * (2 * reach + 2) ** 2
    return float(trials) * boxes


@dataclass(frozen=True, slots=True, kw_only=True)
class MonteCarloResult:
    """Detection steps of random objects.

    Attributes
    ----------
    steps
        ``(N,)`` detection step of each object, -1 for an object the path never detects.
    """

    steps: NDArray[np.int64]

    @property
    def trials(self) -> int:
        """Number of objects drawn."""
        return len(self.steps)

    @property
    def detected_fraction(self) -> float:
        """Fraction of the objects the path detects at all."""
        return float(np.mean(self.steps >= 0))

    def expected(self, times: NDArray[np.float64] | None = None) -> tuple[float, float, float]:
        """Mean detection time of the detected objects and its 95 % confidence interval.

        ``times`` ``(K,)`` maps steps to seconds; without it the result is in steps. The
        interval is the normal one, mean +- 1.96 standard errors.
        """
        detected = self.steps[self.steps >= 0]
        if detected.size == 0:
            return (math.nan, math.nan, math.nan)
        values = detected.astype(np.float64) if times is None else times[detected]
        mean = float(values.mean())
        half = (
            1.96 * float(values.std(ddof=1)) / math.sqrt(values.size)
            if values.size > 1
            else math.inf
        )
        return (mean, mean - half, mean + half)


def empirical_cdf(result: MonteCarloResult, n_steps: int) -> NDArray[np.float64]:
    """``(n_steps,)`` fraction of the objects detected at or before each step."""
    detected = result.steps[result.steps >= 0]
    counts = np.bincount(detected, minlength=n_steps)[:n_steps]
    return np.cumsum(counts) / result.trials


def simulate_detections(
    cells: NDArray[np.int64],
    grid: Grid,
    target: Target,
    *,
    trials: int,
    sensor_range: float | None = None,
    rng: Rng = None,
    progress: bool = False,
) -> MonteCarloResult:
    """Draw ``trials`` random objects and find the step at which the path detects each.

    Parameters
    ----------
    cells
        ``(K, 2)`` path of ``(row, col)`` cells.
    grid, target
        The area and the object model.
    trials
        Number of objects, at least 1.
    sensor_range
        R [m]; ``None`` for S / 2.
    rng
        A numpy Generator or a seed; ``None`` draws fresh entropy.
    progress
        Show a progress bar on stderr.

    Raises
    ------
    InputError
        ``trials`` is not a positive integer, the path or the target is not valid.
    ResourceError
        The objects' detection steps would not fit in the memory available, or the tests
        would take longer than :data:`~robosurvey.resources.TIME_LIMIT`
        (:func:`~robosurvey.budgets.check_montecarlo`); raised before anything is drawn.
    """
    check_trials(trials)
    cells = check_cells(cells, grid)
    expect(target, Target, "target")
    check_montecarlo(grid, target, trials=trials, sensor_range=sensor_range)
    generator = np.random.default_rng(rng)
    s = grid.cell_size
    r = sensor_range_of(grid, sensor_range)
    reached = first_steps(cells, grid)
    reach = _reach(grid, target, r)
    pad = reach + 2
    nodes = np.pad(reached.nodes, pad, constant_values=NEVER)
    span = range(-reach, reach + 1)
    offsets = np.array([(i, j) for i in span for j in span])
    boxes = [("node", offsets, (r, r))]
    if 2 * r < s:  # narrower footprints leave strips between node squares
        hedges = np.pad(reached.hedges, ((pad, pad), (pad, pad + 1)), constant_values=NEVER)
        vedges = np.pad(reached.vedges, ((pad, pad + 1), (pad, pad)), constant_values=NEVER)
        # an edge reaches one cell further towards its higher-index end
        span = range(-reach - 1, reach + 1)
        edge_offsets = np.array([(i, j) for i in span for j in span])
        boxes += [("h", edge_offsets, (s / 2 + r, r)), ("v", edge_offsets, (r, s / 2 + r))]
    out = np.empty(trials, dtype=np.int64)
    chunk = max(1, min(_CHUNK, _CHUNK_TESTS // max(len(o) for _, o, _ in boxes)))
    with progress_bar(progress, total=trials, unit="obj", unit_scale=True) as bar:
        for start in range(0, trials, chunk):
            n = min(chunk, trials - start)
            objects = random_objects(grid, n, generator)
            centre, angle = objects[:, :2], objects[:, 2]
            row = np.floor(centre[:, 1] / s).astype(np.int64)[:, None]
            col = np.floor(centre[:, 0] / s).astype(np.int64)[:, None]
            best = np.full(n, NEVER, dtype=np.int64)
            for kind, off, box_half in boxes:
                rr, cc = row + off[:, 0], col + off[:, 1]
                if kind == "node":
                    first = nodes[rr + pad, cc + pad]
                    box_centre = np.stack([(cc + 0.5) * s, (rr + 0.5) * s], axis=-1)
                elif kind == "h":
                    first = hedges[rr + pad, cc + pad]
                    box_centre = np.stack([(cc + 1.0) * s, (rr + 0.5) * s], axis=-1)
                else:
                    first = vedges[rr + pad, cc + pad]
                    box_centre = np.stack([(cc + 0.5) * s, (rr + 1.0) * s], axis=-1)
                hit = objects_meet_boxes(centre[:, None, :] - box_centre, angle, target, box_half)
                best = np.minimum(best, np.where(hit, first, NEVER).min(axis=1))
            out[start : start + n] = np.where(best == NEVER, -1, best)
            bar.update(n)
    return MonteCarloResult(steps=out)
