"""Search over walks by (explored set, position): exact with bounds, or as a beam.

With R >= S / 2 the probability of still searching before a move depends only on the set S of
cells explored so far (:mod:`robosurvey.coverage.blocks`), so a walk's expected detection
time ``sum_k U(S_k)`` is the cost of a path through states ``(S, c)``, c the robot's cell:

- a move to a cell of S costs U(S) and keeps S;
- a move to a new cell c' (a 4-neighbour of c) costs U(S) and leads to ``(S + {c'}, c')``.

States are searched layer by layer, ``|S| = 1, 2, ..., n``. In each layer the moves inside S
are relaxed first (``W(S, p) = min over q of W(S, q) + U(S) d_S(q, p)``, d_S the shortest
path through S, found by iterating over 4-neighbours until nothing changes), then every
frontier cell of every state gives a state of the next layer, keeping the cheapest per
``(S', c')``. ``revisits=False`` drops the relaxation: the walk enters each cell once (a
Hamiltonian path of the free cells), its position always the last cell entered.

Bounds make the exact search small. A state is dropped when its cost so far plus a lower
bound on the rest exceeds an upper bound (a planner's walk). The lower bound: the remaining
``m`` cells need ``m`` more moves at least, and after j of them the detected probability has
grown by at most the j largest current marginal gains (the detected probability is a coverage
function, hence submodular: a cell's gain can only shrink as S grows), so the rest costs at
least ``sum over j < m of max(0, U(S) - top_j)``. With ``beam=B`` only the B states with the
lowest (cost + bound) survive each layer: a heuristic, used by the probabilistic planner.

Cells are numbered ``0 .. n-1`` (at most 64); sets are ``uint64`` masks. Memory: the states
of each layer (8 bytes of mask plus one byte per cell for the back-pointer) and, for the
layer being expanded, about ``24 n`` bytes per state.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.blocks import BLOCK, BlockModel
from robosurvey.coverage.grid import Grid
from robosurvey.errors import ResourceError

__all__ = ["MAX_CELLS", "SearchResult", "WalkProblem", "expand_order", "search_walks", "whole_map"]

MAX_CELLS: Final = 64
"""Cells a search can hold (one bit each in a ``uint64``)."""

_EPS = 1e-12


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class WalkProblem:
    """The cells of a walk search and what they are worth.

    Attributes
    ----------
    neighbours
        ``(n, 4)`` the 4-neighbours of each cell by index, ``n`` where there is none.
    xs_weight
        ``(m,)`` prior weight of each cell whose object centres count (usually every free
        cell; ``m`` may differ from ``n``).
    xs_cells
        ``(m, 9)`` for each of those, the index of each cell of its 3 x 3 block
        (:data:`~robosurvey.coverage.blocks.BLOCK` order), -1 for cells never explored.
    xs_base
        ``(m,)`` pattern bits already explored before the search (0 for a whole-walk search).
    table
        ``(512,)`` :func:`~robosurvey.coverage.blocks.uncovered_table`.
    lengths
        ``(n, 4)`` moves from ``neighbours[p, k]`` to p (1 for 4-neighbours; more for a path
        through cells explored before the search); ``None`` for all 1.
    offset
        Undetected probability of the cells not counted, added to U(S).
    """

    neighbours: NDArray[np.int64]
    xs_weight: NDArray[np.float64]
    xs_cells: NDArray[np.int64]
    xs_base: NDArray[np.int64]
    table: NDArray[np.float64]
    lengths: NDArray[np.float64] | None = None
    offset: float = 0.0

    @property
    def n(self) -> int:
        """Number of cells."""
        return len(self.neighbours)

    def undetected(self, masks: NDArray[np.uint64]) -> NDArray[np.float64]:
        """``(N,)`` U(S) of each set (``(N,)`` masks)."""
        return self.patterns_values(self.patterns(masks))[1]

    def patterns(self, masks: NDArray[np.uint64]) -> NDArray[np.int64]:
        """``(N, m)`` block pattern of each counted cell for each set."""
        out = np.repeat(self.xs_base[None, :], len(masks), axis=0)
        for bit in range(9):
            idx = self.xs_cells[:, bit]
            has = idx >= 0
            if not has.any():
                continue
            shifts = idx[has].astype(np.uint64)
            present = (masks[:, None] >> shifts[None, :]) & np.uint64(1)
            out[:, has] |= present.astype(np.int64) << bit
        return out

    def patterns_values(
        self, patterns: NDArray[np.int64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Phi of each pattern ``(N, m)`` and U(S) ``(N,)``."""
        phi = self.table[patterns]
        return phi, phi @ self.xs_weight + self.offset

    def additions(self) -> NDArray[np.int64]:
        """``(n, m)`` the pattern bits that exploring each cell sets in each counted cell."""
        out = np.zeros((self.n, len(self.xs_weight)), dtype=np.int64)
        for bit in range(9):
            idx = self.xs_cells[:, bit]
            rows = np.flatnonzero(idx >= 0)
            out[idx[rows], rows] |= 1 << bit
        return out


