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

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Final, Literal

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.planners.registry import PlanRequest, register
from robosurvey.coverage.planners.starts import best_of_starts, corner_flip, strip_frame
from robosurvey.coverage.planners.walks import Run, Walk, overlapping_runs, roots, run_array
from robosurvey.errors import InputError

__all__ = ["Pieces", "boustrophedon", "decompose", "lawnmower", "sweep_runs"]

Cell = tuple[int, int]


def boustrophedon(rows: int, cols: int) -> NDArray[np.int64]:
    """Rows swept alternately east and west from ``(0, 0)`` on an open ``rows x cols`` grid."""
    r = np.repeat(np.arange(rows, dtype=np.int64), cols)
    c = np.tile(np.arange(cols, dtype=np.int64), rows)
    odd = (r % 2) == 1
    c[odd] = cols - 1 - c[odd]
    return np.stack([r, c], axis=1)


@dataclass(frozen=True, slots=True, kw_only=True)
class Pieces:
    """Boustrophedon cells (the pieces of a free mask) as arrays: cell ``k`` is the runs
    ``runs[bounds[k]:bounds[k + 1]]``, one per row, top to bottom. Indexing gives a cell as a
    list of :data:`~robosurvey.coverage.planners.walks.Run` tuples.

    Attributes
    ----------
    runs
        ``(n, 3)`` int32 runs ``(row, first column, last column)``, cell after cell (12
        bytes a run: a list of tuples takes about 150, too much on a mask cut into many
        pieces).
    bounds
        ``(m + 1,)`` int64, where each of the m cells begins in ``runs`` (and its end).
    """

    runs: NDArray[np.int32]
    bounds: NDArray[np.int64]

    def __len__(self) -> int:
        return len(self.bounds) - 1

    def __getitem__(self, k: int) -> list[Run]:
        lo, hi = int(self.bounds[k]), int(self.bounds[k + 1])
        return [(row, a, b) for row, a, b in self.runs[lo:hi].tolist()]

    def __iter__(self) -> Iterator[list[Run]]:
        return (self[k] for k in range(len(self)))

    def ends(self) -> NDArray[np.int32]:
        """Each cell's top and bottom run, ``(row, first col, last col)`` twice: ``(m, 6)``
        int32."""
        pair = np.stack([self.bounds[:-1], self.bounds[1:] - 1], axis=1)
        ends: NDArray[np.int32] = self.runs[pair].reshape(-1, 6).astype(np.int32)
        return ends

    def select(self, keep: NDArray[np.bool_]) -> Pieces:
        """The cells where ``keep`` ``(m,)`` is True, in their order."""
        sizes = np.diff(self.bounds)[keep]
        bounds = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        return Pieces(runs=self.runs[np.repeat(keep, np.diff(self.bounds))], bounds=bounds)

    def in_rows(self, phase: int, spacing: int) -> Pieces:
        """The cells with row ``i`` moved to row ``phase + spacing * i``."""
        runs = self.runs.copy()
        runs[:, 0] = phase + spacing * runs[:, 0]
        return Pieces(runs=runs, bounds=self.bounds)

    def __add__(self, other: Pieces) -> Pieces:
        """The cells of ``self``, then those of ``other``."""
        return Pieces(
            runs=np.concatenate([self.runs, other.runs]),
            bounds=np.concatenate([self.bounds, other.bounds[1:] + self.bounds[-1]]),
        )


def decompose(mask: NDArray[np.bool_]) -> Pieces:
    """The boustrophedon cells of ``mask`` ``(rows, cols)``; cells in the order their first
    row appears.

    A run continues the cell of the run above it when it overlaps exactly one run of the row
    above and that run overlaps only it (:func:`overlapping_runs`); the chains of continued
    runs are followed by pointer jumping (:func:`roots`), so the cost is a few numpy passes
    over the runs, not a Python loop over pairs of runs in a row."""
    runs = run_array(mask)
    if not len(runs):
        return Pieces(runs=runs, bounds=np.zeros(1, dtype=np.int64))
    above, n_above = overlapping_runs(runs, mask.shape[1], -1)
    _, n_below = overlapping_runs(runs, mask.shape[1], 1)
    joins = n_above == 1
    joins[joins] = n_below[above[joins]] == 1
    root = roots(np.where(joins, above, np.arange(len(runs))))
    cell_of = (np.cumsum(~joins) - 1)[root]
    order = np.argsort(cell_of, kind="stable")
    bounds = np.concatenate([[0], np.cumsum(np.bincount(cell_of))]).astype(np.int64)
    return Pieces(runs=runs[order], bounds=bounds)


