"""Lower bounds on the expected detection time of any walk, from the block model.

With R >= S / 2 (:mod:`robosurvey.coverage.blocks`) the object centres of a cell x fall into
*pieces*, each seen by one set T of the cells of x's 3 x 3 block (x itself always among
them). A path detects a piece at the first visit of any cell of T, so with sigma(v) the rank
of cell v in the order the path first enters the cells::

    E[T] = sum over steps of U = sum over pieces of area * min over T of sigma   (revisits
                                                                                 add more)

(``area`` in probability, the prior weight of x included). The areas follow from the block
table by Moebius inversion: ``Phi(P)`` is the total area of the pieces whose T misses P. For an
object that never spans a cell (every piece of a 0.9 x 0.4 object lies within a 2 x 2 square
of cells; a 1 x 1 object turned by 45 degrees spans 1.41 cells and has pieces seen from
opposite sides) the pieces are of three kinds:

- *own*: seen by x alone (``a0``), detected at sigma(x);
- *edge*: seen by x and one 4-neighbour y alone, detected at min(sigma(x), sigma(y)); ``b_e``
  the total of both cells' pieces on edge e;
- *square*: seen by three or four cells of a 2 x 2 square Q (or by x and a diagonal
  neighbour), detected no earlier than the first visit of Q; ``c_Q`` their total.

Charge every piece to the cell that first sees it: cell v carries ``pi_v = a0_v + lambda_v +
mu_v`` (lambda its edges to cells entered later, mu the squares it enters first), and
``E[T] >= sum_v sigma_v pi_v``. The walk bounds what each cell can carry: it enters v from a
cell seen before, so v's edge to it and the two squares on that side are not v's
(``pi_v <= hi_v``); a path entering each cell once leaves v for a cell not yet seen, so that
edge is v's (``pi_v >= lo_v``, all but the last cell), while a walk that may revisit can
leave v with nothing (``lo_v = a0_v``). Whatever the order, the first j cells carry at most
the j largest hi, at most the total minus the n - j smallest lo, and each kind at most its
total, so ``W(j)``, the probability detected by the first j cells, is below the least of
these, and ``E[T] >= sum over j of (P - W(j))`` (P the total of the three kinds).

On the open plane (far from the border) this is ``1/4 + w0/4`` cells' worth per cell for a
walk that enters each cell once, ``w0`` the width left between explored strips
(:mod:`robosurvey.coverage.strips`): the limit of strips two apart, which attain it, so no
such walk does better there (0.3408 for 0.5 x 0.5 objects, 0.2931 for 0.9 x 0.4). With
revisits the bound is lower (0.322 for 0.5 x 0.5: it ignores what a revisit costs), and it is
not known to be attained. Pieces of objects that span a cell are counted as detected at the
first step (the bound stays valid, and is loose for them).

:func:`revisit_charged_bound` charges what revisits cost: a cell entered with no unexplored
neighbour (a dead end) carries only its own pieces and forces a move through explored cells,
which detects nothing and still counts the undetected probability. It takes the least cost
over every sequence of dead ends by dynamic programming, so it is a bound for any walk and at
least ``any_walk``. On 160 x 160 cells it is 0.3270 cells' worth per cell for 0.5 x 0.5
objects (0.2796 for 0.9 x 0.4), against 0.3215 (0.2789) with revisits free and 0.3408 (0.2930)
entering each cell once: dead ends left for the end, where U is small, cost little even at two
moves each, so charging them closes 28 % of the gap between the two (5 % for 0.9 x 0.4).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.blocks import BLOCK, CENTRE, block_model
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.planners.registry import check_connected
from robosurvey.resources import check_time

__all__ = ["DetectionBound", "detection_time_bound", "piece_areas", "revisit_charged_bound"]

_STEP_SECONDS: Final = 1e-8  # seconds per cell and state (measured 4e-9 on 160 x 160)

_NEIGHBOURS: Final = tuple(b for b in range(9) if b != CENTRE)
_SIDES: Final = ((0, 1), (1, 0), (0, -1), (-1, 0))  # east, south, west, north
_SQUARES: Final = ((-1, -1), (-1, 0), (0, -1), (0, 0))  # top-left corner offset of each 2 x 2


@dataclass(frozen=True, slots=True, kw_only=True)
class DetectionBound:
    """Lower bounds on the expected detection step of walks covering a map (any start).

    Attributes
    ----------
    once
        Over paths that enter each free cell once.
    any_walk
        Over all walks (revisits allowed).
    spanning
        Probability in pieces the bound cannot place (objects that span a cell), counted as
        detected at the first step.
    """

    once: float
    any_walk: float
    spanning: float


def piece_areas(table: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(256,)`` area (fraction of a cell's object centres) of the piece seen by exactly the
    block cells of each set T besides the centre: bit ``i`` of the index is neighbour ``i``
    of the eight, in :data:`~robosurvey.coverage.blocks.BLOCK` order without the centre.

    ``Phi(P)`` of :func:`~robosurvey.coverage.blocks.uncovered_table` is the total area of the
    pieces whose T misses P, so ``g(Q) = Phi(not Q)`` sums the pieces with T inside Q, and the
    areas are its Moebius inversion over subsets.
    """
    bits = np.array([1 << b for b in _NEIGHBOURS])
    subsets = np.arange(256)
    patterns = ((subsets[:, None] >> np.arange(8)) & 1) @ bits  # 8-bit set -> 9-bit pattern
    area: NDArray[np.float64] = np.array(table[patterns[255 ^ subsets]], dtype=np.float64)
    for i in range(8):
        has = (subsets >> i) & 1 == 1
        area[has] -= area[subsets[has] ^ (1 << i)]
    area[np.abs(area) < 1e-13] = 0.0
    return area


