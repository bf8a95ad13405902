"""The lawn mower: boustrophedon sweeps over a cell decomposition of the free space.

On an open rectangle the path is the paper's figure 1: straight sweeps along the longer side
joined by U-turns. On any free mask the free space is cut into *boustrophedon cells* (Choset
and Pignon 1997; Choset 2000): consecutive rows' free runs stay in one cell while each run
overlaps exactly one run of the row before and that run only this one; a split or a merge of
runs (an obstacle's top or bottom) starts new cells. Each cell is swept row by row, each run
from its end nearer the robot; the cells are taken nearest first and joined by shortest
transfers through free space.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.planners.registry import PlanRequest, register
from robosurvey.coverage.planners.starts import best_of_starts, corner_flip, strip_frame
from robosurvey.coverage.planners.walks import Run, Walk, row_runs
from robosurvey.errors import InputError

__all__ = ["boustrophedon", "decompose", "lawnmower", "sweep_runs"]

Cell = tuple[int, int]


def boustrophedon(rows: int, cols: int) -> NDArray[np.int64]:
    """Rows swept alternately east and west from ``(0, 0)`` on an open ``rows x cols`` grid."""
    r = np.repeat(np.arange(rows, dtype=np.int64), cols)
    c = np.tile(np.arange(cols, dtype=np.int64), rows)
    odd = (r % 2) == 1
    c[odd] = cols - 1 - c[odd]
    return np.stack([r, c], axis=1)


def decompose(mask: NDArray[np.bool_]) -> list[list[Run]]:
    """The boustrophedon cells of ``mask`` ``(rows, cols)`` as lists of runs, one per row,
    top to bottom; cells in the order their first row appears."""
    runs = row_runs(mask)
    by_row: dict[int, list[int]] = {}
    for i, (row, _, _) in enumerate(runs):
        by_row.setdefault(row, []).append(i)

    def overlapping(i: int, row: int) -> list[int]:
        _, a, b = runs[i]
        return [j for j in by_row.get(row, []) if runs[j][1] <= b and a <= runs[j][2]]

    cell_of: dict[int, int] = {}
    cells: list[list[Run]] = []
    for i, (row, _, _) in enumerate(runs):
        above = overlapping(i, row - 1)
        if len(above) == 1 and len(overlapping(above[0], row)) == 1:
            cell_of[i] = cell_of[above[0]]
            cells[cell_of[i]].append(runs[i])
        else:
            cell_of[i] = len(cells)
            cells.append([runs[i]])
    return cells


def sweep_runs(walk: Walk, cells: list[list[Run]]) -> None:
    """Sweep boustrophedon cells (lists of runs in consecutive rows), nearest cell first: each
    cell entered at the corner nearest the robot (by Manhattan distance) and swept row by row
    from there, each run from its end nearer the robot; transfers are shortest paths.

    The nearest cell is searched among the cells with an end row within w rows of the robot
    (every other cell is more than w away), w doubled until the nearest found is within w;
    ties go to the first cell. So the search costs about the cells near the robot, not all
    of them (a Python loop over every cell left made a field of many ponds quadratic)."""
    if not cells:
        return
    # each cell's top and bottom run, (row, first col, last col) twice: (n, 6)
    ends = np.array([cell[0] + cell[-1] for cell in cells], dtype=np.int64)
    by_top, by_bottom = np.argsort(ends[:, 0]), np.argsort(ends[:, 3])
    tops, bottoms = ends[by_top, 0], ends[by_bottom, 3]
    done = np.zeros(len(cells), dtype=bool)
    for _ in range(len(cells)):
        r0, c0 = walk.position
        w = 1
        while True:
            window = [r0 - w, r0 + w + 1]
            near = np.concatenate(  # a cell may come twice: harmless
                [
                    by_top[slice(*np.searchsorted(tops, window))],
                    by_bottom[slice(*np.searchsorted(bottoms, window))],
                ]
            )
            near = near[~done[near]]
            rows, firsts, lasts = (ends[near][:, j::3].T for j in range(3))  # (2, m) each
            d = np.abs(rows - r0) + np.minimum(np.abs(firsts - c0), np.abs(lasts - c0))
            if len(near) and d.min() <= w:
                break
            w *= 2
        nearest = d.min(axis=0)
        tied = np.flatnonzero(nearest == nearest.min())
        i = int(tied[np.argmin(near[tied])])  # the first cell among equals
        k, upward = int(near[i]), bool(d[1, i] < d[0, i])
        done[k] = True
        for run in reversed(cells[k]) if upward else cells[k]:
            row, a, b = run
            if walk.visited[row, a : b + 1].all():
                continue
            other = walk.go_to_run(run)
            walk.sweep(row, walk.position[1], other)


def _lawnmower_from(free: NDArray[np.bool_], start: Cell) -> NDArray[np.int64]:
    """The lawn mower from ``start`` on a free mask in the strip frame (strips are rows)."""
    rows, cols = free.shape
    flip = corner_flip(start, rows, cols)
    if free.all() and flip is not None:
        return flip(boustrophedon(rows, cols))
    walk = Walk(free, start)
    cells = decompose(free)
    # begin with the decomposition cell holding the start, from its nearest corner
    home = next(k for k, runs in enumerate(cells) for run in runs if _in_run(start, run))
    first = cells.pop(home)
    top, bottom = first[0], first[-1]
    corners = [(top[0], top[1]), (top[0], top[2]), (bottom[0], bottom[1]), (bottom[0], bottom[2])]
    nearest = min(corners, key=lambda c: abs(c[0] - start[0]) + abs(c[1] - start[1]))
    if nearest[0] == bottom[0] and bottom[0] != top[0]:
        first = first[::-1]
    walk.transfer_to(nearest)
    sweep_runs(walk, [first])
    sweep_runs(walk, cells)
    return walk.cells()


def _in_run(cell: Cell, run: Run) -> bool:
    return cell[0] == run[0] and run[1] <= cell[1] <= run[2]


@register("lawnmower")
def lawnmower(request: PlanRequest) -> NDArray[np.int64]:
    """Boustrophedon sweeps along the longer side over the free space's cell decomposition.

    The robot first goes to the nearest corner of the decomposition cell it starts in (no
    move when it starts in a corner). ``start="auto"`` tries the corners of the free space
    and keeps the path with the lowest expected detection time.

    Examples
    --------
    >>> from robosurvey.coverage.grid import Grid
    >>> from robosurvey.coverage.planners import plan
    >>> plan("lawnmower", Grid(rows=3, cols=2)).tolist()
    [[0, 0], [1, 0], [2, 0], [2, 1], [1, 1], [0, 1]]
    """
    return sweeps(request, along="long")


def sweeps(request: PlanRequest, *, along: Literal["long", "short"]) -> NDArray[np.int64]:
    """The lawn mower with its sweeps along the ``long`` or the ``short`` side of the grid."""
    if along not in ("long", "short"):
        raise InputError(f"along must be 'long' or 'short', got {along!r}")
    grid = request.grid
    rows_first = (grid.cols >= grid.rows) == (along == "long")
    frame = strip_frame(grid, rows_first)
    return best_of_starts(
        request, lambda start: frame.back(_lawnmower_from(frame.free, frame.to(start)))
    )
