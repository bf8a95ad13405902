"""Flood fill: the free space peeled ring by ring, from the border inwards.

The paper's flood fill (figure 2, lost) "sweeps the two opposite ends of the area alternately
while shrinking to the center gradually" and, like the other planners, takes rows x cols - 1
steps on a rectangle. The one path that does both is the inward spiral: along one end of the
area, down the side, back along the opposite end, up the other side, one ring further in each
lap. On any free mask the rings are those of :func:`~robosurvey.coverage.planners.walks.
ring_depth` (ring 0 is every free cell next to a blocked cell or the grid's edge, ring 1 the
border of what remains, ...), and each ring is followed like a wall: straight on while the
next cell is an unvisited cell of the ring, else the unvisited ring cell that hugs the outside
most, else a shortest transfer to the nearest unvisited cell of the ring, then of the next.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.planners.registry import PlanRequest, register
from robosurvey.coverage.planners.starts import best_of_starts, corner_flip, strip_frame
from robosurvey.coverage.planners.walks import Walk, ring_depth

__all__ = ["floodfill", "peel", "spiral"]

Cell = tuple[int, int]


def spiral(rows: int, cols: int) -> NDArray[np.int64]:
    """The inward spiral from ``(0, 0)`` on an open ``rows x cols`` grid, first along row 0."""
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
    return np.concatenate(pieces).astype(np.int64)


def peel(
    walk: Walk, depth: NDArray[np.int64], rings: range | None = None, *, sense: int = 0
) -> None:
    """Visit every free cell of the given rings (default all), ring by ring from the outside,
    each followed like a wall (see the module docstring). ``sense`` +1 (-1) makes the first
    choice between two turns a left (right) turn, 0 the turn that hugs the outside."""
    if rings is None:
        rings = range(int(depth.max()) + 1)
    for k in rings:
        ring = depth == k
        cells = np.argwhere(ring)
        left = int(np.count_nonzero(~walk.visited[cells[:, 0], cells[:, 1]]))
        while left:
            nxt = _next_on_ring(walk, ring, depth, k, sense)
            if nxt is None:
                cells = cells[~walk.visited[cells[:, 0], cells[:, 1]]]
                near = np.abs(cells - np.array(walk.position)).sum(axis=1)
                toward = [(int(r), int(c)) for r, c in cells[np.argsort(near)[:8]]]
                walk.transfer(_unvisited_in(walk, ring), toward=toward)
                left = int(np.count_nonzero(~walk.visited[cells[:, 0], cells[:, 1]]))
            else:
                walk.step(nxt)
                sense = 0
                left -= 1


def _unvisited_in(walk: Walk, region: NDArray[np.bool_]) -> Callable[[Cell], bool]:
    """A transfer goal: an unvisited cell of ``region``."""
    return lambda cell: bool(region[cell] and not walk.visited[cell])


def _next_on_ring(
    walk: Walk, ring: NDArray[np.bool_], depth: NDArray[np.int64], k: int, sense: int
) -> Cell | None:
    """The next cell of the wall-following rule, or ``None`` when no unvisited ring cell is a
    4-neighbour of the position."""
    options = list(walk.unvisited_neighbours(walk.position, ring))
    if not options:
        return None
    if walk.heading is not None:
        ahead = (walk.position[0] + walk.heading[0], walk.position[1] + walk.heading[1])
        if ahead in options:
            return ahead
    if len(options) == 1:
        return options[0]
    if sense and walk.heading is not None:
        (r, c), (hr, hc) = walk.position, walk.heading
        # the cross product of heading and move, (row, col) axes: +1 for a left turn
        return max(options, key=lambda cell: sense * (hc * (cell[0] - r) - hr * (cell[1] - c)))
    return max(options, key=lambda cell: _outside_contacts(cell, depth, k))


def _outside_contacts(cell: Cell, depth: NDArray[np.int64], k: int) -> int:
    """How many of a cell's 8 neighbours are outside ring ``k``'s remaining space."""
    r, c = cell
    rows, cols = depth.shape
    count = 0
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            nr, nc = r + dr, c + dc
            if (dr or dc) and not (0 <= nr < rows and 0 <= nc < cols and depth[nr, nc] >= k):
                count += 1
    return count


def _floodfill_from(free: NDArray[np.bool_], start: Cell) -> NDArray[np.int64]:
    rows, cols = free.shape
    flip = corner_flip(start, rows, cols)
    if free.all() and flip is not None:
        return flip(spiral(rows, cols))
    walk = Walk(free, start)
    # the first move runs along the strips (the frame's rows) when it can
    walk.heading = (0, 1) if start[1] < cols - 1 - start[1] else (0, -1)
    peel(walk, ring_depth(free))
    return walk.cells()


@register("floodfill")
def floodfill(request: PlanRequest) -> NDArray[np.int64]:
    """Ring peeling of the free space: the inward spiral on a rectangle (see the module).

    It starts along the longer side. From a start inside the area the robot follows the rings
    from the outside in all the same, reaching ring 0 first by a shortest transfer.
    ``start="auto"`` tries the corners of the free space.

    Examples
    --------
    >>> from robosurvey.coverage.grid import Grid
    >>> from robosurvey.coverage.planners import plan
    >>> plan("floodfill", Grid(rows=3, cols=3)).tolist()
    [[0, 0], [0, 1], [0, 2], [1, 2], [2, 2], [2, 1], [2, 0], [1, 0], [1, 1]]
    """
    grid = request.grid
    frame = strip_frame(grid, grid.cols >= grid.rows)
    return best_of_starts(
        request, lambda start: frame.back(_floodfill_from(frame.free, frame.to(start)))
    )