def _kinds(area: NDArray[np.float64], free_sets: NDArray[np.int64]) -> NDArray[np.float64]:
    """``(len(free_sets), 10)`` for each set F of free neighbours (8-bit, as in
    :func:`piece_areas`), the area of a cell's pieces by kind, counting only the free cells of
    each T: own (column 0), edge pieces toward each side of :data:`_SIDES` (1-4), square
    pieces of each square of :data:`_SQUARES` (5-8) and spanning (9)."""
    offsets = [BLOCK[b] for b in _NEIGHBOURS]
    column = np.zeros(256, dtype=np.int64)  # the kind of the piece seen by the cells of a set
    for seen in range(1, 256):
        cells = [offsets[i] for i in range(8) if seen >> i & 1]
        if len(cells) == 1 and cells[0] in _SIDES:
            column[seen] = 1 + _SIDES.index(cells[0])
            continue
        fits = [
            k
            for k, (i, j) in enumerate(_SQUARES)
            if all(di in (i, i + 1) and dj in (j, j + 1) for di, dj in cells)
        ]
        column[seen] = 5 + fits[0] if fits else 9
    pieces = np.flatnonzero(area)
    out = np.zeros((len(free_sets), 10))
    for row, free in enumerate(free_sets.tolist()):
        np.add.at(out[row], column[pieces & free], area[pieces])
    return out


@dataclass(frozen=True, slots=True, kw_only=True)
class _Caps:
    """What the bounds share: the probability P the pieces hold (``total``), the spanning
    pieces, the caps ``W(j)`` (j = 1 .. n - 1) on what the first j new cells detect (for
    paths entering each cell once and for any walk), and per free cell its own pieces and
    its edge masses toward its free neighbours, smallest first (``toward``, inf where the
    neighbour is not free); ``leave`` the least of them (0 for a cell with none)."""

    total: float
    spanning: float
    once: NDArray[np.float64]
    any_walk: NDArray[np.float64]
    own: NDArray[np.float64]
    leave: NDArray[np.float64]
    toward: NDArray[np.float64]