def whole_map(grid: Grid, model: BlockModel) -> tuple[WalkProblem, NDArray[np.int64]]:
    """The search over walks of a whole map (every free cell, nothing explored before), and
    its free cells ``(n, 2)`` in index order (row by row)."""
    free = grid.free_mask()
    cells = np.argwhere(free)
    index = np.full(grid.shape, -1, dtype=np.int64)
    index[cells[:, 0], cells[:, 1]] = np.arange(len(cells))
    padded = np.pad(index, 1, constant_values=-1)
    n = len(cells)
    neighbours = np.full((n, 4), n, dtype=np.int64)
    for k, (dr, dc) in enumerate(((0, 1), (1, 0), (0, -1), (-1, 0))):
        near = padded[cells[:, 0] + 1 + dr, cells[:, 1] + 1 + dc]
        neighbours[:, k] = np.where(near >= 0, near, n)
    block = np.stack(
        [padded[cells[:, 0] + 1 + di, cells[:, 1] + 1 + dj] for di, dj in BLOCK], axis=1
    )
    weight = model.weights[cells[:, 0], cells[:, 1]]
    counted = weight > 0
    problem = WalkProblem(
        neighbours=neighbours,
        xs_weight=weight[counted],
        xs_cells=block[counted],
        xs_base=np.zeros(int(counted.sum()), dtype=np.int64),
        table=model.table,
    )
    return problem, cells


@dataclass(frozen=True, slots=True, kw_only=True)
class SearchResult:
    """The best walk found.

    Attributes
    ----------
    cost
        ``sum over moves of U`` before each move, plus the final cost of its end cell.
    order
        ``(n,)`` the cells in the order they are first entered.
    walk
        ``(K,)`` every cell of the walk (revisits included), by index.
    states
        States kept over all layers (a measure of the work).
    exact
        True when no bound cut a state that could be optimal (no beam).
    """

    cost: float
    order: NDArray[np.int64]
    walk: NDArray[np.int64]
    states: int
    exact: bool


