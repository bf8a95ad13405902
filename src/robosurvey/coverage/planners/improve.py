"""The probabilistic planner's improvement step: search for a walk with a lower exact E[T].

Both ways use the exact block model (:mod:`robosurvey.coverage.blocks`, which applies when
R >= S / 2 and the object reaches at most 1.5 cells; otherwise there is no improvement step)
and the layered walk search of :mod:`robosurvey.coverage.walksearch`:

- maps of at most 64 free cells: a beam search over whole walks (the exact optimum's search,
  keeping the best ``beam`` states of each layer by cost plus lower bound), started from the
  planner's layout as the upper bound;
- larger maps: *window* search along the walk. The cells the walk first enters at positions
  ``a .. a + w - 1`` of its order are re-ordered optimally while everything before stays
  explored and everything after stays unexplored: the explored set after the window is the
  same for every order, so the rest of the walk costs the same, and the window's cost (its
  moves, plus the transfer to the next new cell) is exact. A window is replaced only when
  that cost drops. Windows slide along the walk in steps of ``w / 2``.

``E[T] = sum over moves of U``, and each window changes only its own terms, so every accepted
change lowers the exact expected detection time by the amount the search found (the tests
check it against the exact model).
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.choices import DEFAULT_BEAM, DEFAULT_BEAM_CELLS, THOROUGH_BEAM
from robosurvey.coverage.blocks import (
    BLOCK,
    BlockModel,
    block_model,
    block_model_support,
    expected_sum,
)
from robosurvey.coverage.planners.registry import PlanRequest
from robosurvey.coverage.walksearch import (
    MAX_CELLS,
    WalkProblem,
    search_walks,
    whole_map,
)

__all__ = [
    "DEFAULT_BEAM",
    "DEFAULT_BEAM_CELLS",
    "THOROUGH_BEAM",
    "WINDOW",
    "Effort",
    "default_effort",
    "first_visits",
    "improve",
]

WINDOW: Final = 10
"""New cells re-ordered by one window search."""

Cell = tuple[int, int]
_MOVES = ((0, 1), (1, 0), (0, -1), (-1, 0))


@dataclass(frozen=True, slots=True)
class Effort:
    """How hard the improvement step tries: beam widths tried in turn (small maps), passes of
    windows along the walk (large maps), and an optional wall-time budget [s]."""

    beams: tuple[int, ...]
    passes: int
    budget: float | None


def default_effort(n_free: int, budget: float | None, beam: int | None = None) -> Effort:
    """How hard to try, which does not depend on the machine unless a budget is given (so
    plans are reproducible).

    - ``beam``: :func:`beam_widths` up to ``beam``, on maps of at most 64 free cells (0: no
      search);
    - a ``budget``: wider beams (64 .. 16384), or passes of windows on larger maps, until its
      time is used up;
    - neither: the beams up to :data:`DEFAULT_BEAM` on maps of at most
      :data:`DEFAULT_BEAM_CELLS` free cells (within 1 % of the optimum on 4 x 4 .. 5 x 6,
      tenths of a second), nothing beyond (a beam of 64 on 8 x 8 takes about 0.3 s and
      gains 0.3-1 %; windows found no gain over the layouts on 16 x 16 and 32 x 32:
      ``benchmarks/planners.py``).
    """
    if beam is not None:
        return Effort(beams=beam_widths(beam), passes=0, budget=budget)
    if budget is not None:
        return Effort(beams=beam_widths(16384), passes=8, budget=budget)
    if n_free <= DEFAULT_BEAM_CELLS:
        return Effort(beams=beam_widths(DEFAULT_BEAM), passes=0, budget=None)
    return Effort(beams=(), passes=0, budget=None)


def beam_widths(beam: int) -> tuple[int, ...]:
    """The beams tried in turn up to ``beam``: 64, 256, 1024, ... (each 4x the last) below
    it, then ``beam`` itself; none for 0."""
    if beam == 0:
        return ()
    return (*(w for w in (64, 256, 1024, 4096, 16384, 65536) if w < beam), beam)


def improve(cells: NDArray[np.int64], request: PlanRequest, effort: Effort) -> NDArray[np.int64]:
    """A walk with an exact E[T] (in steps) no higher than ``cells``'s, covering the same
    cells from the same start (``request.start == "auto"`` lets small maps move the start)."""
    grid = request.grid
    if block_model_support(grid, request.target, request.sensor_range) is not None:
        return cells
    if effort.budget is not None and effort.budget <= 0:
        return cells
    if not effort.beams and not effort.passes:
        return cells
    deadline = None if effort.budget is None else time.perf_counter() + effort.budget
    model = block_model(grid, request.target, request.sensor_range)
    if grid.n_free <= MAX_CELLS and effort.beams:
        return _beam(cells, request, model, effort, deadline)
    for _ in range(effort.passes):
        cells, changed = _window_pass(cells, model, deadline)
        if not changed or (deadline is not None and time.perf_counter() > deadline):
            break
    return cells


def _beam(
    cells: NDArray[np.int64],
    request: PlanRequest,
    model: BlockModel,
    effort: Effort,
    deadline: float | None,
) -> NDArray[np.int64]:
    problem, free = whole_map(request.grid, model)
    index = {cell: i for i, cell in enumerate(map(tuple, free.tolist()))}
    starts = (
        np.arange(len(free))
        if request.start == "auto"
        else np.array([index[(int(cells[0, 0]), int(cells[0, 1]))]])
    )
    best, best_cost = cells, expected_sum(model.probabilities(cells))
    for width in effort.beams:
        began = time.perf_counter()
        result = search_walks(problem, starts, beam=width, upper_bound=best_cost)
        if result is not None and result.cost < best_cost - 1e-12:
            best, best_cost = free[result.walk], result.cost
        if deadline is not None:
            spent = time.perf_counter() - began
            if time.perf_counter() + 4 * spent > deadline:  # the next width takes ~4x
                break
    return best


def _window_pass(
    cells: NDArray[np.int64], model: BlockModel, deadline: float | None
) -> tuple[NDArray[np.int64], bool]:
    """One pass of window searches along the walk; the improved walk and whether it changed."""
    changed = False
    a = 1
    while True:
        order, first = first_visits(cells)
        if a + 1 >= len(order):
            break
        if deadline is not None and time.perf_counter() > deadline:
            break
        replacement = _window(cells, order, first, a, min(WINDOW, len(order) - a), model)
        if replacement is not None:
            cells, changed = replacement, True
        a += WINDOW // 2
    return cells, changed


def first_visits(cells: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The cells in the order first entered ``(n, 2)``, and the step of each first entry."""
    flat = cells[:, 0] * (cells[:, 1].max() + 1) + cells[:, 1]
    _, first = np.unique(flat, return_index=True)
    first = np.sort(first)
    return cells[first], first