def _caps(grid: Grid, target: Target, sensor_range: float | None) -> _Caps:
    """The pieces of every free cell by kind, and the caps of the module docstring.

    A map whose free cells are not 4-connected is refused (``check_connected``, the rule of
    the planners and the optimum): no walk covers it, so a bound on "every walk covering the
    map" would be a bound on nothing.
    """
    check_connected(grid)
    model = block_model(grid, target, sensor_range)
    free = grid.free_mask()
    rows, cols = free.shape
    weights = model.weights
    padded = np.pad(free, 1)
    pattern = np.zeros((rows, cols), dtype=np.int64)
    for i, b in enumerate(_NEIGHBOURS):
        di, dj = BLOCK[b]
        pattern |= padded[1 + di : 1 + di + rows, 1 + dj : 1 + dj + cols].astype(np.int64) << i
    free_sets, which = np.unique(pattern, return_inverse=True)
    kinds = _kinds(piece_areas(model.table), free_sets)[which.reshape(rows, cols)]
    kinds *= weights[..., None]  # (rows, cols, 10): each cell's pieces by kind

    def shifted(values: NDArray[np.float64], di: int, dj: int) -> NDArray[np.float64]:
        """``values`` at cell + (di, dj), 0 outside the grid."""
        big = np.pad(values, 1)
        return big[1 + di : 1 + di + rows, 1 + dj : 1 + dj + cols]

    # edge masses b_e seen from each cell, both cells' pieces: (rows, cols, 4)
    edges = np.stack(
        [
            kinds[..., 1 + k] + shifted(kinds[..., 1 + (k + 2) % 4], di, dj)
            for k, (di, dj) in enumerate(_SIDES)
        ],
        axis=-1,
    )
    # square masses c_Q by top-left corner, then seen from each cell: (rows, cols, 4)
    corner = np.zeros((rows + 1, cols + 1))
    for k, (i, j) in enumerate(_SQUARES):
        corner[1 + i : 1 + i + rows, 1 + j : 1 + j + cols] += kinds[..., 5 + k]
    squares = np.stack(
        [corner[1 + i : 1 + i + rows, 1 + j : 1 + j + cols] for i, j in _SQUARES], axis=-1
    )
    near = np.stack(
        [padded[1 + di : 1 + di + rows, 1 + dj : 1 + dj + cols] for di, dj in _SIDES], -1
    )
    # the squares on the side of each neighbour (those v shares with a cell entered before it)
    sharing = [
        [k for k, (i, j) in enumerate(_SQUARES) if (di in (i, i + 1) and dj in (j, j + 1))]
        for di, dj in _SIDES
    ]
    total_edges, total_squares = edges.sum(-1), squares.sum(-1)
    edge_hi = np.stack([total_edges - edges[..., d] for d in range(4)], -1)
    square_hi = np.stack([total_squares - squares[..., sharing[d]].sum(-1) for d in range(4)], -1)
    own = kinds[..., 0][free]
    lam_hi = np.where(near, edge_hi, 0.0).max(-1)[free]
    mu_hi = np.where(near, square_hi, 0.0).max(-1)[free]
    hi = np.where(near, edge_hi + square_hi, 0.0).max(-1)[free] + own
    # the start cell (entered from no cell) may carry all its edges and squares
    start_edges, start_squares = total_edges[free].max(), total_squares[free].max()
    start_all = (own + total_edges[free] + total_squares[free]).max()
    toward = np.sort(np.where(near, edges, np.inf), axis=-1)[free]
    leave = toward[:, 0].copy()
    leave[~np.isfinite(leave)] = 0.0
    edge_total, square_total = float(total_edges[free].sum() / 2), float(corner.sum())
    total = float(own.sum()) + edge_total + square_total
    spanning = float(kinds[..., 9][free].sum())
    n = int(free.sum())

    def detected(lo: NDArray[np.float64], last_bonus: float) -> NDArray[np.float64]:
        """``W(j)`` for j = 1 .. n - 1 when every cell but the last carries at least ``lo``
        (the last ``last_bonus`` less); every walk's own pieces bound it too."""
        j = np.arange(1, n)

        def top(values: NDArray[np.float64]) -> NDArray[np.float64]:
            """The sum of the j - 1 largest values, for each j."""
            return np.concatenate([[0.0], np.cumsum(np.sort(values)[::-1])])[j - 1]

        def bottom(values: NDArray[np.float64]) -> NDArray[np.float64]:
            """The sum of the n - j smallest values, for each j."""
            return np.concatenate([[0.0], np.cumsum(np.sort(values))])[n - j]

        by_kind = (
            top(own)
            + own.max()
            + np.minimum(top(lam_hi) + start_edges, edge_total)
            + np.minimum(top(mu_hi) + start_squares, square_total)
        )
        found: NDArray[np.float64] = np.minimum.reduce(
            [
                np.full(len(j), total),
                top(hi) + start_all,
                by_kind,
                total - bottom(lo) + last_bonus,
                total - bottom(own),
            ]
        )
        return found

    return _Caps(
        total=total,
        spanning=spanning,
        once=detected(own + leave, float(leave.max()) if n else 0.0),
        any_walk=detected(own, 0.0),
        own=own,
        leave=leave,
        toward=toward,
    )


