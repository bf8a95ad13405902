"""Building walks on a free mask: straight runs, shortest transfers, rings, strips.

Every planner builds its path from the same few pieces, in the grid's *strip frame* (strips
run along rows; a planner that sweeps columns works on the transposed mask and transposes the
result back): maximal free runs of a row (:func:`row_runs`), the rings of the free space
(:func:`ring_depth`), and a :class:`Walk` that appends runs and joins them by shortest
transfers through free cells (breadth-first search, so a transfer never enters a blocked
cell and is as short as the free space allows).
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Iterable

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import InputError, PathError

__all__ = [
    "Run",
    "Walk",
    "cells_from_turns",
    "components",
    "ring_depth",
    "row_runs",
    "turn_points",
]

Cell = tuple[int, int]
Run = tuple[int, int, int]
"""A maximal free run of one row: ``(row, first column, last column)``, inclusive."""

_MOVES = ((0, 1), (1, 0), (0, -1), (-1, 0))


def row_runs(mask: NDArray[np.bool_]) -> list[Run]:
    """Maximal runs of True in each row of ``mask`` ``(rows, cols)``, row by row, left first."""
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    change = np.diff(padded, axis=1)
    starts_r, starts_c = np.nonzero(change == 1)
    _, ends_c = np.nonzero(change == -1)
    return list(zip(starts_r.tolist(), starts_c.tolist(), (ends_c - 1).tolist(), strict=True))


def components(free: NDArray[np.bool_]) -> list[list[Run]]:
    """The 4-connected components of ``free`` ``(rows, cols)``, each a list of row runs,
    largest first (union-find over the runs: runs of consecutive rows that share a column
    are connected)."""
    runs = row_runs(free)
    parent = list(range(len(runs)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    previous: list[int] = []  # runs of the row above, left to right
    current: list[int] = []
    row = -2
    for i, (r, a, b) in enumerate(runs):
        if r != row:
            previous = current if r == row + 1 else []
            current, row, j = [], r, 0
        current.append(i)
        while j < len(previous) and runs[previous[j]][2] < a:
            j += 1
        k = j
        while k < len(previous) and runs[previous[k]][1] <= b:
            parent[root(previous[k])] = root(i)
            k += 1
        if k > j:
            j = k - 1  # the last overlapping run may also overlap the next run of this row
    groups: dict[int, list[Run]] = {}
    for i, run in enumerate(runs):
        groups.setdefault(root(i), []).append(run)
    return sorted(groups.values(), key=lambda g: -sum(b - a + 1 for _, a, b in g))


def ring_depth(free: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Ring of every free cell: its chessboard distance to the nearest cell that is blocked or
    outside the grid, minus one (0 on the border of the free space; -1 on blocked cells).

    Peeling the free space ring by ring (ring 0, then the border of what remains, ...) gives
    these rings. Computed by the two-pass chamfer transform with unit weights on all eight
    neighbours, which is exact for the chessboard distance (Rosenfeld and Pfaltz 1966); each
    row's left-to-right recurrence is a running minimum.
    """
    rows, cols = free.shape
    if free.all():  # an open rectangle: the distance to the nearest side
        across = np.arange(rows)[:, None]
        along = np.arange(cols)[None, :]
        side: NDArray[np.int64] = np.minimum(
            np.minimum(across, rows - 1 - across), np.minimum(along, cols - 1 - along)
        ).astype(np.int64)
        return side
    big = rows + cols + 2
    d = np.where(np.pad(free, 1, constant_values=False), big, 0).astype(np.int64)
    index = np.arange(cols + 2)

    def sweep_row(row: NDArray[np.int64], previous: NDArray[np.int64]) -> None:
        from_above = np.minimum(previous, np.minimum(np.roll(previous, 1), np.roll(previous, -1)))
        from_above[0] = from_above[-1] = big
        np.minimum(row, from_above + 1, out=row)
        np.minimum(row, np.minimum.accumulate(row - index) + index, out=row)
        np.minimum(row, (np.minimum.accumulate((row + index)[::-1]) - index[::-1])[::-1], out=row)

    for i in range(1, rows + 1):
        sweep_row(d[i], d[i - 1])
    for i in range(rows, 0, -1):
        sweep_row(d[i], d[i + 1])
    out = d[1:-1, 1:-1] - 1
    out[~free] = -1
    return out