def sweep_runs(walk: Walk, cells: Pieces) -> None:
    """Sweep boustrophedon cells (lists of runs in consecutive rows), nearest cell first: each
    cell entered at the corner nearest the robot (by Manhattan distance) and swept row by row
    from there, each run from its end nearer the robot; transfers are shortest paths.

    The nearest cell is the one with a corner (an end of its top or bottom run) nearest the
    robot, ties to the first cell. The corners of the cells left are kept on a map of the
    grid (:class:`_Corners`), whose diamonds 0, 1, ... :data:`LOOK` moves around the robot are
    read first: on a mask cut into many pieces the next cell is that near. Past them the
    nearest is searched among the cells with an end row within w rows of the robot (every
    other cell is more than w away), w doubled until the nearest found is within w. So the
    search costs about the cells near the robot, not all of them (a Python loop over every
    cell left made a field of many ponds quadratic, and a numpy pass over a band of rows per
    cell made a checker mask of 300 x 300 take 14 s)."""
    if not len(cells):
        return
    ends = cells.ends()
    by_top, by_bottom = np.argsort(ends[:, 0]), np.argsort(ends[:, 3])
    tops, bottoms = ends[by_top, 0], ends[by_bottom, 3]
    done = np.zeros(len(cells), dtype=bool)
    corners = _Corners(walk.free.shape, ends)
    seen = walk.seen_at
    for _ in range(len(cells)):
        r0, c0 = walk.position
        k = corners.nearest(r0, c0)
        if k is None:
            k = _nearest_by_rows(ends, done, (by_top, tops), (by_bottom, bottoms), r0, c0)
        top, a0, b0, bottom, a1, b1 = ends[k].tolist()
        d_top = abs(top - r0) + min(abs(a0 - c0), abs(b0 - c0))
        d_bottom = abs(bottom - r0) + min(abs(a1 - c0), abs(b1 - c0))
        done[k] = True
        corners.remove(k, (top, a0, b0, bottom, a1, b1))
        runs = cells.runs[cells.bounds[k] : cells.bounds[k + 1]].tolist()
        for run in reversed(runs) if d_bottom < d_top else runs:
            row, a, b = run
            if seen[walk.index((row, a))] if a == b else walk.visited[row, a : b + 1].all():
                continue
            other = walk.go_to_run((row, a, b))
            walk.sweep(row, walk.position[1], other)


LOOK: Final = 4
"""The diamonds around the robot (up to this many moves) searched for the nearest cell's
corner cell by cell."""


