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

Every ring of the whole field is walked before the next (peeling region by region was
measured 7-38 % worse in expected detection time). On a field with many ponds each ring
breaks into a loop around every pond and the transfers between them cut the deeper rings, so
transfers are most of the work: they are made of straight legs where that is provably
cheapest, and flood fill breaks ties between equally cheap ones by its own rule (``ties=
"ends"`` of :meth:`~robosurvey.coverage.planners.walks.Walk.transfer`), which makes its paths
on masks differ from those of the searches alone (``docs/surveying.md`` gives the expected
detection times before and after). Neither tie rule is better on every map (on the report's
L-field with its prior, axis-aligned from the corner, the searches' rule gives an expected
detection time of 77.96 steps and flood fill's own 79.30), so on maps of at most
:data:`SCORED_TIES` free cells flood fill walks the rings with both and keeps the path with
the lower exact expected detection time (:func:`~robosurvey.coverage.planners.scoring.
expected_time`, its own rule among equals): never worse than either rule there. Open
rectangles keep their paths from every start.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.planners.registry import PlanRequest, register
from robosurvey.coverage.planners.scoring import expected_time
from robosurvey.coverage.planners.starts import best_of_starts, corner_flip, strip_frame
from robosurvey.coverage.planners.walks import MOVES, NO_HEADING, Ties, Walk, ring_depth

__all__ = ["SCORED_TIES", "floodfill", "peel", "spiral"]

Cell = tuple[int, int]

SCORED_TIES: Final = 50_000
"""Flood fill walks its rings with both tie rules on maps of at most this many free cells and
keeps the better path by the exact model (the second walk costs as much as the first: up to
about 0.7 s at this size; beyond it the scoring is skipped, so a 1000 x 1000 field costs
what one walk costs)."""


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
    walk: Walk,
    depth: NDArray[np.integer[Any]],
    rings: range | None = None,
    *,
    sense: int = 0,
    ties: Ties = "search",
) -> None:
    """Visit every free cell of the given rings (default all), ring by ring from the outside,
    each followed like a wall (see the module docstring). ``sense`` +1 (-1) makes the first
    choice between two turns a left (right) turn, 0 the turn that hugs the outside. ``ties``
    is how transfers between pieces of a ring choose among equally short ones (see
    :meth:`~robosurvey.coverage.planners.walks.Walk.transfer`); the first transfer, from a
    walk that has not moved yet, always leaves them to the searches.

    The wall following runs on the walk's indices (one addition a move, see
    :class:`~robosurvey.coverage.planners.walks.Walk`), the ring of every index read from one
    padded copy of ``depth``. Most cells of a ring have exactly two 4-neighbours on it (a
    ring is a thin loop); where the walk arrives at one of them from the other, the rule has
    one choice, and :func:`_forced_run` follows it in a tight loop to the first cell where
    the rule has to look around again."""
    _peel(walk, walk.padded(depth, fill=-1), rings, sense, ties)


def _peel(
    walk: Walk, flat: NDArray[np.int32], rings: range | None, sense: int, ties: Ties
) -> None:
    """:func:`peel` on the rings as a flat array by the walk's indices (-1 off the free
    cells), so the caller need not keep the unpadded rings."""
    if rings is None:
        rings = range(int(flat.max()) + 1)
    labels = flat.data
    visited = walk.visited_flat
    offsets = np.array(walk.offsets, dtype=np.int64)
    for k in rings:
        cells = np.flatnonzero(flat == k)
        near = cells[:, None] + offsets[None, :]
        on = flat[near] == k
        two = on.sum(axis=1) == 2
        pairs = near[two][on[two]].reshape(-1, 2)
        # for a cell with exactly two 4-neighbours on the ring, their indices XOR-ed: the
        # one not arrived from is this XOR the one arrived from
        others = dict(zip(cells[two].tolist(), (pairs[:, 0] ^ pairs[:, 1]).tolist(), strict=True))
        pending = _Pending(cells, visited)
        left = len(pending.unvisited())
        while left > 0:
            nxt = _next_on_ring(walk, labels, k, sense)
            if nxt is None:  # left > 0 is a lower bound on the unvisited cells of ring k
                before = walk.moves
                walk.transfer(
                    _unvisited_on(labels, walk.seen_at, k),
                    pending.unvisited,
                    ties=ties if before else "search",
                )
                # at most this many cells of the ring were new (some may have been visited)
                left -= int(np.count_nonzero(flat[walk.path_indices(before + 1)] == k))
            else:
                previous = walk.at
                walk.advance(nxt)
                sense = 0
                run, new = _forced_run(others, labels, walk.seen_at, previous, nxt, k, walk.width)
                if run:
                    walk.extend(np.array(run, dtype=np.int64), new=new)
                left -= 1 + new
            if left <= 0:  # exact again (a transfer may have crossed visited cells of it)
                left = len(pending.unvisited())


