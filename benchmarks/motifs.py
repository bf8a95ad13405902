"""Walk motifs that revisit cells, against strips two apart, far from any border (issue 10:
can the 64 x 64 targets for 0.5 x 0.5 and 0.9 x 0.4 objects be reached?).

No path entering each cell once reaches them (``coverage/bounds.py``: its bound is 1394.85 /
1199.02 steps on 64 x 64 against targets of 1376.73 / 1190.67); strips two apart attain that
bound far from the border (0.3408 / 0.2931 cells' worth per cell). A walk reaches the targets
only if it beats strips by about 1.3 % (0.7 % for 0.9 x 0.4) per cell in the interior. This
script builds walks that revisit on a torus (every cell as far from a border as a cell can
be) and scores them exactly:

- ``torus_steps``: E[T] of a walk on a torus by the block model (``coverage/blocks.py``: U
  depends on the explored set only), one pattern update per new cell. It is checked against
  the walk search (``coverage/walksearch.py``), which scores the same walks independently;
- the motifs: strips two apart (the reference), three apart, with teeth into the row between
  during the first phase (a tooth entered from the strip carries three edges and two squares,
  and costs a move back), with every k-th cell of the rows between left for the end (isolated
  cells, a revisit each), with a detour round a gap every k cells (the gap left for the end),
  and staircases (the cells with ``(r + 2c) % 3 != 0``, two thirds of the cells, each entered
  with three unexplored neighbours) with the holes between them last;
- the walk search's beam (``search_walks(beam=...)``) on small tori (4 x 6 .. 4 x 16, 6 x 8,
  8 x 8), over all walks (it revisits where that pays), against the reference: a search not
  held to a motif. On 4 x C bands its gain over the reference stays about the same number of
  steps as C grows: a gain once per field (the start, where the walk closes on itself), not
  one per cell.

- exact optima on bands 3 and 4 cells wide with a border (corner start), over all walks and
  over paths entering each cell once: there revisits gain about the same fraction (3-6 % on
  3 x C, 4-9 % on 4 x C) whatever the length, so a gain per cell of band, of the border and
  of how a band this narrow can be swept (a path cannot come back along both sides), not of
  the interior.

The reference is strips two apart stopping one cell short, the last column the way back
(:func:`way_back`, as the small grids' optima use the border ring); strips that run the whole
way round close on themselves at their last cell, which costs about 1 % on 48 x 48.

Each motif's first visits are given as an order; each cell is joined to the next by a
shortest path through explored cells (through unexplored ones, exploring them, only when no
such path exists: the joins of strips). A row's ratio is the motif's E[T] over that of strips
on the same torus; its target (at most 0.987, 0.993 for 0.9 x 0.4) is what the 64 x 64 target
needs in the interior.

Run: ``nice -n 19 .venv/bin/python benchmarks/motifs.py`` (a few minutes on the loaded machine).
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Callable

import numpy as np

from _bench import Row, Target, main
from planners import BEFORE, torus_problem
from robosurvey.coverage.blocks import BLOCK, block_model
from robosurvey.coverage.bounds import detection_time_bound
from robosurvey.coverage.grid import Grid
from robosurvey.coverage.grid import Target as ObjectSize
from robosurvey.coverage.optimum import optimum
from robosurvey.coverage.walksearch import search_walks

Cell = tuple[int, int]
SIDES = ((0, 1), (1, 0), (0, -1), (-1, 0))
SIDE = 48
"""Rows and columns of the torus the motifs are built on (2304 cells)."""
BEAM_TORI, BEAM = ((4, 6), (4, 8), (4, 12), (4, 16), (6, 8), (8, 8)), 500
OBJECTS = ((0.5, 0.5), (0.9, 0.4))


def needed(dx: float, dy: float) -> float:
    """E[T] the 64 x 64 target allows over the bound of paths entering each cell once there
    (attained by strips far from the border): the ratio a motif must reach in the interior."""
    grid, target = Grid(rows=64, cols=64, cell_size=1.0), ObjectSize(dx=dx, dy=dy)
    return 0.97 * BEFORE[64, dx, dy] / detection_time_bound(grid, target).once


def torus_steps(walk: list[Cell], rows: int, cols: int, target: ObjectSize) -> float:
    """E[T] in steps (``sum over moves of U before the move``) of a walk on a ``rows x cols``
    torus with a uniform prior and R = S / 2: exploring cell v sets bit b of the block
    pattern of cell ``v - BLOCK[b]`` and changes U by that cell's weight times the change in
    its uncovered fraction."""
    table = block_model(Grid(rows=3, cols=3, cell_size=1.0), target).table
    pattern = np.zeros((rows, cols), dtype=np.int64)
    seen = np.zeros((rows, cols), dtype=bool)
    weight, undetected, total = 1.0 / (rows * cols), 1.0, 0.0
    for k, (r, c) in enumerate(walk):
        if k:
            a, b = walk[k - 1]
            if ((r - a) % rows, (c - b) % cols) not in {
                (1, 0),
                (rows - 1, 0),
                (0, 1),
                (0, cols - 1),
            }:
                raise ValueError(f"move {k} from {(a, b)} to {(r, c)} is not to a 4-neighbour")
            total += undetected
        if seen[r, c]:
            continue
        seen[r, c] = True
        for bit, (di, dj) in enumerate(BLOCK):
            x = ((r - di) % rows, (c - dj) % cols)
            old = int(pattern[x])
            pattern[x] = old | 1 << bit
            undetected += weight * (table[old | 1 << bit] - table[old])
    if not seen.all():
        raise ValueError(f"the walk leaves {int((~seen).sum())} cells unexplored")
    return total


def joined(order: list[Cell], rows: int, cols: int) -> list[Cell]:
    """A walk first entering the cells in ``order`` (cells already explored are skipped),
    each joined to the next by a shortest path through explored cells; through any cells
    (exploring them) when none exists."""
    seen = np.zeros((rows, cols), dtype=bool)
    walk = [order[0]]
    seen[order[0]] = True
    for goal in order[1:]:
        goal = (goal[0] % rows, goal[1] % cols)
        if seen[goal]:
            continue
        for through_any in (False, True):
            came: dict[Cell, Cell | None] = {walk[-1]: None}
            queue, end = deque([walk[-1]]), None
            while queue and end is None:
                x = queue.popleft()
                for di, dj in SIDES:
                    y = ((x[0] + di) % rows, (x[1] + dj) % cols)
                    if y == goal:
                        end = x
                        break
                    if y not in came and (seen[y] or through_any):
                        came[y] = x
                        queue.append(y)
            if end is not None:
                break
        assert end is not None
        way: list[Cell] = []
        at: Cell | None = end
        while at is not None and at != walk[-1]:
            way.append(at)
            at = came[at]
        for y in [*reversed(way), goal]:
            walk.append(y)
            seen[y] = True
    return walk


def strips(
    rows: int, cols: int, *, spacing: int = 2, teeth: int = 0, last_every: int = 0
) -> list[Cell]:
    """Rows 0, spacing, 2 spacing, ... as strips in a snake, then the rows between (last row
    first, in a snake). ``teeth``: after every ``teeth``-th cell of a strip, the cell below it
    (a tooth, and a move back); ``last_every``: every ``last_every``-th cell of the rows
    between is left for the end (then taken column by column)."""
    order: list[Cell] = []
    on = list(range(0, rows, spacing))
    for n, r in enumerate(on):
        for j in range(cols) if n % 2 == 0 else range(cols - 1, -1, -1):
            order.append((r, j))
            if teeth and j % teeth == 0:
                order.append((r + 1, j))
    late: list[Cell] = []
    reverse = order[-1][1] != 0
    for n, r in enumerate(r for r in reversed(range(rows)) if r not in on):
        cols_in = range(cols - 1, -1, -1) if (n % 2 == 0) == reverse else range(cols)
        for j in cols_in:
            (late if last_every and j % last_every == 0 else order).append((r, j))
    return order + sorted(late, key=lambda x: (x[1], x[0]))


def way_back(rows: int, cols: int) -> list[Cell]:
    """Strips two apart (even ``rows``) stopping one cell short of the last column, in a snake;
    then the last column, all of it, as the way back (the torus's counterpart of the border
    ring of the small grids' optima); then the rows between, nearest first. It avoids the
    strip closing on itself at its last cell, so it is the reference the motifs are held to."""
    order: list[Cell] = []
    for n, r in enumerate(range(0, rows, 2)):
        order += [(r, j) for j in (range(cols - 1) if n % 2 == 0 else range(cols - 2, -1, -1))]
    last = order[-1][0]
    order += [((last + i) % rows, cols - 1) for i in range(rows)]
    between = sorted((r for r in range(rows) if r % 2), key=lambda r: (r - last) % rows)
    for n, r in enumerate(between):
        order += [(r, j) for j in (range(cols - 2, -1, -1) if n % 2 == 0 else range(cols - 1))]
    return order


def detours(rows: int, cols: int, every: int) -> list[Cell]:
    """Strips two apart, each stepping round a gap every ``every`` cells through the row below
    (three cells of it), then the rows between, the gaps last."""
    order: list[Cell] = []
    gaps: list[Cell] = []
    for n, r in enumerate(range(0, rows, 2)):
        cols_in = list(range(cols)) if n % 2 == 0 else list(range(cols - 1, -1, -1))
        i = 0
        while i < len(cols_in):
            if i % every == every // 2 and 0 < i < len(cols_in) - 1:
                before, gap, after = cols_in[i - 1 : i + 2]
                order += [(r + 1, before), (r + 1, gap), (r + 1, after), (r, after)]
                gaps.append((r, gap))
                i += 2
                continue
            order.append((r, cols_in[i]))
            i += 1
    for n, r in enumerate(r for r in reversed(range(rows)) if r % 2):
        order += [(r, j) for j in (range(cols) if n % 2 else range(cols - 1, -1, -1))]
    return order + sorted(gaps, key=lambda x: (x[1], x[0]))


def staircases(rows: int, cols: int) -> list[Cell]:
    """The cells with ``(r + 2c) % 3 != 0`` (they form staircases: each has two such
    neighbours, so each is entered with three unexplored ones), staircase by staircase, then
    the holes (every neighbour of a hole is on a staircase) column by column."""
    if rows % 3 or cols % 3:
        raise ValueError(f"staircases need sides that are multiples of 3, got {rows} x {cols}")
    on = {(r, c) for r in range(rows) for c in range(cols) if (r + 2 * c) % 3}
    order: list[Cell] = []
    for start in sorted(on):
        x: Cell | None = start
        while x is not None and x in on:
            on.discard(x)
            order.append(x)
            nxt = [((x[0] + di) % rows, (x[1] + dj) % cols) for di, dj in SIDES]
            x = next((y for y in nxt if y in on), None)
    holes = [(r, c) for r in range(rows) for c in range(cols) if (r + 2 * c) % 3 == 0]
    return order + sorted(holes, key=lambda x: (x[1], x[0]))


REFERENCE = "strips two apart, the last column the way back, same torus"

MOTIFS: dict[str, Callable[[int, int], list[Cell]]] = {
    "strips two apart, each closing on itself": strips,
    "strips three apart": lambda r, c: strips(r, c, spacing=3),
    "strips two apart, a tooth every 4 cells": lambda r, c: strips(r, c, teeth=4),
    "strips two apart, a tooth every 8 cells": lambda r, c: strips(r, c, teeth=8),
    "strips two apart, every 8th cell between last": lambda r, c: strips(r, c, last_every=8),
    "strips two apart, every 16th cell between last": lambda r, c: strips(r, c, last_every=16),
    "strips two apart, a detour every 16 cells": lambda r, c: detours(r, c, 16),
    "staircases, then the holes": staircases,
}


def check_scorer() -> None:
    """The torus scorer against the walk search's own cost of the walk it finds (4 x 6)."""
    for dx, dy in OBJECTS:
        target = ObjectSize(dx=dx, dy=dy)
        found = search_walks(torus_problem(4, 6, target), np.zeros(1, dtype=np.int64), beam=200)
        assert found is not None and len(found.walk) > 24  # it revisits
        walk = [divmod(int(i), 6) for i in found.walk]
        assert abs(torus_steps(walk, 4, 6, target) - found.cost) < 1e-9


def motif_rows() -> list[Row]:
    check_scorer()
    out = []
    for dx, dy in OBJECTS:
        target = ObjectSize(dx=dx, dy=dy)
        base_walk = joined(way_back(SIDE, SIDE), SIDE, SIDE)
        base = torus_steps(base_walk, SIDE, SIDE, target)
        most = needed(dx, dy)
        for name, build in MOTIFS.items():
            walk = joined(build(SIDE, SIDE), SIDE, SIDE)
            out.append(
                Row.once(
                    f"E[T] per cell, {name}, {SIDE}x{SIDE} torus, object {dx:g}x{dy:g}",
                    "cells",
                    torus_steps(walk, SIDE, SIDE, target) / SIDE**2,
                    REFERENCE,
                    base / SIDE**2,
                    targets=(Target(on="ratio", at_most=round(most, 4)),),
                    note=f"{len(walk) - SIDE**2} moves through explored cells (strips: "
                    f"{len(base_walk) - SIDE**2})",
                )
            )
    return out


def beam_rows() -> list[Row]:
    """The walk search's beam on small tori (it may revisit anywhere) against the reference
    strips: the gain in steps on 4 x C bands, C = 6 .. 16, tells a gain per field (the
    same number of steps whatever C) from one per cell (growing with C)."""
    out = []
    for (rows, cols), (dx, dy) in itertools.product(BEAM_TORI, OBJECTS):
        target = ObjectSize(dx=dx, dy=dy)
        found = search_walks(
            torus_problem(rows, cols, target), np.zeros(1, dtype=np.int64), beam=BEAM
        )
        assert found is not None
        walk = [divmod(int(i), cols) for i in found.walk]
        reference = torus_steps(joined(way_back(rows, cols), rows, cols), rows, cols, target)
        value = torus_steps(walk, rows, cols, target)
        out.append(
            Row.once(
                f"E[T], beam {BEAM} over all walks, {rows}x{cols} torus, object {dx:g}x{dy:g}",
                "steps",
                value,
                REFERENCE,
                reference,
                note=f"{reference - value:.3f} steps below it, "
                f"{len(walk) - rows * cols} moves through explored cells",
            )
        )
    return out


BANDS = ((3, 4), (3, 6), (3, 8), (4, 4), (4, 5), (4, 6))
"""Bordered bands whose exact optima (any walk, and paths entering each cell once, from the
corner) take seconds; 3 x 10 and 4 x 7 take one to two minutes."""


def band_rows() -> list[Row]:
    """Exact optima on narrow bands with a border (``coverage/optimum.py``, corner start): what
    revisits buy over paths entering each cell once, in steps, as the band grows longer."""
    out = []
    for (rows, cols), (dx, dy) in itertools.product(BANDS, OBJECTS):
        grid, target = Grid(rows=rows, cols=cols, cell_size=1.0), ObjectSize(dx=dx, dy=dy)
        once = optimum(grid, target, revisits=False).expected_steps
        best = optimum(grid, target)
        out.append(
            Row.once(
                f"exact optimum, any walk, {rows}x{cols} band, object {dx:g}x{dy:g}",
                "steps",
                best.expected_steps,
                "exact optimum, paths entering each cell once",
                once,
                note=f"{once - best.expected_steps:.3f} steps below it, "
                f"{len(best.cells) - rows * cols} moves through explored cells",
            )
        )
    return out


def rows() -> list[Row]:
    return motif_rows() + beam_rows() + band_rows()


if __name__ == "__main__":
    main(rows)