def _undetected_sum(total: float, found: NDArray[np.float64]) -> float:
    """``sum over j of (P - W(j))``: the bound of a walk entering a new cell at every move."""
    return float(np.maximum(total - found, 0.0).sum())


def detection_time_bound(
    grid: Grid, target: Target, sensor_range: float | None = None
) -> DetectionBound:
    """Lower bounds on E[T] (in steps) of every walk covering ``grid`` (module docstring).

    Raises
    ------
    InputError
        The block model does not apply (R < S / 2, or the object reaches beyond a block), or
        the free cells are not 4-connected (no walk covers them; the message names the parts).

    Returns
    -------
    DetectionBound
        Both bounds in steps, for any start cell. Memory: about 300 bytes a cell (per-cell
        arrays of the pieces' kinds); time: a few numpy passes over the grid.

    Examples
    --------
    Strips two apart attain the bound far from the border, so no path entering each cell
    once is 3 % below the planner of 41bc3ef (1419.31 steps) on 64 x 64:

    >>> from robosurvey.coverage.grid import Grid, Target
    >>> bound = detection_time_bound(Grid(rows=64, cols=64, cell_size=1.0), Target(dx=0.5, dy=0.5))
    >>> round(bound.once, 2), round(bound.any_walk, 2), round(0.97 * 1419.31, 2)
    (1394.85, 1313.79, 1376.73)
    """
    caps = _caps(grid, target, sensor_range)
    return DetectionBound(
        once=_undetected_sum(caps.total, caps.once),
        any_walk=_undetected_sum(caps.total, caps.any_walk),
        spanning=caps.spanning,
    )


def _charged_sum(caps: _Caps) -> float:
    """The least cost of the entry sequences of :func:`revisit_charged_bound`: a non-dead
    end carries at least ``caps.toward[:, 0]`` beside its own pieces (inf: a cell with no
    free neighbour, which cannot be one)."""
    n = len(caps.own)
    if n < 2:
        return 0.0
    forward = np.maximum(caps.total - caps.any_walk, 0.0)  # P - W(k), k = 1 .. n - 1
    own_low = np.concatenate([[0.0], np.cumsum(np.sort(caps.own))])  # S0(r)
    extra = np.sort(caps.toward[:, 0])
    extra_low = np.concatenate([[0.0], np.cumsum(extra)])  # Delta(m)

    def g(k: int) -> NDArray[np.float64]:
        """g(k, m) for m = 0 .. n - k non-dead ends among the n - k cells still to enter."""
        values: NDArray[np.float64] = np.maximum(
            forward[k - 1], own_low[n - k] + extra_low[: n - k + 1]
        )
        return values

    cost = np.zeros(1)  # k = n: all entered (m = 0)
    after = np.zeros(1)  # g(k + 1, .), 0 at k + 1 = n
    for k in range(n - 1, 0, -1):
        here = g(k)
        best = np.full(n - k + 1, np.inf)
        best[1:] = cost  # the next cell is no dead end: m - 1 of them after it
        best[:-1] = np.minimum(best[:-1], after + cost)  # a dead end, and the revisit after it
        cost, after = here + best, here
    return float(cost.min())