def _window(
    cells: NDArray[np.int64],
    order: NDArray[np.int64],
    first: NDArray[np.int64],
    a: int,
    width: int,
    model: BlockModel,
) -> NDArray[np.int64] | None:
    """Re-order the new cells ``order[a : a + width]`` optimally (see the module); the new
    walk, or ``None`` when the window's order is already optimal."""
    grid = model.grid
    rows, cols = grid.shape
    free = grid.free_mask()
    explored = np.zeros(grid.shape, dtype=bool)
    explored[order[:a, 0], order[:a, 1]] = True  # before the window, the robot's cell included
    here = (int(order[a - 1, 0]), int(order[a - 1, 1]))
    window = [here] + [(int(r), int(c)) for r, c in order[a : a + width]]
    index = {cell: i for i, cell in enumerate(window)}
    n = len(window)
    # links between window cells: direct moves, or shortest paths through explored cells
    links: list[dict[int, list[Cell]]] = [{} for _ in range(n)]
    for i, cell in enumerate(window):
        for j, path in _paths_through(cell, explored, free, index, reach=2 * width + 2).items():
            if j != i and (j not in links[i] or len(path) < len(links[i][j])):
                links[i][j] = path
    k = max(1, max(len(d) for d in links))
    neighbours = np.full((n, k), n, dtype=np.int64)
    lengths = np.ones((n, k))
    slot = [0] * n
    for i in range(n):
        for j, path in links[i].items():  # i -> j: neighbours[j] lists i
            neighbours[j, slot[j]] = i
            lengths[j, slot[j]] = len(path) - 1
            slot[j] += 1
    # the cells whose object centres the window's cells can see, and their explored bits
    near = {
        (r + di, c + dj)
        for r, c in window[1:]
        for di, dj in BLOCK
        if 0 <= r + di < rows and 0 <= c + dj < cols and model.weights[r + di, c + dj] > 0
    }
    xs = sorted(near)
    xs_cells = np.full((len(xs), 9), -1, dtype=np.int64)
    xs_base = np.zeros(len(xs), dtype=np.int64)
    for m, (r, c) in enumerate(xs):
        for bit, (di, dj) in enumerate(BLOCK):
            cell = (r + di, c + dj)
            if cell in index and index[cell] > 0:
                xs_cells[m, bit] = index[cell]
            elif 0 <= cell[0] < rows and 0 <= cell[1] < cols and explored[cell]:
                xs_base[m] |= 1 << bit
    weights = np.array([model.weights[x] for x in xs])
    outside = _undetected_outside(model, explored, set(xs))
    problem = WalkProblem(
        neighbours=neighbours,
        xs_weight=weights,
        xs_cells=xs_cells,
        xs_base=xs_base,
        table=model.table,
        lengths=lengths,
        offset=outside,
    )
    after = np.zeros(grid.shape, dtype=bool)
    after[order[: a + width, 0], order[: a + width, 1]] = True
    end_step = int(first[a + width]) if a + width < len(order) else len(cells) - 1
    if a + width < len(order):
        target = (int(order[a + width, 0]), int(order[a + width, 1]))
        distance = _distances_to(target, after, free, [window[i] for i in range(n)])
        u_after = float(problem.undetected(np.array([(1 << n) - 1], dtype=np.uint64))[0])
        terminal = u_after * distance
    else:
        terminal = np.zeros(n)
    start_step = int(first[a - 1])
    current = _segment_cost(cells[start_step : end_step + 1], model, explored, here)
    result = search_walks(
        problem, np.array([0]), upper_bound=current * (1 - 1e-9), terminal=terminal
    )
    if result is None or result.cost >= current - 1e-12:
        return None
    # the new segment: window walk with links expanded, then to the next new cell
    segment: list[Cell] = [here]
    for i, j in zip(result.walk[:-1].tolist(), result.walk[1:].tolist(), strict=True):
        segment += links[i][j][1:]
    if a + width < len(order):
        segment += _path_through(segment[-1], target, after, free)[1:-1]
        tail = cells[end_step:]
    else:
        tail = cells[:0]
    new = np.array(segment, dtype=np.int64)
    return np.concatenate([cells[:start_step], new, tail])


