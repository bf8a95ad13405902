"""Coverage planners: lawn mower, flood fill and the paper's probabilistic surveying algorithm.

Every planner takes the grid, the object model and the sensor range and returns the path as an
``(K, 2)`` int64 array of ``(row, col)`` cells, starting at ``(0, 0)`` and moving between
4-neighbours. They are registered by name in :data:`PLANNERS`, the one list the API, the
command line, the report and the tests use.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Final, Literal, get_args

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, Target
from robosurvey.errors import InputError, UnknownNameError

__all__ = [
    "PLANNERS",
    "PlannerName",
    "floodfill",
    "lawnmower",
    "plan",
    "probabilistic",
]

PlannerName = Literal["lawnmower", "floodfill", "probabilistic"]
Planner = Callable[[Grid, Target, float | None], NDArray[np.int64]]


def _check_open(grid: Grid) -> None:
    if not grid.is_open:
        raise InputError(
            f"the planners cover open rectangles only; this grid has "
            f"{grid.rows * grid.cols - grid.n_free} blocked cell(s)"
        )


def _boustrophedon(rows: int, cols: int) -> NDArray[np.int64]:
    """Rows swept alternately east and west, the whole path at once."""
    r = np.repeat(np.arange(rows, dtype=np.int64), cols)
    c = np.tile(np.arange(cols, dtype=np.int64), rows)
    odd = (r % 2) == 1
    c[odd] = cols - 1 - c[odd]
    return np.stack([r, c], axis=1)


def lawnmower(grid: Grid, *, along: Literal["long", "short"] = "long") -> NDArray[np.int64]:
    """Boustrophedon path: straight sweeps joined by U-turns (the paper's figure 1).

    Parameters
    ----------
    grid
        An open grid.
    along
        Sweep along the longer side (fewest turns, the default) or the shorter one. On a
        square grid the sweeps run along rows.

    Examples
    --------
    >>> lawnmower(Grid(rows=2, cols=3)).tolist()
    [[0, 0], [0, 1], [0, 2], [1, 2], [1, 1], [1, 0]]
    """
    _check_open(grid)
    if along not in ("long", "short"):
        raise InputError(f"along must be 'long' or 'short', got {along!r}")
    rows_first = (grid.cols >= grid.rows) == (along == "long")
    if rows_first:
        return _boustrophedon(grid.rows, grid.cols)
    return _boustrophedon(grid.cols, grid.rows)[:, ::-1].copy()


def floodfill(grid: Grid) -> NDArray[np.int64]:
    """Inward spiral: the paper's flood fill (figure 2, lost), read as a path.

    The paper's flood fill "sweeps the two opposite ends of the area alternately while
    shrinking to the center gradually" and, like the other planners, takes rows x cols - 1
    steps. The one path that does both is the inward spiral: along one end of the area, down
    the side, back along the opposite end, up the other side, one ring further in each lap,
    until the centre. It starts along the longer side.

    Examples
    --------
    >>> floodfill(Grid(rows=3, cols=3)).tolist()
    [[0, 0], [0, 1], [0, 2], [1, 2], [2, 2], [2, 1], [2, 0], [1, 0], [1, 1]]
    """
    _check_open(grid)
    transpose = grid.rows > grid.cols
    rows, cols = (grid.cols, grid.rows) if transpose else (grid.rows, grid.cols)
    pieces = []
    for k in range((min(rows, cols) + 1) // 2):
        top, bottom, left, right = k, rows - 1 - k, k, cols - 1 - k
        pieces.append(np.stack([np.full(right - left + 1, top), np.arange(left, right + 1)], 1))
        if bottom > top:
            pieces.append(
                np.stack([np.arange(top + 1, bottom + 1), np.full(bottom - top, right)], 1)
            )
            if right > left:
                pieces.append(
                    np.stack(
                        [np.full(right - left, bottom), np.arange(right - 1, left - 1, -1)], 1
                    )
                )
                if bottom - top > 1:
                    pieces.append(
                        np.stack(
                            [np.arange(bottom - 1, top, -1), np.full(bottom - top - 1, left)], 1
                        )
                    )
    path = np.concatenate(pieces).astype(np.int64)
    return path[:, ::-1].copy() if transpose else path


def probabilistic(
    grid: Grid, target: Target, sensor_range: float | None = None
) -> NDArray[np.int64]:
    """The paper's probabilistic surveying algorithm (section III.A), as this project designs it.

    Its figure is lost; its principle is not: a strip whose two neighbouring strips are still
    unexplored is worth 2R + 2dz of detection (the robot also sees the objects that protrude
    into it from both sides), one with one explored neighbour 2R and one between explored
    strips 2R - 2dz, so the strips worth most are traversed first, to maximise the cumulative
    probability of detection at every instant.

    The strips run along the longer side. Phase one sweeps every second strip, alternately
    east and west, each flanked by unexplored strips, joining consecutive ones through an end
    cell of the strip between them. Phase two comes back through the strips between, from the
    far side to the start, crossing the phase-one strip between two of them (two revisits per
    strip). Two such layouts exist (phase one on the odd strips, or on the even strips, which
    starts along the area's edge); the planner builds both and the lawn mower path (the strip
    order without interleaving) and returns the one with the lowest exact expected detection
    step (:func:`~robosurvey.coverage.exact.detection_probabilities`), the earliest first
    among equals. For a point object every path that enters each cell once has the same
    detection curve and revisits only cost time, so the lawn mower path is returned.

    Parameters
    ----------
    grid
        An open grid.
    target
        The object model the path is optimised for.
    sensor_range
        R [m]; ``None`` for S / 2.

    Examples
    --------
    >>> grid = Grid(rows=5, cols=6, cell_size=1.0)
    >>> path = probabilistic(grid, Target(dx=0.5, dy=0.25))
    >>> path[:8].tolist()
    [[0, 0], [0, 1], [0, 2], [0, 3], [0, 4], [0, 5], [1, 5], [2, 5]]
    >>> len(path) - grid.n_free   # revisits
    2
    """
    _check_open(grid)
    transpose = grid.rows > grid.cols
    strips, length = (grid.cols, grid.rows) if transpose else (grid.rows, grid.cols)
    candidates = [_boustrophedon(strips, length)]
    if not target.is_point:
        candidates += [_interleaved(strips, length, first) for first in (0, 1)]
    if transpose:
        candidates = [c[:, ::-1].copy() for c in candidates]
    if len(candidates) == 1:
        return candidates[0]
    scores = []
    for cells in candidates:
        p = detection_probabilities(cells, grid, target, sensor_range=sensor_range)
        scores.append(float(np.dot(np.arange(len(p)), p) / p.sum()))
    return candidates[int(np.argmin(scores))]


def _segment(row: int, start: int, stop: int) -> NDArray[np.int64]:
    """Cells ``(row, start) .. (row, stop)`` inclusive, in either direction."""
    step = 1 if stop >= start else -1
    cols = np.arange(start, stop + step, step, dtype=np.int64)
    return np.stack([np.full(len(cols), row, dtype=np.int64), cols], axis=1)


def _interleaved(strips: int, length: int, first: int = 1) -> NDArray[np.int64]:
    """Strips ``first, first + 2, ...`` out, then the others back, on ``strips x length``."""
    if strips < 2 or length < 2:
        return _boustrophedon(strips, length)
    last = length - 1
    pieces = [np.zeros((1, 2), dtype=np.int64)] if first == 1 else []
    taken = {0: 0} if first == 1 else {}  # strip -> column visited in phase one
    # phase one: every second strip, alternately east and west, joined through the strip between
    for n, strip in enumerate(range(first, strips, 2)):
        end = last if n % 2 == 0 else 0
        pieces.append(_segment(strip, last - end, end))
        if strip + 2 < strips:
            taken[strip + 1] = end
            pieces.append(np.array([[strip + 1, end]], dtype=np.int64))
    # phase two: the strips between, from the far side back to the start, each entered at the
    # end of its unvisited run nearest to the robot, through the visited strip next to it
    row, col = (int(v) for v in pieces[-1][-1])
    for strip in reversed(range(1 - first, strips, 2)):
        lo = 1 if taken.get(strip) == 0 else 0
        hi = last - 1 if taken.get(strip) == last else last
        entry, exit_ = (lo, hi) if abs(col - lo) <= abs(col - hi) else (hi, lo)
        beside = strip + 1 if row > strip else strip - 1
        if row != beside:
            pieces.append(np.array([[beside, col]], dtype=np.int64))
        if entry != col:
            pieces.append(_segment(beside, col + (1 if entry > col else -1), entry))
        pieces.append(_segment(strip, entry, exit_))
        row, col = strip, exit_
    return np.concatenate(pieces)


PLANNERS: Final[dict[str, Planner]] = {
    "lawnmower": lambda grid, target, sensor_range: lawnmower(grid),
    "floodfill": lambda grid, target, sensor_range: floodfill(grid),
    "probabilistic": probabilistic,
}
"""Planner functions by name, each called as ``planner(grid, target, sensor_range)``."""

PLANNER_NAMES: Final[tuple[str, ...]] = get_args(PlannerName)
assert tuple(PLANNERS) == PLANNER_NAMES


def plan(
    name: str, grid: Grid, target: Target | None = None, *, sensor_range: float | None = None
) -> NDArray[np.int64]:
    """Plan a path with the planner registered as ``name`` (see :data:`PLANNERS`).

    >>> plan("lawnmower", Grid(rows=1, cols=3)).tolist()
    [[0, 0], [0, 1], [0, 2]]
    """
    if name not in PLANNERS:
        raise UnknownNameError(f"unknown planner {name!r}; choose from {', '.join(PLANNERS)}")
    target = Target.in_cells(0.5, 0.25, cell_size=grid.cell_size) if target is None else target
    return PLANNERS[name](grid, target, sensor_range)
