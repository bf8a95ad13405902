"""The probabilistic surveying planner: strips worth most first, then an exact improvement.

The paper (section III.A) traverses first the strips worth most: a strip whose neighbours are
unexplored also detects the objects protruding into it from both sides (2R + 2dz), one with an
explored neighbour 2R, one between explored strips 2R - 2dz. A cell's worth therefore grows
with the number of its free, unexplored neighbours, and cells on the border of the free space
are worth less: no object centre lies outside the area, so nothing protrudes into them from
beyond it. The exact optimum on small grids (:mod:`robosurvey.coverage.optimum`) shows the
order that follows (13 of the 15 optimal walks on 4x5 .. 5x6 have it):

1. every second strip of the *inner* free space (ring 1 and inwards, see
   :func:`~robosurvey.coverage.planners.walks.ring_depth`), each stopping one cell short of the
   border, consecutive strips joined through one cell of the strip between;
2. from the end of the last inner strip out to the border, and the whole border ring in one
   loop;
3. the strips between, by short hops through visited cells (revisits are cheap by then).

The planner builds this layout on any free mask (strips along either side, phase one on
either parity of rows and in one pass of strips two apart or two passes of strips four apart,
the ring in either sense) beside the lawn mower and flood fill paths
and the paper-style interleaved layout, keeps the one with the lowest exact expected
detection time, shortens its hops between the strips of phase three when that lowers it
(:mod:`robosurvey.coverage.planners.defer`: a strip's end cell taken by phase one's join
costs the hop a second move through explored cells; stopping the strip short and collecting
the cell at the end saves it; on maps of at most :data:`COLLECTED` free cells such a cell is
then collected earlier where the walk passes beside it and that lowers E[T], and a cell the
walk enters only to back out of it, such as where the ring closes beside the start, is left
for the end where that lowers E[T], the cells left for the end then collected in a short
latency order where that lowers E[T]), and improves it
(:mod:`robosurvey.coverage.planners.improve`).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import replace
from typing import Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.grid import Grid
from robosurvey.coverage.planners.defer import collected, defer_hop_cells, left_for_the_end
from robosurvey.coverage.planners.floodfill import floodfill, peel
from robosurvey.coverage.planners.improve import default_effort, improve
from robosurvey.coverage.planners.lawnmower import (
    Pieces,
    boustrophedon,
    decompose,
    lawnmower,
    sweep_runs,
    sweeps,
)
from robosurvey.coverage.planners.registry import PlanRequest, register
from robosurvey.coverage.planners.scoring import ExpectedTime, expected_time
from robosurvey.coverage.planners.starts import StripFrame, corner_flip, free_corners, strip_frame
from robosurvey.coverage.planners.walks import Walk, ring_depth

__all__ = ["PROXY", "SPACINGS", "layouts", "probabilistic", "strip_layout"]

Cell = tuple[int, int]


def _every_kth_row(mask: NDArray[np.bool_], phase: int, spacing: int) -> Pieces:
    """Boustrophedon cells of the rows ``phase, phase + spacing, ...`` of ``mask``, as if those
    rows were consecutive (runs in rows ``spacing`` apart that overlap continue through the
    column between)."""
    return decompose(mask[phase::spacing]).in_rows(phase, spacing)


SPACINGS: Final = (2, 4)
"""Spacings of the first pass's strips the planner tries (see :func:`strip_layout`)."""


def strip_layout(
    free: NDArray[np.bool_], start: Cell, *, parity: int, sense: int, spacing: int = 2
) -> NDArray[np.int64]:
    """The three-phase layout of the module docstring, in the strip frame (strips are rows).

    Parameters
    ----------
    free
        ``(rows, cols)`` free mask.
    start
        Start cell.
    parity
        Phase one sweeps the inner runs of the rows of this parity (0 or 1).
    sense
        +1 or -1: the ring is entered turning left or right.
    spacing
        2: phase one sweeps every second row in one pass. 4: in two passes, first every
        fourth row (``parity, parity + 4, ...``), then the rows halfway between (``parity + 2,
        parity + 6, ...``). The two leave the same rows for phase three, but when an object
        can reach across a whole cell (a 1 x 1 object turned by 45 degrees spans 1.41 cells)
        the second pass also sees, from the side, what the first pass left of the rows beside
        it, so the rows swept last hold almost nothing: for 1 x 1 objects E[T] is 2.2 % lower
        than at spacing 2 on 32 x 32 and 4.5 % on 64 x 64; for 0.5 x 0.5 and 0.9 x 0.4 objects,
        which never span a cell, it is 1.3-2.6 % higher (strips four apart cost more
        transfers for nothing).
    """
    depth = ring_depth(free)
    walk = Walk(free, start)
    inner = depth >= 1
    sweep_runs(walk, _every_kth_row(inner, parity, spacing))
    for phase in range(parity + 2, parity + spacing, 2):  # the later passes of spacing 4
        sweep_runs(walk, _every_kth_row(inner & ~walk.visited, phase, spacing))
    peel(walk, depth, range(1), sense=sense)
    rest = free & ~walk.visited
    sweep_runs(walk, _every_kth_row(rest, 0, 2) + _every_kth_row(rest, 1, 2))
    if walk.remaining:  # cells of the inner space off the strips (masks): peel the rest
        peel(walk, np.where(walk.visited, -1, depth))
    return walk.cells()