def _forced_run(
    others: dict[int, int],
    labels: memoryview,
    seen: memoryview,
    previous: int,
    at: int,
    k: int,
    width: int,
) -> tuple[list[int], int]:
    """The indices the rule walks from ``at`` (arrived from ``previous``) while it has one
    choice, marked visited, and how many of them are new.

    The rule has one choice at a cell with exactly two 4-neighbours on ring ``k`` when the
    walk arrived from one of them: the other, taken while it is unvisited. When it is
    visited (a transfer crossed the ring there) and the ring goes on straight ahead beyond
    it, the transfer of the rule is the hop through it: no goal is one move away (the two
    neighbours on the ring are visited), and the straight hop costs no turn while every
    other path two moves long turns, so :meth:`~robosurvey.coverage.planners.walks.Walk.
    transfer` would take that same hop."""
    run: list[int] = []
    new = 0
    while True:
        pair = others.get(at)
        if pair is None:
            return run, new
        nxt = pair ^ previous
        step = nxt - at
        if (step != 1 and step != -1 and step != width and step != -width) or labels[nxt] != k:
            return run, new  # not arrived from a neighbour on the ring
        if seen[nxt]:
            beyond = nxt + step
            if at - previous != step or labels[beyond] != k or seen[beyond]:
                return run, new
            run.append(nxt)
            previous, nxt = nxt, beyond
        seen[nxt] = True
        run.append(nxt)
        new += 1
        previous, at = at, nxt


class _Pending:
    """The cells of a ring not yet visited, kept shorter each time they are asked for."""

    def __init__(self, cells: NDArray[np.int64], visited: NDArray[np.bool_]) -> None:
        self.cells = cells
        self.visited = visited

    def unvisited(self) -> NDArray[np.int64]:
        """The indices of the ring's cells not visited yet."""
        self.cells = self.cells[~self.visited[self.cells]]
        return self.cells


def _unvisited_on(labels: memoryview, seen: memoryview, k: int) -> Callable[[int], bool]:
    """A transfer's goal: an unvisited cell of ring ``k``."""
    return lambda index: bool(labels[index] == k and not seen[index])


def _next_on_ring(walk: Walk, labels: memoryview, k: int, sense: int) -> int | None:
    """The next index of the wall-following rule, or ``None`` when no unvisited cell of ring
    ``k`` is a 4-neighbour of the position."""
    at, seen, heading = walk.at, walk.seen_at, walk.heading_index
    options = [
        m
        for m, offset in enumerate(walk.offsets)
        if labels[at + offset] == k and not seen[at + offset]
    ]
    if not options:
        return None
    if heading in options:
        return at + walk.offsets[heading]
    if len(options) == 1:
        return at + walk.offsets[options[0]]
    if sense and heading != NO_HEADING:
        hr, hc = MOVES[heading]
        # the cross product of heading and move, (row, col) axes: +1 for a left turn
        move = max(options, key=lambda m: sense * (hc * MOVES[m][0] - hr * MOVES[m][1]))
    else:
        move = max(options, key=lambda m: _outside_contacts(at + walk.offsets[m], walk, labels, k))
    return at + walk.offsets[move]


def _outside_contacts(index: int, walk: Walk, labels: memoryview, k: int) -> int:
    """How many of a cell's 8 neighbours are outside ring ``k``'s remaining space."""
    width = walk.width
    return sum(
        labels[index + dr * width + dc] < k for dr in (-1, 0, 1) for dc in (-1, 0, 1) if dr or dc
    )


def _floodfill_from(free: NDArray[np.bool_], start: Cell, ties: Ties) -> NDArray[np.int64]:
    rows, cols = free.shape
    flip = corner_flip(start, rows, cols)
    if free.all() and flip is not None:
        return flip(spiral(rows, cols))
    walk = Walk(free, start)
    # the first move runs along the strips (the frame's rows) when it can
    walk.heading = (0, 1) if start[1] < cols - 1 - start[1] else (0, -1)
    _peel(walk, walk.padded(ring_depth(free), fill=-1), None, 0, ties)
    return walk.cells()


def _better_tie_rule(
    request: PlanRequest, build: Callable[[Ties], NDArray[np.int64]]
) -> NDArray[np.int64]:
    """The ring peeling ``build(ties)`` with flood fill's own tie rule ``"ends"``; on a map of
    at most :data:`SCORED_TIES` free cells also with the searches' ``"search"``, keeping the
    path with the lower exact expected detection time (``"ends"`` among equals)."""
    own = build("ends")
    if request.grid.n_free > SCORED_TIES:
        return own
    other = build("search")
    if np.array_equal(own, other) or expected_time(own, request) <= expected_time(other, request):
        return own
    return other


@register("floodfill")
def floodfill(request: PlanRequest) -> NDArray[np.int64]:
    """Ring peeling of the free space: the inward spiral on a rectangle (see the module).

    It starts along the longer side. From a start inside the area the robot follows the rings
    from the outside in all the same, reaching ring 0 first by a shortest transfer.
    ``start="auto"`` tries the corners of the free space. On maps of at most
    :data:`SCORED_TIES` free cells both tie rules are walked and the better kept (see the
    module).

    Examples
    --------
    >>> from robosurvey.coverage.grid import Grid
    >>> from robosurvey.coverage.planners import plan
    >>> plan("floodfill", Grid(rows=3, cols=3)).tolist()
    [[0, 0], [0, 1], [0, 2], [1, 2], [2, 2], [2, 1], [2, 0], [1, 0], [1, 1]]
    """
    grid = request.grid
    frame = strip_frame(grid, grid.cols >= grid.rows)

    def from_start(start: Cell) -> NDArray[np.int64]:
        return _better_tie_rule(
            request, lambda ties: frame.back(_floodfill_from(frame.free, frame.to(start), ties))
        )

    return best_of_starts(request, from_start)