class _Corners:
    """The corners of the cells left to sweep (the ends of their top and bottom runs), on a
    map of the grid padded by :data:`LOOK`: the cell each corner belongs to, -1 elsewhere.

    Two cells never share a corner when they are disjoint (the cells of one decomposition); a
    list of cells that do is looked up by :func:`_nearest_by_rows` alone."""

    def __init__(self, shape: tuple[int, ...], ends: NDArray[np.int32]) -> None:
        rows, cols = shape
        self.width = cols + 2 * LOOK
        grid = np.full((rows + 2 * LOOK) * self.width, -1, dtype=np.int32)
        places = self._places(ends)
        owners = np.repeat(np.arange(len(ends), dtype=np.int32), 4).reshape(-1, 4)
        grid[places] = owners
        self.usable = bool(np.array_equal(grid[places], owners))
        self.grid = grid.data
        self.diamonds = [
            sorted(
                {
                    dr * self.width + sign * (d - abs(dr))
                    for dr in range(-d, d + 1)
                    for sign in (1, -1)
                }
            )
            for d in range(LOOK + 1)
        ]

    def _places(self, ends: NDArray[np.int32]) -> NDArray[np.int32]:
        """Where the corners of cells ``ends`` ``(n, 6)`` lie on the map: ``(n, 4)``."""
        rows = ends[:, [0, 0, 3, 3]] + LOOK
        places: NDArray[np.int32] = rows * self.width + ends[:, [1, 2, 4, 5]] + LOOK
        return places

    def nearest(self, r0: int, c0: int) -> int | None:
        """The first of the cells with a corner nearest ``(r0, c0)``, when that corner is at
        most :data:`LOOK` moves away; else ``None``."""
        if not self.usable:
            return None
        at = (r0 + LOOK) * self.width + c0 + LOOK
        grid = self.grid
        for diamond in self.diamonds:
            best = -1
            for offset in diamond:
                k = grid[at + offset]
                if k >= 0 and (best < 0 or k < best):
                    best = k
            if best >= 0:
                return int(best)
        return None

    def remove(self, k: int, ends: tuple[int, ...]) -> None:
        """Take cell ``k``, with top and bottom runs ``ends`` (as a row of the ``ends`` the
        map was made from), off the map."""
        if self.usable:
            top, a0, b0, bottom, a1, b1 = ends
            for row, col in ((top, a0), (top, b0), (bottom, a1), (bottom, b1)):
                self.grid[(row + LOOK) * self.width + col + LOOK] = -1


def _nearest_by_rows(
    ends: NDArray[np.int32],
    done: NDArray[np.bool_],
    top_order: tuple[NDArray[np.int64], NDArray[np.int64]],
    bottom_order: tuple[NDArray[np.int64], NDArray[np.int64]],
    r0: int,
    c0: int,
) -> int:
    """The first of the cells not ``done`` with a corner nearest ``(r0, c0)``, searched among
    the cells with an end row within w rows (w = 1, 2, 4, ... until the nearest found is
    within w). ``top_order`` and ``bottom_order``: the cells sorted by top (bottom) row and
    those rows."""
    (by_top, tops), (by_bottom, bottoms) = top_order, bottom_order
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
    return int(near[tied[np.argmin(near[tied])]])  # the first cell among equals


def _lawnmower_from(free: NDArray[np.bool_], start: Cell) -> NDArray[np.int64]:
    """The lawn mower from ``start`` on a free mask in the strip frame (strips are rows)."""
    rows, cols = free.shape
    flip = corner_flip(start, rows, cols)
    if free.all() and flip is not None:
        return flip(boustrophedon(rows, cols))
    walk = Walk(free, start)
    cells = decompose(free)
    # begin with the decomposition cell holding the start, from its nearest corner (the
    # sweep of that cell then goes from there: top down from a top corner, else bottom up)
    home = _holding(cells, start)
    top, bottom = cells[home][0], cells[home][-1]
    corners = [(top[0], top[1]), (top[0], top[2]), (bottom[0], bottom[1]), (bottom[0], bottom[2])]
    nearest = min(corners, key=lambda c: abs(c[0] - start[0]) + abs(c[1] - start[1]))
    walk.transfer_to(nearest)
    first = np.arange(len(cells)) == home
    rest = cells.select(~first)
    sweep_runs(walk, cells.select(first))
    # only the rest is kept while it is swept (the decomposition twice over is the peak of
    # memory on a mask cut into many pieces, with the path)
    del cells, first
    sweep_runs(walk, rest)
    del rest
    return walk.cells()


def _holding(cells: Pieces, cell: Cell) -> int:
    """The decomposition cell of ``cells`` that holds the grid cell ``cell``."""
    runs = cells.runs
    holds = (runs[:, 0] == cell[0]) & (runs[:, 1] <= cell[1]) & (runs[:, 2] >= cell[1])
    return int(np.searchsorted(cells.bounds, np.flatnonzero(holds)[0], side="right")) - 1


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