def _paths_through(
    start: Cell,
    explored: NDArray[np.bool_],
    free: NDArray[np.bool_],
    index: dict[Cell, int],
    *,
    reach: int,
) -> dict[int, list[Cell]]:
    """Shortest paths from ``start`` to each window cell passing only through explored cells
    (at most ``reach`` moves): breadth-first from ``start``."""
    rows, cols = free.shape
    parent = {start: start}
    depth = {start: 0}
    queue = deque([start])
    out: dict[int, list[Cell]] = {}
    while queue:
        cell = queue.popleft()
        if depth[cell] >= reach:
            continue
        r, c = cell
        for dr, dc in _MOVES:
            nxt = (r + dr, c + dc)
            if nxt in parent or not (0 <= nxt[0] < rows and 0 <= nxt[1] < cols):
                continue
            if not free[nxt]:
                continue
            if nxt in index:
                parent[nxt] = cell
                path = [nxt]
                while path[-1] != start:
                    path.append(parent[path[-1]])
                out[index[nxt]] = path[::-1]
                continue  # a window cell is entered, not passed through
            if explored[nxt]:
                parent[nxt] = cell
                depth[nxt] = depth[cell] + 1
                queue.append(nxt)
    return out


def _path_through(
    start: Cell, target: Cell, explored: NDArray[np.bool_], free: NDArray[np.bool_]
) -> list[Cell]:
    """A shortest path from ``start`` to ``target`` through explored cells."""
    rows, cols = free.shape
    parent = {start: start}
    queue = deque([start])
    while queue:
        cell = queue.popleft()
        if cell == target:
            break
        r, c = cell
        for dr, dc in _MOVES:
            nxt = (r + dr, c + dc)
            inside = 0 <= nxt[0] < rows and 0 <= nxt[1] < cols
            if inside and nxt not in parent and (explored[nxt] or nxt == target):
                parent[nxt] = cell
                queue.append(nxt)
    path = [target]
    while path[-1] != start:
        path.append(parent[path[-1]])
    return path[::-1]


def _distances_to(
    target: Cell, explored: NDArray[np.bool_], free: NDArray[np.bool_], cells: list[Cell]
) -> NDArray[np.float64]:
    """Moves from each of ``cells`` to ``target`` through explored cells."""
    rows, cols = free.shape
    depth = {target: 0}
    queue = deque([target])
    wanted = set(cells)
    while queue and not wanted <= depth.keys():
        cell = queue.popleft()
        r, c = cell
        for dr, dc in _MOVES:
            nxt = (r + dr, c + dc)
            inside = 0 <= nxt[0] < rows and 0 <= nxt[1] < cols
            if inside and nxt not in depth and explored[nxt]:
                depth[nxt] = depth[cell] + 1
                queue.append(nxt)
    return np.array([depth.get(cell, np.inf) for cell in cells], dtype=np.float64)


def _undetected_outside(model: BlockModel, explored: NDArray[np.bool_], xs: set[Cell]) -> float:
    """Undetected probability of the cells not in ``xs`` while ``explored`` is explored
    (constant during the window: no window cell is in their blocks)."""
    rows, cols = explored.shape
    padded = np.pad(explored, 1)
    pattern = np.zeros(explored.shape, dtype=np.int64)
    for bit, (di, dj) in enumerate(BLOCK):
        pattern |= padded[1 + di : 1 + di + rows, 1 + dj : 1 + dj + cols].astype(np.int64) << bit
    phi = model.table[pattern] * model.weights
    if xs:
        rr, cc = zip(*xs, strict=True)
        phi[list(rr), list(cc)] = 0.0
    return float(phi.sum())


def _segment_cost(
    segment: NDArray[np.int64], model: BlockModel, explored: NDArray[np.bool_], here: Cell
) -> float:
    """Sum of U before each move of ``segment`` (which starts at ``here``), with ``explored``
    explored before it."""
    seen = explored.copy()
    total = 0.0
    undetected = _undetected_all(model, seen)
    for r, c in segment[1:].tolist():
        total += undetected
        if not seen[r, c]:
            seen[r, c] = True
            undetected = _undetected_all(model, seen)
    return total


def _undetected_all(model: BlockModel, explored: NDArray[np.bool_]) -> float:
    return _undetected_outside(model, explored, set())