def _interleaved(strips: int, length: int, first: int) -> NDArray[np.int64]:
    """The paper-style layout on an open rectangle from ``(0, 0)``: strips ``first,
    first + 2, ...`` out, then the others back (the planner of robosurvey 0.x)."""
    if strips < 2 or length < 2:
        return boustrophedon(strips, length)
    last = length - 1
    pieces = [np.zeros((1, 2), dtype=np.int64)] if first == 1 else []
    taken = {0: 0} if first == 1 else {}  # strip -> column visited in phase one
    for n, strip in enumerate(range(first, strips, 2)):
        end = last if n % 2 == 0 else 0
        pieces.append(_segment(strip, last - end, end))
        if strip + 2 < strips:
            taken[strip + 1] = end
            pieces.append(np.array([[strip + 1, end]], dtype=np.int64))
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


def _segment(row: int, start: int, stop: int) -> NDArray[np.int64]:
    step = 1 if stop >= start else -1
    cols = np.arange(start, stop + step, step, dtype=np.int64)
    return np.stack([np.full(len(cols), row, dtype=np.int64), cols], axis=1)


def layouts(request: PlanRequest, start: Cell) -> list[NDArray[np.int64]]:
    """Every candidate layout from ``start``: the strip layouts (both strip directions, both
    parities, both senses), the interleaved layouts when ``start`` is a corner of an open
    rectangle, and the lawn mower and flood fill paths."""
    grid = request.grid
    out = []
    fixed = replace(request, start=start)
    for rows_first in (grid.cols >= grid.rows, grid.cols < grid.rows):
        frame = strip_frame(grid, rows_first)
        s = frame.to(start)
        for spacing, parity, sense in itertools.product(SPACINGS, (1, 0), (1, -1)):
            layout = strip_layout(frame.free, s, parity=parity, sense=sense, spacing=spacing)
            out.append(frame.back(layout))
        if grid.is_open:
            out += _corner_interleaved(frame, s)
    out += [lawnmower(fixed), sweeps(fixed, along="short"), floodfill(fixed)]
    return out


def _corner_interleaved(frame: StripFrame, start: Cell) -> list[NDArray[np.int64]]:
    rows, cols = frame.free.shape
    flip = corner_flip(start, rows, cols)
    if flip is None:
        return []
    return [frame.back(flip(_interleaved(rows, cols, first))) for first in (0, 1)]


EVALUATED: Final = 40_000
"""Free cells up to which the planner scores every candidate layout with the exact model;
on larger maps it builds the layout that wins on every measured grid (see :func:`_by_rule`)."""


COLLECTED: Final = 4096
"""Free cells up to which the planner tries collecting its lone first visits earlier
(:func:`~robosurvey.coverage.planners.defer.collect_on_the_way`: each try rebuilds the walk
and scores it exactly from where it leaves the walk, about 2 ms of CPU on 64 x 64) and
leaving its dead ends for the end (:func:`~robosurvey.coverage.planners.defer.left_for_the_end`,
the same per try)."""


PROXY: Final = 64
"""Side of the open square on which the rule for maps too large to score picks the spacing."""