def turn_points(cells: NDArray[np.int64]) -> NDArray[np.int64]:
    """``(M + 1, 2)`` turn points of a 4-neighbour path ``(K, 2)``: its first cell, each cell
    after which the move changes direction, and its last cell."""
    if len(cells) <= 2:
        return cells.copy()
    moves = np.diff(cells, axis=0)
    turns = 1 + np.flatnonzero(np.any(moves[1:] != moves[:-1], axis=1))
    keep = np.concatenate([[0], turns, [len(cells) - 1]])
    points: NDArray[np.int64] = cells[keep]
    return points


def cells_from_turns(points: NDArray[np.int64]) -> NDArray[np.int64]:
    """The cell path ``(K, 2)`` through turn points ``(M + 1, 2)`` joined by straight runs.

    Raises
    ------
    PathError
        Two consecutive points are not on one row or one column.
    """
    points = np.asarray(points, dtype=np.int64)
    if len(points) == 1:
        return points.copy()
    legs = np.diff(points, axis=0)
    diagonal = np.flatnonzero((legs[:, 0] != 0) & (legs[:, 1] != 0))
    if diagonal.size:
        i = int(diagonal[0])
        raise PathError(
            f"turn points {i} and {i + 1} ({tuple(points[i])}, {tuple(points[i + 1])}) are not "
            "on one row or column"
        )
    lengths = np.abs(legs).sum(axis=1)
    steps = np.repeat(np.sign(legs), lengths, axis=0)
    return np.concatenate([points[:1], points[0] + np.cumsum(steps, axis=0)])