def search_walks(
    problem: WalkProblem,
    starts: NDArray[np.int64],
    *,
    revisits: bool = True,
    upper_bound: float = np.inf,
    beam: int | None = None,
    max_states: int | None = None,
    terminal: NDArray[np.float64] | None = None,
) -> SearchResult | None:
    """Cheapest walk from any of ``starts`` that visits every cell (``None`` when no walk
    within ``upper_bound`` exists, or none without revisits).

    Parameters
    ----------
    problem
        The cells and the table.
    starts
        Cell indices the walk may start from.
    revisits
        Allow moves through visited cells; else every move enters a new cell.
    upper_bound
        Cost of a known walk: states that cannot beat it are dropped (exact search).
    beam
        Keep only this many states per layer (heuristic search).
    max_states
        Refuse (:class:`~robosurvey.errors.ResourceError`) when a layer holds more states.
    terminal
        ``(n,)`` cost added when the walk ends in each cell (none by default).
    """
    n = problem.n
    if n > MAX_CELLS:
        raise ValueError(f"a walk search holds at most {MAX_CELLS} cells, got {n}")
    bits = np.uint64(1) << np.arange(n, dtype=np.uint64)
    nb = problem.neighbours
    lengths = np.ones(nb.shape) if problem.lengths is None else problem.lengths
    add = problem.additions()
    starts = np.unique(np.asarray(starts, dtype=np.int64))
    masks = bits[starts]
    if len(starts) == 0:
        return None
    arrival = np.full((len(starts), n), np.inf)
    arrival[np.arange(len(starts)), starts] = 0.0
    if n == 1:
        return SearchResult(cost=0.0, order=starts[:1], walk=starts[:1], states=1, exact=True)
    patterns = problem.patterns(masks)
    history: list[tuple[NDArray[np.uint64], NDArray[np.int8]]] = []
    layout = _gain_layout(problem)
    bound = upper_bound * (1 + _EPS) + _EPS
    total = 0
    for layer in range(1, n):
        undetected = problem.patterns_values(patterns)[1]
        if beam is not None and len(masks) > 4 * beam:  # a cheap first cut, then the bound
            rough = arrival.min(axis=1) + _rough_bounds(undetected, layout[4], n - layer)
            chosen = np.argpartition(rough, 4 * beam)[: 4 * beam]
            masks, arrival, patterns = masks[chosen], arrival[chosen], patterns[chosen]
            undetected = undetected[chosen]
        in_set = (masks[:, None] & bits[None, :]) != 0
        rest = _lower_bounds(problem, patterns, undetected, in_set, layout, n - layer)
        arrival = np.where(arrival + rest[:, None] <= bound, arrival, np.inf)
        keep = np.isfinite(arrival).any(axis=1)
        if beam is not None and keep.sum() > beam:
            score = np.where(keep, arrival.min(axis=1) + rest, np.inf)
            chosen = np.argpartition(score, beam)[:beam]
            keep = np.zeros(len(keep), dtype=bool)
            keep[chosen] = True
        masks, arrival, patterns = masks[keep], arrival[keep], patterns[keep]
        undetected, in_set = undetected[keep], in_set[keep]
        total += len(masks)
        if len(masks) == 0:
            return None
        if max_states is not None and len(masks) > max_states:
            raise ResourceError(
                f"the walk search holds {len(masks)} states in layer {layer} of {n}, more than "
                f"the {max_states} that fit in memory"
            )
        if revisits:
            value, source = _relax(arrival, undetected, in_set, nb, lengths)
        else:
            value = arrival
            source = np.where(np.isfinite(arrival), np.arange(n)[None, :], -1).astype(np.int8)
        # entering each frontier cell c' from its cheapest neighbour in S
        padded = np.concatenate([value, np.full((len(value), 1), np.inf)], axis=1)
        padded_source = np.concatenate([source, np.full((len(value), 1), -1, np.int8)], axis=1)
        enter = np.full((len(value), n), np.inf)
        enter_source = np.full((len(value), n), -1, dtype=np.int8)
        for k in range(nb.shape[1]):
            # without revisits finite only at the walk's own cell
            cand = padded[:, nb[:, k]] + undetected[:, None] * lengths[None, :, k]
            better = cand < enter
            enter = np.where(better, cand, enter)
            enter_source = np.where(better, padded_source[:, nb[:, k]], enter_source)
        enter[in_set] = np.inf
        state, cell = np.nonzero(np.isfinite(enter))
        if len(state) == 0:
            return None
        keys = masks[state] | bits[cell]
        values = enter[state, cell]
        order = np.lexsort((values, cell, keys))
        keys, cell, values, state = keys[order], cell[order], values[order], state[order]
        first = np.ones(len(keys), dtype=bool)
        first[1:] = (keys[1:] != keys[:-1]) | (cell[1:] != cell[:-1])
        keys, cell, values, state = keys[first], cell[first], values[first], state[first]
        new_masks, first_entry, set_of_entry = np.unique(
            keys, return_index=True, return_inverse=True
        )
        arrival = np.full((len(new_masks), n), np.inf)
        arrival[set_of_entry, cell] = values
        back = np.full((len(new_masks), n), -1, dtype=np.int8)
        back[set_of_entry, cell] = enter_source[state, cell]
        # each new set's patterns from one of its parents
        patterns = patterns[state[first_entry]] | add[cell[first_entry]]
        history.append((new_masks, back))
        masks = new_masks
    total += len(masks)
    final = arrival[0] if terminal is None else arrival[0] + terminal
    end = int(np.argmin(final))
    cost = float(final[end])
    if not np.isfinite(cost):
        return None
    order = _backtrack(history, int(masks[0]), end)
    return SearchResult(
        cost=cost,
        order=order,
        walk=expand_order(order, nb, lengths) if revisits else order,
        states=total,
        exact=beam is None,
    )


def _relax(
    arrival: NDArray[np.float64],
    undetected: NDArray[np.float64],
    in_set: NDArray[np.bool_],
    nb: NDArray[np.int64],
    lengths: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    """Cheapest cost at every cell of S, moving inside S at U(S) a move, and the arrival
    cell each comes from; rows are relaxed until none changes."""
    n = arrival.shape[1]
    value = arrival.copy()
    source = np.where(np.isfinite(arrival), np.arange(n)[None, :], -1).astype(np.int8)
    active = np.arange(len(value))
    while len(active):
        v = np.concatenate([value[active], np.full((len(active), 1), np.inf)], axis=1)
        src = np.concatenate([source[active], np.full((len(active), 1), -1, np.int8)], axis=1)
        best, best_src = value[active], source[active]
        changed = np.zeros(len(active), dtype=bool)
        step = undetected[active, None]
        for k in range(nb.shape[1]):
            cand = v[:, nb[:, k]] + step * lengths[None, :, k]
            better = (cand < best) & in_set[active]
            if better.any():
                best = np.where(better, cand, best)
                best_src = np.where(better, src[:, nb[:, k]], best_src)
                changed |= better.any(axis=1)
        value[active], source[active] = best, best_src
        active = active[changed]
    return value, source


_Layout = tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], float]