def _by_rule(request: PlanRequest) -> NDArray[np.int64]:
    """The layout that wins the exact comparison on the grids measured (open rectangles 32 x 32
    to 64 x 64, objects 0.25 x 0.25 to 1 x 1, ``benchmarks/planners.py``): strips along the
    longer side, phase one on the odd rows (the first inner row next to the border), at the
    spacing (:data:`SPACINGS`) with the lower exact E[T] on an open :data:`PROXY` x
    :data:`PROXY` grid for the same object, sensor range, cell size and robot (two scores of
    4096 cells, a few hundredths of a second); the lawn mower for a point object, for which
    every order that enters each cell once ties. ``start="auto"`` starts in the first free
    corner."""
    grid = request.grid
    start = free_corners(grid)[0] if request.start == "auto" else request.start
    if request.target.is_point:
        return lawnmower(replace(request, start=start))
    proxy = replace(request, grid=Grid(rows=PROXY, cols=PROXY, cell_size=grid.cell_size))
    square = np.ones((PROXY, PROXY), dtype=bool)
    spacing = min(
        SPACINGS,
        key=lambda k: expected_time(
            strip_layout(square, (0, 0), parity=1, sense=1, spacing=k), proxy
        ),
    )
    frame = strip_frame(grid, grid.cols >= grid.rows)
    cells = strip_layout(frame.free, frame.to(start), parity=1, sense=1, spacing=spacing)
    return frame.back(cells)


@register("probabilistic")
def probabilistic(request: PlanRequest) -> NDArray[np.int64]:
    """The probabilistic surveying planner (see the module docstring).

    Among the candidate layouts (:func:`layouts`) it keeps the one with the lowest exact
    expected detection time (in seconds when the request has a robot, so turns count), the
    first among equals, and then the same with its hops shortened
    (:func:`~robosurvey.coverage.planners.defer.defer_hop_cells`) if that scores lower, and
    its lone first visits collected on the way where that scores lower
    (:func:`~robosurvey.coverage.planners.defer.collect_on_the_way`) and its dead ends left
    for the end where that scores lower
    (:func:`~robosurvey.coverage.planners.defer.left_for_the_end`), both on maps of at most
    :data:`COLLECTED` free cells, and improved
    (:func:`~robosurvey.coverage.planners.improve.improve`). Without a ``budget`` these steps
    make a fixed number of tries, so the plan does not depend on the machine; a ``budget``
    bounds their time instead: the tries of the two steps go on, past the fixed number too,
    until it is used up or nothing is left to try, and the improvement has what is left
    (the beams of small maps, where the tries take milliseconds; ``budget=0``: the
    best layout with its hops shortened, nothing tried). Building and scoring the layouts
    comes first and is not part of the budget (about 0.3 s of CPU on 64 x 64);
    ``start="auto"`` tries the corners of the free space. Maps too large to score take the
    layout of :func:`_by_rule` as it is. For a point
    object on an open rectangle every path that enters each cell once has the same curve,
    so it is the lawn mower path.

    Examples
    --------
    >>> from robosurvey.coverage.exact import detection_cdf
    >>> from robosurvey.coverage.grid import Grid, Target
    >>> from robosurvey.coverage.planners import plan
    >>> grid = Grid(rows=5, cols=6, cell_size=1.0)
    >>> target = Target(dx=1.0, dy=1.0)
    >>> path = plan("probabilistic", grid, target)
    >>> cdf = detection_cdf(path, grid, target)
    >>> round(float((1 - cdf[:-1]).sum()), 3)  # expected detection step; the optimum: 7.523
    7.523
    """
    grid = request.grid
    if grid.n_free > EVALUATED:
        return _by_rule(request)
    starts = free_corners(grid) if request.start == "auto" else [request.start]
    best: NDArray[np.int64] | None = None
    best_score = np.inf
    for start in starts:
        for cells in layouts(request, start):
            score = expected_time(cells, request)
            if score < best_score - 1e-12:
                best, best_score = cells, score
    assert best is not None
    # the best layout with its hops shortened (planners/defer.py), when that scores lower
    deferred = defer_hop_cells(best, grid.free_mask())
    if deferred is not best:
        score = expected_time(deferred, request)
        if score < best_score - 1e-12:
            best, best_score = deferred, score
    began = time.perf_counter()
    budget = request.budget
    if grid.n_free <= COLLECTED:  # lone first visits collected on the way, dead ends left
        # for the end (planners/defer.py), each try scored from where it leaves the walk;
        # a budget bounds their tries by time instead of by count
        scorer = ExpectedTime(request)
        deadline = None if budget is None else began + budget
        best, best_score = collected(best, grid.free_mask(), scorer, best_score, deadline)
        best, best_score = left_for_the_end(
            best, grid.free_mask(), scorer, best_score, deadline=deadline
        )
    if budget is not None:  # the improvement step has what is left of the budget
        budget = max(0.0, budget - (time.perf_counter() - began))
    improved = improve(best, request, default_effort(grid.n_free, budget, request.beam))
    if improved is not best and expected_time(improved, request) < best_score - 1e-12:
        return improved
    return best