def revisit_charged_bound(grid: Grid, target: Target, sensor_range: float | None = None) -> float:
    """A lower bound on E[T] (in steps) of every walk covering ``grid`` from any start, that
    charges the moves through explored cells a walk cannot avoid.

    A move onto an explored cell detects nothing new (what is detected depends only on the
    cells explored) and still adds the probability U that the object is undetected. Call a
    new cell a *dead end* if all its free 4-neighbours are explored when the walk first enters
    it: the next move is a revisit, unless it is the last new cell. A cell that is not a dead
    end has a neighbour entered after it, and the edge pieces between the two are first seen
    from it; charging every piece to the cell that first sees it (square pieces to the first
    cell of their square, as in the module docstring, which only makes detection earlier), a
    dead end carries at least ``own`` and any other cell at least ``own + leave``, ``leave``
    its least edge mass toward a free neighbour.

    *Every walk maps to a feasible point.* Number the new cells 1 .. n in the order the walk
    enters them; after cell k is entered let m be the number of non-dead ends among cells
    k + 1 .. n. Until cell k + 1 is entered, U is

    - at least ``P - W(k)``, ``W`` the any-walk caps of :func:`detection_time_bound`;
    - at least what cells k + 1 .. n carry: ``L(k, m) = S0(n - k) + Delta(m)``, S0(r) the sum
      of the r smallest ``own``, Delta(m) that of the m smallest ``leave``.

    Between cells k and k + 1 the walk makes one move, and one more if cell k is a dead end
    (k < n). So E[T] is at least the cost of its sequence of states (k, m) from (1, m_1) to
    (n, 0), each step to k + 1 costing ``g(k, m) = max(P - W(k), L(k, m))``: with m - 1
    after it if cell k + 1 is no dead end, and with m after it plus ``g(k + 1, m)`` for the
    revisit if it is (nothing for the revisit when k + 1 = n).

    *The minimum over the feasible points is the bound.* The least cost over all such
    sequences (every m_1 and every choice of dead ends) is found exactly by dynamic
    programming over k from n down to 1, all m at once: nothing is scanned or truncated, so
    it is below every walk's E[T]. Every step of every sequence costs at least ``P - W(k)``,
    so the bound is at least ``any_walk`` of :func:`detection_time_bound`. It knows
    nothing of where cells lie beyond their pieces (the caps W sort the cells by what they
    can carry), which is why it stays 6-28 % below the any-start optimum on 4 x 4 .. 5 x 5
    for objects smaller than a cell.

    The border is included through the per-cell pieces (a border cell's missing neighbours
    see nothing). Time ``O(n^2)`` for n free cells (about 0.2-0.7 s on 64 x 64), memory
    ``O(n)``.

    Raises
    ------
    InputError
        The block model does not apply, or the free cells are not 4-connected.
    ResourceError
        The map has so many free cells that the n^2 steps would take too long.

    Examples
    --------
    On 64 x 64 the bound is 2.9 % below the 3 % target for 0.5 x 0.5 objects (0.97 x
    1419.31 steps), so it does not rule that target out:

    >>> from robosurvey.coverage.grid import Grid, Target
    >>> grid = Grid(rows=64, cols=64, cell_size=1.0)
    >>> round(revisit_charged_bound(grid, Target(dx=0.5, dy=0.5)), 2)
    1336.98
    """
    n = int(grid.free_mask().sum())
    check_time(n * n * _STEP_SECONDS, "the revisit-charged bound")
    return _charged_sum(_caps(grid, target, sensor_range))