def _gain_layout(problem: WalkProblem) -> _Layout:
    """What the marginal gains need: for every (counted cell x, bit) whose block cell exists,
    x and the flat index of its bit's drop table, sorted by that block cell; where each cell's
    run of entries starts and which cells have one; and the largest gain any cell can have."""
    xs, bit = np.nonzero(problem.xs_cells >= 0)
    cell = problem.xs_cells[xs, bit]
    order = np.argsort(cell, kind="stable")
    xs, bit, cell = xs[order], bit[order], cell[order]
    cells, starts = np.unique(cell, return_index=True)
    patterns = np.arange(512)
    drops = np.stack([problem.table - problem.table[patterns | (1 << b)] for b in range(9)])
    weight = problem.xs_weight[xs] * drops.max(axis=1)[bit]
    largest = float(np.add.reduceat(weight, starts).max()) if len(starts) else 0.0
    return xs, bit * 512, starts, cells, largest


_BOUND_CHUNK = 1 << 14  # states bounded at once


def _drop_tables(table: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(9 * 512,)``: for bit b and pattern P, ``Phi(P) - Phi(P | 1 << b)`` at ``b * 512 + P``."""
    patterns = np.arange(512)
    return np.concatenate([table - table[patterns | (1 << b)] for b in range(9)])


def _rough_bounds(
    undetected: NDArray[np.float64], largest: float, remaining: int
) -> NDArray[np.float64]:
    """A weaker, cheaper lower bound: every remaining move gains at most ``largest``."""
    if largest <= 0:
        return undetected * remaining
    moves = np.minimum(remaining, np.floor(undetected / largest) + 1)
    out: NDArray[np.float64] = moves * undetected - largest * moves * (moves - 1) / 2
    return out


def _lower_bounds(
    problem: WalkProblem,
    patterns: NDArray[np.int64],
    undetected: NDArray[np.float64],
    in_set: NDArray[np.bool_],
    layout: _Layout,
    remaining: int,
) -> NDArray[np.float64]:
    """A lower bound on the cost of visiting the ``remaining`` cells (see the module)."""
    xs, table_offset, starts, cells, _ = layout
    drops = _drop_tables(problem.table)
    weight = problem.xs_weight[xs]
    out = np.empty(len(patterns))
    for i in range(0, len(patterns), _BOUND_CHUNK):
        part = slice(i, i + _BOUND_CHUNK)
        drop = drops[patterns[part][:, xs] + table_offset[None, :]]
        gains = np.zeros(in_set[part].shape)
        gains[:, cells] = np.add.reduceat(drop * weight[None, :], starts, axis=1)
        gains[in_set[part]] = 0.0
        top = -np.sort(-gains, axis=1)[:, : max(remaining - 1, 0)]
        reached = np.concatenate([np.zeros((len(gains), 1)), np.cumsum(top, axis=1)], axis=1)
        out[part] = np.clip(undetected[part, None] - reached, 0.0, None).sum(axis=1)
    return out


def _backtrack(
    history: list[tuple[NDArray[np.uint64], NDArray[np.int8]]], mask: int, end: int
) -> NDArray[np.int64]:
    """The order in which the best walk enters the cells, from the stored back-pointers."""
    order = [end]
    cell = end
    for masks, back in reversed(history):
        i = int(np.searchsorted(masks, np.uint64(mask)))
        previous = int(back[i, cell])
        mask &= ~(1 << cell)
        cell = previous
        order.append(cell)
    return np.array(order[::-1], dtype=np.int64)


def expand_order(
    order: NDArray[np.int64], nb: NDArray[np.int64], lengths: NDArray[np.float64] | None = None
) -> NDArray[np.int64]:
    """The walk (cell indices) that enters cells in ``order``, each reached by a shortest
    path (by ``lengths``) through the cells entered before it; a step of the result may be a
    link of length > 1, which the caller expands."""
    n = len(nb)
    lengths = np.ones(nb.shape) if lengths is None else lengths
    # links from each cell: (to, length), the reverse of nb (nb[p] lists who moves into p)
    links: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    for p in range(n):
        for k in range(nb.shape[1]):
            q = int(nb[p, k])
            if q < n:
                links[q].append((p, float(lengths[p, k])))
    seen = np.zeros(n, dtype=bool)
    walk = [int(order[0])]
    seen[order[0]] = True
    for target in order[1:].tolist():
        source = walk[-1]
        best = {source: 0.0}
        parent = {source: source}
        queue = [(0.0, source)]
        while queue:
            d, cell = heapq.heappop(queue)
            if cell == target:
                break
            if d > best[cell]:
                continue
            for nxt, length in links[cell]:
                if (seen[nxt] or nxt == target) and d + length < best.get(nxt, np.inf):
                    best[nxt] = d + length
                    parent[nxt] = cell
                    heapq.heappush(queue, (d + length, nxt))
        path = [target]
        while path[-1] != source:
            path.append(parent[path[-1]])
        walk += path[-2::-1]
        seen[target] = True
    return np.array(walk, dtype=np.int64)
