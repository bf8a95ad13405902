"""What local moves and layout changes buy where issue 10's 3 % target is missed on 32 x 32.

The probabilistic planner plans E[T] 349.833 steps on 32 x 32 for 0.5 x 0.5 objects (corner
start, R = S / 2), 0.60 above the target (3 % below the planner of 41bc3ef: 349.234). Measured
here, each by the exact E[T] against the planner's own walk:

- a descent over the walk's order of first visits (:func:`descent`): a segment of one to three
  first visits moved, in either sense, to just after a neighbour of its first cell (or-opt,
  Or 1976), and a segment reversed whose ends stay within three moves of their new neighbours
  (2-opt, Lin 1965); each try is the walk rebuilt from the changed order
  (:func:`~robosurvey.coverage.planners.defer.walk_through`), scored from where it leaves the
  walk, kept when strictly lower; passes from the end of the order back, until a pass keeps
  nothing;
- windows of 14 and 18 consecutive first visits re-ordered exactly (the improvement step's
  window search, wider than its 10);
- layouts built from an order and finished as the planner finishes its best layout (hops
  shortened, cells collected on the way, dead ends and pairs left for the end, the tail
  ordered): the phase-one strips to other columns, the last strip on the border row, the
  strips between from the top down, the start through (1, 0).

Run: ``.venv/bin/python benchmarks/walk_moves.py`` (about three minutes on one core).
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence

import numpy as np
from numpy.typing import NDArray

from _bench import Row, Target, main
from planners import BEFORE
from robosurvey.coverage.blocks import block_model, expected_sum
from robosurvey.coverage.grid import Grid
from robosurvey.coverage.grid import Target as ObjectSize
from robosurvey.coverage.planners import plan
from robosurvey.coverage.planners.defer import (
    _Walked,
    collected,
    defer_hop_cells,
    left_for_the_end,
    scored,
    walk_through,
)
from robosurvey.coverage.planners.improve import _window, first_visits
from robosurvey.coverage.planners.registry import PlanRequest
from robosurvey.coverage.planners.scoring import ExpectedTime
from robosurvey.coverage.planners.walks import SharedTransfers

Cell = tuple[int, int]
SIDE = 32
OBJECT = (0.5, 0.5)
TARGET = 0.97 * BEFORE[(SIDE, *OBJECT)]


def _case() -> tuple[Grid, ObjectSize, ExpectedTime]:
    grid = Grid(rows=SIDE, cols=SIDE, cell_size=1.0)
    target = ObjectSize(dx=OBJECT[0], dy=OBJECT[1])
    request = PlanRequest(grid=grid, target=target, sensor_range=0.5, start=(0, 0))
    return grid, target, ExpectedTime(request)


def _near(a: Cell, b: Cell) -> int:
    return abs(a[0] - b[0]) + abs(a[1] - b[1])


def _moves(walked: _Walked, i: int) -> Iterator[tuple[list[Cell], int]]:
    """The tries at position ``i`` of the order: each new order and its first changed place."""
    order, where = walked.order, walked.where
    n = len(order)
    for j in range(i + 2, min(n, i + 300) + 1):  # reverse order[i:j]
        if _near(order[i - 1], order[j - 1]) <= 3 and (j == n or _near(order[i], order[j]) <= 3):
            yield [*order[:i], *order[i:j][::-1], *order[j:]], i
    for length in range(1, min(3, n - i) + 1):  # move order[i : i + length]
        segment = order[i : i + length]
        rest = order[:i] + order[i + length :]
        for moved in (segment, segment[::-1]):
            r, c = moved[0]
            for beside in ((r, c + 1), (r + 1, c), (r, c - 1), (r - 1, c)):
                if beside not in where or beside in segment:
                    continue
                q = where[beside] if where[beside] < i else where[beside] - length
                if (q == i - 1 and moved is segment) or min(q + 1, i) < 1:
                    continue
                yield [*rest[: q + 1], *moved, *rest[q + 1 :]], min(q + 1, i)


def descent(
    cells: NDArray[np.int64], free: NDArray[np.bool_], score: ExpectedTime
) -> tuple[float, int, int]:
    """The or-opt and 2-opt descent of the module docstring: its E[T], tries and passes."""
    best = _Walked(cells, score(cells), free, shared=SharedTransfers())
    tries = passes = 0
    changed = True
    while changed:
        changed, passes = False, passes + 1
        for i in range(len(best.order) - 1, 0, -1):
            for order, first in _moves(best, i):
                tries += 1
                rebuilt, shared = best.rebuilt_to(first)
                trial = walk_through(order[first:], free, walked=rebuilt[:shared])
                trial_score = scored(score, trial, rebuilt, shared)
                if trial_score < best.score - 1e-12:
                    best, changed = _Walked(trial, trial_score, free, best), True
                    break
    return best.score, tries, passes


def windows(cells: NDArray[np.int64], grid: Grid, target: ObjectSize, width: int) -> float:
    """E[T] after windows of ``width`` first visits slid along the walk by a third of it."""
    model = block_model(grid, target)
    a = 1
    while a + 1 < grid.n_free:
        order, first = first_visits(cells)
        replacement = _window(cells, order, first, a, min(width, len(order) - a), model)
        if replacement is not None:
            cells = replacement
        a += width // 3
    return expected_sum(model.probabilities(cells))


def finished(order: Sequence[Cell], free: NDArray[np.bool_], score: ExpectedTime) -> float:
    """E[T] of the walk through ``order`` (then every cell it leaves out, row by row),
    finished as the planner finishes its best layout."""
    whole = list(dict.fromkeys(order))
    seen = set(whole)
    whole += [(r, c) for r, c in np.argwhere(free).tolist() if (r, c) not in seen]
    cells = walk_through(whole, free)
    value = score(cells)
    shortened = defer_hop_cells(cells, free)
    if shortened is not cells and score(shortened) < value:
        cells, value = shortened, score(shortened)
    cells, value = collected(cells, free, score, value)
    return left_for_the_end(cells, free, score, value)[1]


def _phase_one(rows: Sequence[int], lo: int, hi: int, head: Sequence[Cell]) -> list[Cell]:
    """``head``, then the rows ``rows`` as strips from column ``lo`` to ``hi``, each joined to
    the next through the column it ends at."""
    out = list(head)
    for k, row in enumerate(rows):
        cols = range(lo, hi + 1) if k % 2 == 0 else range(hi, lo - 1, -1)
        out += [(row, c) for c in cols]
        if k + 1 < len(rows):
            out += [(r, out[-1][1]) for r in range(row + 1, rows[k + 1])]
    return out


def _ring(end: Cell) -> list[Cell]:
    """The border ring from beside ``end`` (on the right): down, left, up, right, down."""
    last = SIDE - 1
    r = end[0]
    return (
        [(x, last) for x in range(r, SIDE)]
        + [(last, c) for c in range(last - 1, -1, -1)]
        + [(x, 0) for x in range(last - 1, -1, -1)]
        + [(0, c) for c in range(1, SIDE)]
        + [(x, last) for x in range(1, r)]
    )


def _between(order: Sequence[Cell], rows: Sequence[int]) -> list[Cell]:
    """The inner cells of ``rows`` not in ``order``, row by row, alternating in sense."""
    seen = set(order)
    out: list[Cell] = []
    for row in rows:
        cols = [c for c in range(1, SIDE - 1) if (row, c) not in seen]
        out += [(row, c) for c in (cols if len(out) % 2 == 0 else cols[::-1])]
    return out


def layout(
    strips: Sequence[int],
    lo: int = 1,
    hi: int = SIDE - 2,
    head: Sequence[Cell] = ((0, 0), (0, 1)),
    top_down: bool = False,
) -> list[Cell]:
    """Phase one (:func:`_phase_one`), the ring, the rows between bottom up (or top down)."""
    order = _phase_one(strips, lo, hi, head)
    order += _ring(order[-1])
    rows = range(1, SIDE - 1) if top_down else range(SIDE - 2, 0, -1)
    return order + _between(order, rows)


def _row(what: str, value: float, planned: float, note: str = "") -> Row:
    """One E[T] against the planner's, with both to three decimals in the note (the table
    rounds them to three digits) and the 3 % target on the figure."""
    return Row.once(
        f"E[T] {what}, {SIDE}x{SIDE}, object {OBJECT[0]:g}x{OBJECT[1]:g}",
        "steps",
        value,
        "the planner's walk",
        planned,
        targets=(Target(on="figure", at_most=TARGET),),
        note=f"{value:.3f} against {planned:.3f} (target {TARGET:.3f}){note}",
    )


def rows() -> list[Row]:
    grid, target, score = _case()
    free = grid.free_mask()
    cells = plan("probabilistic", grid, target)
    planned = score(cells)
    began = time.process_time()
    value, tries, passes = descent(cells, free, score)
    spent = time.process_time() - began
    out = [
        _row(
            "after or-opt and 2-opt descent",
            value,
            planned,
            f"; {tries} tries, {passes} passes, {spent:.0f} s CPU",
        )
    ]
    for width in (14, 18):
        out.append(
            _row(
                f"after windows of {width} first visits",
                windows(cells, grid, target, width),
                planned,
            )
        )
    odd = list(range(1, SIDE - 2, 2))
    variants = {
        "the planner's layout rebuilt": layout(odd),
        "strips on the even rows": layout(list(range(2, SIDE - 1, 2))),
        "last strip on the border row's neighbour": layout([*odd[:-1], SIDE - 2]),
        "strips to the border on both sides": layout(odd, 0, SIDE - 1),
        "strips to the border on the right": layout(odd, 1, SIDE - 1),
        "strips stopping two short on the right": layout(odd, 1, SIDE - 3),
        "rows between top down": layout(odd, top_down=True),
        "start through (1, 0)": layout(odd, head=((0, 0), (1, 0))),
    }
    for label, order in variants.items():
        out.append(_row(f"layout: {label}", finished(order, free, score), planned))
    return out


if __name__ == "__main__":
    main(rows)
