"""Leaving cells for the end: a run's last cell when that shortens a hop through explored
cells (below), first visits beside moves through explored cells when that lowers E[T]
(:func:`left_for_the_end`), and the order they are collected in (:func:`ordered_tail`).

Phase three of the strip layout (:mod:`robosurvey.coverage.planners.probabilistic`) sweeps
the strips left between explored strips, each from end to end, hopping from one to the next
through the explored strip between; where the next strip's end cell was taken in phase one
(consecutive inner strips are joined through it) the hop takes two moves through explored
cells. Stopping the strip one cell short and crossing straight over takes one:
``W, X, (revisits), Y`` becomes ``W, M, Y`` with M an explored cell beside both W and Y, and X,
now enclosed by explored cells, is collected at the very end, when little is left undetected.
On 32 x 32 this lowers E[T] by 0.46 % for 0.5 x 0.5 objects and 0.31 % for 0.9 x 0.4 (64 x 64:
0.28 and 0.19 %); for objects that span a cell the layout has no such hops to shorten.

The move saves ``k`` moves (the hop's revisits) at the time of the hop, when a tenth or more of
the probability is still undetected, and costs the tour collecting the deferred cells at the
end, when almost nothing is; the planner keeps the result only when its exact E[T] is lower.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.planners.improve import first_visits
from robosurvey.coverage.planners.scoring import ExpectedTime
from robosurvey.coverage.planners.walks import SharedTransfers, Walk, component_labels

__all__ = [
    "TRIES_PER_CELLS",
    "collect_on_the_way",
    "collected",
    "defer_hop_cells",
    "left_for_the_end",
    "ordered_tail",
    "scored",
    "walk_through",
]

Cell = tuple[int, int]

TRIES_PER_CELLS: Final = 8
""":func:`left_for_the_end` scores at most one set per this many free cells (and at least
256) unless it is given a deadline instead, so its cost is bounded by a fixed share of the exact
scores a walk has cells. Open rectangles need about one per 22-44 free cells (46 sets on
32 x 32, 94 on 64 x 64), fields with ponds one per 6-11 (81, 183 and 274 sets on the tests'
pond fields of 525, 1393 and 3029 cells); on a mask where nearly every first visit is a
dead end it would score one per 3 cells. The worst case measured is such a mask, a checker
of one-cell holes on 64 x 64 (3072 free cells, 0.5 x 0.5 objects), where the tries are
dearest (nearly every cell of the order is reached by a transfer): 384 sets, 11.4 s CPU for
the whole plan, E[T] 1381.97; one per 3 cells (1024 sets) 22.7 s, 1381.44; every set (about
1080) 33.3 s, 1328.33 (before each try was scored and rebuilt only from where it leaves the
walk: 43 s). Each try rebuilds the walk from its first changed cell and scores the steps
after it, at most the whole walk, so the cap bounds the work by ``max(256, n / 8)`` whole
walks of ``n`` free cells."""


def defer_hop_cells(cells: NDArray[np.int64], free: NDArray[np.bool_]) -> NDArray[np.int64]:
    """The walk ``cells`` ``(K, 2)`` with every hop ``W, X, R1 .. Rk, Y`` (W, X, Y entered for
    the first time, k >= 2 revisits, and a cell M beside both W and Y entered before W) made
    ``W, M, Y``; the cells X left out are visited at the end, nearest first (by Manhattan
    distance, each by a shortest transfer through free cells). The same walk when there is no
    such hop."""
    rows, cols = free.shape
    entered, first = np.unique(cells[:, 0] * cols + cells[:, 1], return_index=True)
    new = np.zeros(len(cells), dtype=bool)
    new[first] = True
    first_step = np.full(rows * cols, len(cells), dtype=np.int64)
    first_step[entered] = first
    # candidate hops: W, X new, then two or more revisits, then Y new
    revisit_runs = np.flatnonzero(new[:-3] & new[1:-2] & ~new[2:-1] & ~new[3:])
    kept: list[int] = []  # the steps of the walk kept, in order
    deferred: list[Cell] = []
    i = 0
    for w in revisit_runs.tolist():
        if w < i:
            continue
        y = w + 2
        while y < len(cells) and not new[y]:
            y += 1
        if y == len(cells):
            break
        middle = _common_explored_neighbour(cells[w], cells[y], free, first_step, w)
        if middle is None:
            continue
        kept.extend(range(i, w + 1))
        kept.append(-1 - middle)  # a cell index, not a step
        deferred.append((int(cells[w + 1, 0]), int(cells[w + 1, 1])))
        i = y
    if not deferred:
        return cells
    kept.extend(range(i, len(cells)))
    walk = Walk(free, (int(cells[0, 0]), int(cells[0, 1])))
    for k in kept[1:]:
        walk.step(divmod(-1 - k, cols) if k < 0 else (int(cells[k, 0]), int(cells[k, 1])))
    while deferred:
        here = walk.position
        deferred = [cell for cell in deferred if not walk.visited[cell]]
        if not deferred:
            break
        nearest = min(deferred, key=lambda c: abs(c[0] - here[0]) + abs(c[1] - here[1]))
        walk.transfer_to(nearest)
    return walk.cells()


def walk_through(
    order: Sequence[Cell],
    free: NDArray[np.bool_],
    *,
    walked: NDArray[np.int64] | None = None,
    shared: tuple[SharedTransfers, Sequence[Cell]] | None = None,
) -> NDArray[np.int64]:
    """The walk from ``order[0]`` that enters the cells of ``order`` in turn, each by a move
    when it is beside the position, else by a shortest transfer through free cells; a cell
    that a transfer entered before its turn is skipped.

    With ``walked`` ``(K, 2)`` the walk has walked those cells first and goes on from where
    they end into every cell of ``order`` in turn: ``walk_through(order[q:], free,
    walked=w)`` is ``walk_through(order, free)`` when ``w`` is the latter's walk as it stood
    after the cells ``order[:q]`` (a transfer depends only on where the walk is, its
    heading, the free mask and the goal, not on what it has visited).

    With ``shared``, ``(transfers, cells)``, its transfers are taken from and kept in
    ``transfers``, whose base mask is ``free`` but for ``cells``
    (:class:`~robosurvey.coverage.planners.walks.SharedTransfers`: the same walk)."""
    return _walk_through(order, free, walked, shared)[0]


def _walk_through(
    order: Sequence[Cell],
    free: NDArray[np.bool_],
    walked: NDArray[np.int64] | None,
    shared: tuple[SharedTransfers, Sequence[Cell]] | None = None,
) -> tuple[NDArray[np.int64], list[int]]:
    """:func:`walk_through`, and the length of the walk after each cell of ``order``."""
    if walked is None:
        walk, rest = Walk(free, order[0]), order[1:]
        marks = [1]
    else:
        walk, rest = Walk.along(free, walked), order
        marks = []
    if shared is not None:
        walk.share_transfers(*shared)
    width = walk.width
    walk.enter_in_turn(((r + 1) * width + c + 1 for r, c in rest), marks)
    return walk.cells(), marks


def collect_on_the_way(
    cells: NDArray[np.int64],
    free: NDArray[np.bool_],
    score: Callable[[NDArray[np.int64]], float],
) -> NDArray[np.int64]:
    """The walk ``cells`` ``(K, 2)`` with its lone first visits collected earlier where that
    lowers ``score`` (the exact E[T]).

    A *lone* first visit enters a cell between moves through explored cells (the cells that
    :func:`defer_hop_cells` leaves for the end). Each, last first, is tried after the first
    visit of each of its neighbours that the walk leaves through an explored cell (where the
    walk passes beside it and a move into it may replace a move through explored cells); the
    walk is rebuilt from its order of first visits (:func:`walk_through`) and kept when its
    score is strictly lower. One pass, no randomness: the result depends on the walk alone,
    and its score is never above that of ``cells``.
    """
    return collected(cells, free, score, score(cells))[0]


def collected(
    cells: NDArray[np.int64],
    free: NDArray[np.bool_],
    score: Callable[[NDArray[np.int64]], float],
    cells_score: float,
    deadline: float | None = None,
) -> tuple[NDArray[np.int64], float]:
    """:func:`collect_on_the_way` of a walk whose score is known, ``cells_score``, and the
    score of the walk it returns (so a caller scores neither again). With a ``deadline``
    (:func:`time.perf_counter`, the planner's ``budget``) no try starts after it."""
    best = _Walked(cells, cells_score, free, shared=SharedTransfers())
    new = best.new
    lone = [
        (int(cells[k, 0]), int(cells[k, 1]))
        for k in range(1, len(cells))
        if new[k] and not new[k - 1] and (k + 1 == len(cells) or not new[k + 1])
    ]
    for x in reversed(lone):
        order, steps, new, where = best.order, best.steps, best.new, best.where
        i = where[x]
        for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
            q = where.get((x[0] + dr, x[1] + dc), i)
            if q >= i or steps[q] + 1 >= len(best.cells) or new[steps[q] + 1]:
                continue
            if _after(deadline):
                return best.cells, best.score
            # the walk rebuilt from the order with x after order[q]: the same as the walk
            # rebuilt from the order unchanged up to order[q], and scored from there
            rebuilt, shared = best.rebuilt_to(q + 1)
            rest = [x, *order[q + 1 : i], *order[i + 1 :]]
            trial = walk_through(rest, free, walked=rebuilt[:shared], shared=best._sharing(()))
            trial_score = scored(score, trial, rebuilt, shared)
            if trial_score < best.score - 1e-12:
                best = _Walked(trial, trial_score, free, best)
                break
    return best.cells, best.score


def left_for_the_end(
    cells: NDArray[np.int64],
    free: NDArray[np.bool_],
    score: Callable[[NDArray[np.int64]], float],
    cells_score: float,
    tries: int | None = None,
    deadline: float | None = None,
) -> tuple[NDArray[np.int64], float]:
    """The walk ``cells`` ``(K, 2)`` with first visits beside its moves through explored cells
    left for the end where that lowers ``score`` (the exact E[T]), and the score of the walk
    it returns; at most ``tries`` sets are scored (default one per :data:`TRIES_PER_CELLS`
    free cells, at least 256), so the time stays a bounded number of exact scores. With a
    ``deadline`` (:func:`time.perf_counter`, the planner's ``budget``) the time is bounded
    instead: sets are scored, past the cap too, until it has passed, and the tail is
    ordered only if it has not.

    Where the walk leaves a first visit W by moves through explored cells to the next first
    visit Y, two sets are tried:

    - W alone, when two or more such moves follow it (a *dead end*). The strip layout has one
      where its border ring closes beside the start: ``(2, 0), (1, 0)``, then back through
      ``(0, 0), (0, 1)`` to ``(0, 2)``. Without ``(1, 0)`` the ring turns into the unexplored
      strip beside it at ``(2, 1)`` and crosses the first strip once to the border.
    - W and Y. At a hop of phase three, W is the last cell of a strip between explored strips
      (all its neighbours explored: it sees only its own pieces) and Y the first of the next;
      without them the hop crosses one cell further in, the same one move, and enters the
      next strip at a cell that still has two unexplored neighbours (two fresh edges, where Y
      had one), while W and Y, each seeing only its own pieces by then, wait for the end.

    The dead ends are tried first, found again on the walk after each one kept, each cell
    once; then the pairs of the walk that results, each once. A set is taken out of the
    walk's order of first visits, the walk rebuilt from that order (:func:`walk_through`)
    with its cells blocked, so that no transfer enters them, and they are collected at the
    end by shortest transfers; the result is kept when its score is strictly lower. The last
    set is tried first; a set whose blocking would split the free space is not tried. Last,
    the cells left for the end are collected in a short latency order (:func:`ordered_tail`).
    Exact E[T] from the corner, 0.5 x 0.5 objects: 22.691 -> 22.504 on 8 x 8, 88.514 ->
    88.344 -> 88.283 -> 88.234 on 16 x 16 (after the dead ends, after the pairs, after the
    order), 350.466 -> 350.265 -> 350.042 -> 349.833 on 32 x 32. No randomness: the result
    depends on the walk alone, its score never above ``cells_score``.
    """
    parts = _components(free)
    cap = max(256, int(free.sum()) // TRIES_PER_CELLS) if tries is None else tries
    best = _Walked(cells, cells_score, free, shared=SharedTransfers())
    tried: set[tuple[Cell, ...]] = set()
    dead: list[tuple[int]] = []
    found: _Walked | None = None  # the walk ``dead`` was found on
    while (len(tried) < cap) if deadline is None else not _after(deadline):  # dead ends
        order, steps, new = best.order, best.steps, best.new
        if best is not found:  # else ``dead`` is as found on it, less the ones tried since
            dead = [
                (q,)
                for q in range(1, len(order) - 1)
                if steps[q] + 2 < len(best.cells)
                and not new[steps[q] + 1]
                and not new[steps[q] + 2]
                and (order[q],) not in tried
            ]
            found = best
        if not dead:
            break
        tried.add((order[dead[-1][0]],))
        best = _left_out(best, dead.pop(), free, parts, score)
    order, steps, new = best.order, best.steps, best.new
    pairs = [(q, q + 1) for q in range(1, len(order) - 1) if not new[steps[q] + 1]]
    left: set[Cell] = set()
    cap -= len(tried)
    for qs in reversed(pairs):
        if (cap <= 0) if deadline is None else _after(deadline):
            break
        xs = [order[q] for q in qs]  # the pairs are of this walk's order
        if not left.intersection(xs):
            cap -= 1
            kept = _left_out(best, _positions(best, xs), free, parts, score)
            if kept is not best:
                left.update(xs)
            best = kept
    if _after(deadline):
        return best.cells, best.score
    return ordered_tail(best.cells, free, score, best.score)


def _after(deadline: float | None) -> bool:
    """Whether there is a deadline and it has passed."""
    return deadline is not None and time.perf_counter() >= deadline


def ordered_tail(
    cells: NDArray[np.int64],
    free: NDArray[np.bool_],
    score: Callable[[NDArray[np.int64]], float],
    cells_score: float,
) -> tuple[NDArray[np.int64], float]:
    """The walk ``cells`` with the cells it enters last collected in the order of a short
    *latency* tour, when that lowers ``score`` (the exact E[T]), and the score of the walk
    it returns.

    The *tail* is the longest run at the end of the walk's order of first visits in which
    no cell has more than one free neighbour in the run: the cells left for the end
    (:func:`defer_hop_cells`, :func:`left_for_the_end`), alone or in pairs. Each sees, by
    then, about the same small probability of its own, so the tail costs about that
    probability times the sum of the moves at which its cells are reached: the order
    minimising that sum is the minimum latency tour of the cells (Blum et al. 1994),
    approached here from the order they were left in by descent over segment reversals
    (2-opt, Lin 1965) and moves of one cell (or-opt, Or 1976), with distances through free
    cells (:func:`_latency_descent`). The walk is kept only when its exact score is strictly
    lower. On 32 x 32, 0.5 x 0.5 objects, E[T] 350.042 -> 349.833: without it the cells are
    collected in the order they were left, hopping from one side of the field to the other.
    """
    order, steps, _ = _order(cells)
    t0 = len(order)
    beside: dict[Cell, int] = {}  # cells of the tail -> their neighbours in the tail
    while t0 > 1:
        r, c = order[t0 - 1]
        near = [x for x in ((r, c + 1), (r + 1, c), (r, c - 1), (r - 1, c)) if x in beside]
        if len(near) > 1 or any(beside[x] > 0 for x in near):
            break
        beside[(r, c)] = len(near)
        for x in near:
            beside[x] += 1
        t0 -= 1
    if len(order) - t0 < 3:
        return cells, cells_score
    points = order[t0 - 1 :]
    distance = _distances(points, free)
    perm = _latency_descent(distance)
    prefix = cells[: steps[t0 - 1] + 1]
    walk = Walk(free, points[0])
    for i in perm.tolist():
        if not walk.visited[points[i]]:
            walk.transfer_to(points[i])
    trial = np.concatenate([prefix, walk.cells()[1:]])
    trial_score = scored(score, trial, cells, len(prefix))
    if trial_score < cells_score - 1e-12:
        return trial, trial_score
    return cells, cells_score


def _distances(points: list[Cell], free: NDArray[np.bool_]) -> NDArray[np.float64]:
    """``(k, k)`` moves between the ``points`` through ``free`` cells (inf between parts),
    by a breadth-first search from all of them at once, one numpy dilation a move."""
    rows = np.array([p[0] for p in points])
    cols = np.array([p[1] for p in points])
    k = len(points)
    reached = np.zeros((k, *free.shape), dtype=bool)
    reached[np.arange(k), rows, cols] = True
    out = np.full((k, k), np.inf)
    for moves in range(free.size):
        found = reached[:, rows, cols] & np.isinf(out)
        out[found] = moves
        grown = reached.copy()
        grown[:, 1:] |= reached[:, :-1]
        grown[:, :-1] |= reached[:, 1:]
        grown[:, :, 1:] |= reached[:, :, :-1]
        grown[:, :, :-1] |= reached[:, :, 1:]
        grown &= free
        if np.isfinite(out).all() or (grown == reached).all():
            break
        reached = grown
    return out


def _latency_descent(distance: NDArray[np.float64]) -> NDArray[np.int64]:
    """An order of the points ``1 .. n - 1`` from point 0 whose sum of arrival times (by a
    symmetric ``distance``, ``(n, n)``) no reversal of a segment and no move of one point
    lowers, found by descent from ``1, 2, ..., n - 1``: the best reversal while one lowers
    the sum, else the best move of a point.

    With ``f`` the order with point 0 in front and ``d_p`` the length of leg p (from
    ``f[p]`` to ``f[p + 1]``, p = 0 .. m - 1, m = n - 1), the sum is ``sum_p w_p d_p``,
    ``w_p = m - p``. Reversing ``f[i + 1 .. j]`` changes the legs ``i`` and ``j`` and moves
    each leg p between them to ``i + j - p``, its weight by ``2 p - i - j``; moving a point
    changes the legs beside where it was and where it goes, and shifts the legs between by
    one place, their weights by one. Every candidate is thus scored at once from prefix
    sums of ``d_p`` and ``p d_p``.
    """
    m = len(distance) - 1
    if m < 2:
        return np.arange(1, m + 1, dtype=np.int64)
    w = np.arange(m, -1, -1, dtype=np.float64)  # w[m] = 0: no leg after the last point
    i, j = np.triu_indices(m + 1, k=2)  # reverse f[i + 1 .. j]
    src, dst = (v.ravel() + 1 for v in np.indices((m, m)))  # f[src] goes to place dst
    later, earlier = src < dst, src > dst
    perm = np.arange(1, m + 1, dtype=np.int64)
    while True:
        f = np.concatenate([[0], perm, [0]])  # f[m + 1]: a stand-in, its legs weigh 0
        d = distance[f[:-1], f[1:]]  # d[m]: the stand-in leg
        d[m] = 0.0
        s0 = np.concatenate([[0.0], np.cumsum(d)])
        s1 = np.concatenate([[0.0], np.cumsum(np.arange(m + 1) * d)])
        reversal = (
            w[i] * (distance[f[i], f[j]] - d[i])
            + w[j] * (distance[f[i + 1], f[j + 1]] - d[j])
            + 2 * (s1[j] - s1[i + 1])
            - (i + j) * (s0[j] - s0[i + 1])
        )
        r = int(np.argmin(reversal))
        if reversal[r] < -1e-9:
            perm = np.concatenate([perm[: i[r]], perm[i[r] : j[r]][::-1], perm[j[r] :]])
            continue
        x, a, b = f[src], src, dst
        out = w[a - 1] * (distance[f[a - 1], f[a + 1]] - d[a - 1]) - w[a] * d[a]
        moving = np.where(
            later,
            out
            + (s0[b] - s0[a + 1])
            + w[b - 1] * distance[f[b], x]
            + w[b] * (distance[x, f[b + 1]] - d[b]),
            0.0,
        )
        moving = np.where(
            earlier,
            w[b - 1] * (distance[f[b - 1], x] - d[b - 1])
            + w[b] * distance[x, f[b]]
            - (s0[a - 1] - s0[b])
            - w[a - 1] * d[a - 1]
            + w[a] * (distance[f[a - 1], f[a + 1]] - d[a]),
            moving,
        )
        k = int(np.argmin(moving))
        if moving[k] >= -1e-9:
            return perm
        perm = np.insert(np.delete(perm, src[k] - 1), dst[k] - 1, perm[src[k] - 1])


class _Walked:
    """A walk, its score, its order of first visits, the step of each and whether each step
    is a first visit (:func:`_order`), where each cell stands in the order, and the walk
    rebuilt from that order (:func:`walk_through`) as far as a try needs it
    (:meth:`rebuilt_to`).

    The rebuilt walk of a walk made from another (``like``) is that one's as far as their
    orders agree (the same cells in the same order from the same start on the same mask: the
    same walk), and is rebuilt beyond that only when a try asks for more (the tries go from
    the end of the walk back, so after a try kept the next one mostly lies before it)."""

    __slots__ = (
        "_like",
        "_marks",
        "_rebuilt",
        "_same",
        "cells",
        "free",
        "new",
        "order",
        "score",
        "shared",
        "steps",
        "where",
    )

    def __init__(
        self,
        cells: NDArray[np.int64],
        score: float,
        free: NDArray[np.bool_],
        like: _Walked | None = None,
        *,
        shared: SharedTransfers | None = None,
    ) -> None:
        self.cells, self.score, self.free = cells, score, free
        self.shared: SharedTransfers | None = (
            like.shared if like is not None and shared is None else shared
        )
        """Transfers shared by the rebuilds and tries on ``free`` (its base mask), if any."""
        self.order, self.steps, self.new = _order(cells)
        self.where = {cell: q for q, cell in enumerate(self.order)}
        self._like = like
        self._same = 0
        if like is not None:
            pairs = enumerate(zip(self.order, like.order, strict=False))
            self._same = next(
                (q for q, (a, b) in pairs if a != b), min(len(self.order), len(like.order))
            )
        self._rebuilt: NDArray[np.int64] | None = None
        self._marks: list[int] = []

    def rebuilt_to(self, q: int) -> tuple[NDArray[np.int64], int]:
        """A rebuilt walk and its length after the cells ``order[:q]`` (``q >= 1``): the walk
        the rebuild of this order has walked by then is its first that many cells."""
        walked = self  # down the chain of walks kept one from another (a loop: it can be long)
        while walked._rebuilt is None and walked._like is not None and q <= walked._same:
            walked = walked._like
        rebuilt, marks = walked._whole()
        return rebuilt, marks[q - 1]

    def _whole(self) -> tuple[NDArray[np.int64], list[int]]:
        """The whole rebuilt walk (the walk itself, the same object, when they are equal) and
        its length after each cell of the order: the walks it was kept from are rebuilt first,
        the deepest first, in a loop (a budget lets the chain grow past the recursion limit)."""
        pending: list[_Walked] = []
        link: _Walked | None = self
        while link is not None and link._rebuilt is None:
            pending.append(link)
            link = link._like if link._same > 0 else None
        for walked in reversed(pending):
            walked._rebuild()
        rebuilt = self._rebuilt
        assert rebuilt is not None  # rebuilt above, or before
        return rebuilt, self._marks

    def _rebuild(self) -> None:
        """Rebuild this walk's order, from the rebuild of the walk it was kept from (already
        made) as far as their orders agree."""
        if self._rebuilt is None:
            if self._like is not None and self._same > 0:
                before, marks = self._like._whole()
                walked = before[: marks[self._same - 1]]
                rebuilt, later = _walk_through(
                    self.order[self._same :], self.free, walked, self._sharing(())
                )
                self._marks = marks[: self._same] + later
            else:
                rebuilt, self._marks = _walk_through(
                    self.order, self.free, None, self._sharing(())
                )
            self._rebuilt = self.cells if np.array_equal(rebuilt, self.cells) else rebuilt
            self._like = None  # no longer needed: let the walks before it go

    def _sharing(self, differs: Sequence[Cell]) -> tuple[SharedTransfers, Sequence[Cell]] | None:
        """The ``shared`` argument of :func:`walk_through` for a walk on ``free`` but for the
        cells ``differs``."""
        return None if self.shared is None else (self.shared, differs)


def _positions(walked: _Walked, xs: Sequence[Cell]) -> tuple[int, ...]:
    """Where the cells ``xs`` stand in the order of ``walked``."""
    return tuple(walked.where[x] for x in xs)


def _left_out(
    current: _Walked,
    qs: tuple[int, ...],
    free: NDArray[np.bool_],
    parts: int,
    score: Callable[[NDArray[np.int64]], float],
) -> _Walked:
    """The walk rebuilt without the cells at the positions ``qs`` of its order and then
    through them (see :func:`left_for_the_end`), when its score is strictly lower, else
    ``current``.

    Up to the cell before the first one left out, the walk rebuilt from the changed order is
    the walk rebuilt from the unchanged one (:meth:`_Walked.rebuilt_to`): the same cells entered in
    the same order from the same start, by transfers that this one computed on the free
    mask, where no transfer of that part enters the cells left out (checked; when one
    does, the whole walk is rebuilt on the blocked mask). The try is taken from there,
    goes on through the rest of the order on the blocked mask (:func:`walk_through`), and
    only its steps after the shared ones are scored (:func:`scored`)."""
    order = current.order
    xs = [order[q] for q in qs]
    blocked = free.copy()
    for x in xs:
        blocked[x] = False
    if _components(blocked) != parts:
        return current
    first = min(qs)
    rebuilt, shared = current.rebuilt_to(first)
    if blocked[rebuilt[:shared, 0], rebuilt[:shared, 1]].all():
        rest = [cell for q, cell in enumerate(order[first:], first) if q not in qs]
        walked = walk_through(rest, blocked, walked=rebuilt[:shared], shared=current._sharing(xs))
    else:  # the rebuilt walk enters a cell left out before its turn: rebuild it all
        rest = [cell for q, cell in enumerate(order) if q not in qs]
        walked = walk_through(rest, blocked, shared=current._sharing(xs))
        shared = 0
    tail = Walk(free, (int(walked[-1, 0]), int(walked[-1, 1])))
    if current.shared is not None:
        tail.share_transfers(current.shared)
    for x in xs:
        tail.transfer_to(x)
    trial = np.concatenate([walked, tail.cells()[1:]])
    trial_score = scored(score, trial, rebuilt, shared)
    if trial_score < current.score - 1e-12:
        return _Walked(trial, trial_score, free, current)
    return current


def scored(
    score: Callable[[NDArray[np.int64]], float],
    cells: NDArray[np.int64],
    base: NDArray[np.int64],
    shared: int,
) -> float:
    """``score(cells)``, where ``cells`` shares its first ``shared`` cells with ``base``:
    only the steps after those are computed when ``score`` is an
    :class:`~robosurvey.coverage.planners.scoring.ExpectedTime` (the same number)."""
    if isinstance(score, ExpectedTime):
        return score.changed(cells, base, shared)
    return score(cells)


def _components(free: NDArray[np.bool_]) -> int:
    """The number of 4-connected components of ``free``."""
    return len(np.unique(component_labels(free)[1]))


def _order(cells: NDArray[np.int64]) -> tuple[list[Cell], list[int], NDArray[np.bool_]]:
    """The cells of a walk in the order first entered, the step of each first entry, and
    whether each step is a first entry."""
    firsts, steps = first_visits(cells)
    new = np.zeros(len(cells), dtype=bool)
    new[steps] = True
    return [(r, c) for r, c in firsts.tolist()], steps.tolist(), new


def _common_explored_neighbour(
    w: NDArray[np.int64],
    y: NDArray[np.int64],
    free: NDArray[np.bool_],
    first_step: NDArray[np.int64],
    before: int,
) -> int | None:
    """The flat index of a free cell beside both ``w`` and ``y`` first entered before step
    ``before``, ``None`` when there is none."""
    rows, cols = free.shape
    wr, wc = int(w[0]), int(w[1])
    yr, yc = int(y[0]), int(y[1])
    if abs(wr - yr) + abs(wc - yc) != 2:
        return None
    for r, c in {(wr, yc), (yr, wc), ((wr + yr) // 2, (wc + yc) // 2)}:
        if abs(r - wr) + abs(c - wc) != 1 or abs(r - yr) + abs(c - yc) != 1:
            continue
        if 0 <= r < rows and 0 <= c < cols and free[r, c] and first_step[r * cols + c] < before:
            return int(r * cols + c)
    return None