class Walk:
    """A walk under construction on a free mask: appended cells, visited cells, position.

    Parameters
    ----------
    free
        ``(rows, cols)`` cells the walk may enter.
    start
        The free cell the walk starts in (step 0).
    """

    def __init__(self, free: NDArray[np.bool_], start: Cell) -> None:
        self.free = free
        self.rows, self.cols = free.shape
        self.visited = np.zeros(free.shape, dtype=bool)
        self.pieces: list[NDArray[np.int64]] = []
        self.position = (int(start[0]), int(start[1]))
        self.heading: Cell | None = None
        self.remaining = int(free.sum())
        self._append(np.array([start], dtype=np.int64))

    def _append(self, cells: NDArray[np.int64]) -> None:
        """Append a piece: a sweep, a shortest path or one cell, so no cell repeats in it."""
        if len(cells) == 0:
            return
        self.pieces.append(cells)
        new = ~self.visited[cells[:, 0], cells[:, 1]]
        self.remaining -= int(np.count_nonzero(new))
        self.visited[cells[:, 0], cells[:, 1]] = True
        if len(self.pieces) > 1 or len(cells) > 1:
            last = cells[-1] - (cells[-2] if len(cells) > 1 else self.pieces[-2][-1])
            self.heading = (int(last[0]), int(last[1]))
        self.position = (int(cells[-1, 0]), int(cells[-1, 1]))

    def step(self, cell: Cell) -> None:
        """Move to a 4-neighbour of the position."""
        self._append(np.array([cell], dtype=np.int64))

    def sweep(self, row: int, first: int, last: int) -> None:
        """Walk row ``row`` from column ``first`` to ``last`` (inclusive), which must start
        at or next to the position; a start at the position itself is not repeated."""
        step = 1 if last >= first else -1
        cols = np.arange(first, last + step, step, dtype=np.int64)
        cells = np.stack([np.full(len(cols), row, dtype=np.int64), cols], axis=1)
        if (row, first) == self.position:
            cells = cells[1:]
        self._append(cells)

    def go_to_run(self, run: Run) -> int:
        """Transfer to the nearer end of a run (by shortest path) and return the other end's
        column, so that ``sweep(row, end, other)`` follows."""
        row, a, b = run
        ends = {(row, a), (row, b)}
        reached = self.transfer(lambda cell: cell in ends, toward=[(row, a), (row, b)])
        return b if reached[1] == a else a

    def transfer(self, goal: Callable[[Cell], bool], *, toward: list[Cell] | None = None) -> Cell:
        """Walk a shortest path through free cells to the nearest cell where ``goal`` holds
        (nothing when the position already satisfies it); return that cell. ``toward`` lists
        goal cells to steer by (A*: the search then finds a shortest path to the goal cells
        nearest by the Manhattan distance, exploring far fewer cells on large maps)."""
        if goal(self.position):
            return self.position
        path = self._search(goal, toward)
        self._append(np.array(path[1:], dtype=np.int64))
        return path[-1]

    def _search(self, goal: Callable[[Cell], bool], toward: list[Cell] | None) -> list[Cell]:
        """Shortest path from the position to the nearest goal cell, with the fewest turns
        among the shortest (a reversal counts two): Dijkstra on (cell, heading) with the cost
        ``(steps, turns)`` compared in that order; moves are tried in a fixed order, so the
        walk is deterministic."""
        free, rows, cols = self.free, self.rows, self.cols
        start = self.position
        heading = self.heading if self.heading is not None else (0, 0)
        if toward:
            targets = list(toward)

            def estimate(cell: Cell) -> int:
                return min(abs(cell[0] - r) + abs(cell[1] - c) for r, c in targets)

        else:

            def estimate(cell: Cell) -> int:
                return 0

        best: dict[tuple[Cell, Cell], tuple[int, int]] = {(start, heading): (0, 0)}
        parent: dict[tuple[Cell, Cell], tuple[Cell, Cell]] = {}
        queue = [((estimate(start), 0), 0, start, heading)]
        order = 0
        while queue:
            _, _, cell, came = heapq.heappop(queue)
            cost = best[(cell, came)]
            if cell != start and goal(cell):
                path = [cell]
                state = (cell, came)
                while state in parent:
                    state = parent[state]
                    path.append(state[0])
                return path[::-1]
            r, c = cell
            for move in _MOVES:
                nxt = (r + move[0], c + move[1])
                if not (0 <= nxt[0] < rows and 0 <= nxt[1] < cols) or not free[nxt]:
                    continue
                turns = 0 if came in ((0, 0), move) else (2 if came == (-move[0], -move[1]) else 1)
                new = (cost[0] + 1, cost[1] + turns)
                if (nxt, move) not in best or new < best[(nxt, move)]:
                    best[(nxt, move)] = new
                    parent[(nxt, move)] = (cell, came)
                    order += 1
                    priority = (new[0] + estimate(nxt), new[1])
                    heapq.heappush(queue, (priority, order, nxt, move))
        raise InputError(f"no free path from cell {start}: the free cells are not connected")

    def unvisited_neighbours(self, cell: Cell, allowed: NDArray[np.bool_]) -> Iterable[Cell]:
        """4-neighbours of ``cell`` where ``allowed`` holds that the walk has not visited."""
        r, c = cell
        for dr, dc in _MOVES:
            nr, nc = r + dr, c + dc
            inside = 0 <= nr < self.rows and 0 <= nc < self.cols
            if inside and allowed[nr, nc] and not self.visited[nr, nc]:
                yield (nr, nc)

    def cells(self) -> NDArray[np.int64]:
        """The walk as an ``(K, 2)`` int64 array of ``(row, col)``."""
        return np.concatenate(self.pieces) if len(self.pieces) > 1 else self.pieces[0].copy()
