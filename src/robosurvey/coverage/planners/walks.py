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
from collections.abc import Callable
from itertools import chain, pairwise
from typing import Any, Final, Literal

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.planners.meeting import SLACK as MEETING_GOALS
from robosurvey.coverage.planners.meeting import fewest_turns_meeting
from robosurvey.errors import InputError, PathError

__all__ = [
    "LOCAL",
    "MOVES",
    "NO_HEADING",
    "STEER",
    "Run",
    "Walk",
    "cells_from_turns",
    "component_labels",
    "components",
    "overlapping_runs",
    "ring_depth",
    "roots",
    "row_runs",
    "run_array",
    "turn_points",
]

Cell = tuple[int, int]
Estimate = Callable[[int, int], int]
"""A search's estimate of the rest of a path from ``(index, heading)``, packed as a cost."""
Run = tuple[int, int, int]
"""A maximal free run of one row: ``(row, first column, last column)``, inclusive."""
Ties = Literal["search", "ends"]
"""How a transfer chooses among equally cheap straight runs and Ls (see ``Walk._direct``)."""

MOVES: Final = ((0, 1), (1, 0), (0, -1), (-1, 0))
"""The four moves ``(drow, dcol)``, in the order every search tries them: east, south, west,
north."""
NO_HEADING: Final = 4
"""The heading of a walk before its first move."""
# turns between the heading before a move (a MOVES index, or NO_HEADING) and the move:
# none straight on or at the start, two for a reversal, one otherwise
_TURNS: Final = tuple(
    tuple(0 if came in (k, NO_HEADING) else 2 if (came - k) % 4 == 2 else 1 for k in range(4))
    for came in range(5)
)
LOCAL: Final = 64
"""States a transfer's first search (unsteered) expands: enough for goals a few moves away."""
STEERED: Final = 4
"""States per move of the estimate that the steered search may expand (plus 64 moves' worth)."""
STEER: Final = 8
"""Goals a transfer's second search steers by (the nearest by Manhattan distance)."""
WINDOW: Final = 7
"""Cells each side of the position that :meth:`Walk.go_to_run` remembers transfers by."""
REMEMBERED: Final = 1 << 14
"""Transfers a walk remembers at most."""
_STEP: Final = 1 << 32  # one move in a packed cost (steps << 32 | turns)
NEAR: Final = 4
"""Goals up to this many moves away are looked for cell by cell, without listing the goals."""
_DIAMONDS: Final = tuple(
    tuple(sorted({(dr, sign * (d - abs(dr))) for dr in range(-d, d + 1) for sign in (1, -1)}))
    for d in range(2, NEAR + 1)
)
"""The cells ``(drow, dcol)`` 2, 3, ... :data:`NEAR` moves from a cell (Manhattan distance)."""


def row_runs(mask: NDArray[np.bool_]) -> list[Run]:
    """Maximal runs of True in each row of ``mask`` ``(rows, cols)``, row by row, left first."""
    runs = run_array(mask)
    return list(zip(*(runs[:, j].tolist() for j in range(3)), strict=True))


def run_array(mask: NDArray[np.bool_]) -> NDArray[np.int32]:
    """:func:`row_runs` as an ``(n, 3)`` int32 array of ``(row, first column, last column)``
    (12 bytes a run; a list of tuples takes about 150)."""
    rows, cols = mask.shape
    padded = np.zeros((rows, cols + 1), dtype=np.int8)  # a blocked cell after each row
    padded[:, :-1] = mask
    change = np.diff(padded.reshape(-1), prepend=np.int8(0))
    del padded
    firsts = np.flatnonzero(change == 1)
    runs = np.empty((len(firsts), 3), dtype=np.int32)
    np.floor_divide(firsts, cols + 1, out=runs[:, 0], casting="unsafe")
    np.remainder(firsts, cols + 1, out=runs[:, 1], casting="unsafe")
    del firsts
    np.remainder(np.flatnonzero(change == -1), cols + 1, out=runs[:, 2], casting="unsafe")
    runs[:, 2] -= 1
    return runs


def components(free: NDArray[np.bool_]) -> list[list[Run]]:
    """The 4-connected components of ``free`` ``(rows, cols)``, each a list of row runs,
    largest first (ties: the one with the first run first); see :func:`component_labels`."""
    runs, label = component_labels(free)
    sizes = np.bincount(label, weights=runs[:, 2] - runs[:, 1] + 1, minlength=len(runs))
    firsts = np.flatnonzero(label == np.arange(len(runs)))  # in the order of their first runs
    order = np.argsort(label, kind="stable")
    bounds = np.cumsum(np.bincount(label)[firsts]).tolist()
    grouped = [(row, a, b) for row, a, b in runs[order].tolist()]
    groups = [grouped[lo:hi] for lo, hi in pairwise([0, *bounds])]
    ranked = np.argsort(-sizes[firsts], kind="stable").tolist()
    return [groups[i] for i in ranked]


def component_labels(free: NDArray[np.bool_]) -> tuple[NDArray[np.int32], NDArray[np.int64]]:
    """The row runs of ``free`` (:func:`run_array`) and, for each, the first run of its
    4-connected component.

    Runs of consecutive rows that share a column are connected (:func:`overlapping_runs`
    lists those pairs). Each round every pair whose labels differ hooks the larger label's
    root under the smaller label, then pointer jumping (:func:`roots`) points every run at
    its root; the labels only fall, so the rounds end, with every run labelled by the first
    run of its component. A few numpy passes a round instead of a Python loop over the
    runs (and 12 bytes a run instead of a tuple's 150)."""
    runs = run_array(free)
    lo, count = overlapping_runs(runs, free.shape[1], -1)
    below = np.repeat(np.arange(len(runs)), count)
    starts = np.repeat(lo - np.cumsum(count) + count, count)
    above = starts + np.arange(len(below))
    label = np.arange(len(runs))
    while True:
        a, b = label[below], label[above]
        differ = a != b
        if not differ.any():
            return runs, label
        np.minimum.at(label, np.maximum(a, b)[differ], np.minimum(a, b)[differ])
        label = roots(label)


def overlapping_runs(
    runs: NDArray[np.int32], cols: int, shift: int
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """For each of the row-major ``runs`` ``(n, 3)`` of a mask with ``cols`` columns, the
    first of the runs ``shift`` rows away that overlap it, and how many there are.

    The runs of a row that overlap a given run form a contiguous block of the row-major
    list, found for every run at once by binary search on the runs' first and last cells
    (int64 keys, updated in place: a few arrays of n, however many runs)."""
    width = cols + 1
    starts = runs[:, 0] * np.int64(width)  # row * width + first column: ascending
    starts += runs[:, 1]
    ends = starts + runs[:, 2]
    ends -= runs[:, 1]  # row * width + last column: ascending
    starts += shift * width  # the same cells shift rows away
    lo = np.searchsorted(ends, starts, side="left")
    starts -= shift * width
    ends += shift * width
    hi = np.searchsorted(starts, ends, side="right")
    hi -= lo
    return lo, hi


def roots(parent: NDArray[np.int64]) -> NDArray[np.int64]:
    """The root of each node of a forest given by ``parent`` (roots are their own parent), by
    pointer jumping: each step halves what is left of every path."""
    while True:
        jumped = parent[parent]
        if np.array_equal(jumped, parent):
            return parent
        parent = jumped


def ring_depth(free: NDArray[np.bool_]) -> NDArray[np.int32]:
    """Ring of every free cell: its chessboard distance to the nearest cell that is blocked or
    outside the grid, minus one (0 on the border of the free space; -1 on blocked cells).

    Peeling the free space ring by ring (ring 0, then the border of what remains, ...) gives
    these rings. Computed by the two-pass chamfer transform with unit weights on all eight
    neighbours, which is exact for the chessboard distance (Rosenfeld and Pfaltz 1966); each
    row's left-to-right recurrence is a running minimum. ``int32`` (4 bytes a cell).
    """
    rows, cols = free.shape
    if free.all():  # an open rectangle: the distance to the nearest side
        across = np.arange(rows)[:, None]
        along = np.arange(cols)[None, :]
        side: NDArray[np.int32] = np.minimum(
            np.minimum(across, rows - 1 - across), np.minimum(along, cols - 1 - along)
        ).astype(np.int32)
        return side
    big = rows + cols + 2
    d = np.where(np.pad(free, 1, constant_values=False), np.int32(big), np.int32(0))
    index = np.arange(cols + 2, dtype=np.int32)

    def sweep_row(row: NDArray[np.int32], previous: NDArray[np.int32]) -> None:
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

    The walk works on *indices*: cell ``(row, col)`` is ``(row + 1) * (cols + 2) + col + 1``
    in the mask padded by one blocked cell on every side (:meth:`index`), so a move is one
    addition and never leaves the grid. Its path is a growing ``int32``/``int64`` buffer of
    indices (4 or 8 bytes a step), turned into cells once by :meth:`cells`.

    Parameters
    ----------
    free
        ``(rows, cols)`` cells the walk may enter.
    start
        The free cell the walk starts in (step 0).
    """

    def __init__(self, free: NDArray[np.bool_], start: Cell) -> None:
        self.free = free
        self.rows, self.cols = (int(n) for n in free.shape)
        self.width: int = self.cols + 2
        self._free = np.pad(free, 1)
        self._seen = np.zeros(self._free.shape, dtype=bool)
        self.visited = self._seen[1:-1, 1:-1]
        """``(rows, cols)`` cells visited so far (a view the walk updates)."""
        self.free_at = self._free.reshape(-1).data
        """Whether each index is free (a flat view, fast to index one by one)."""
        self.visited_flat = self._seen.reshape(-1)
        """Whether each index has been visited (a flat view the walk updates)."""
        self.seen_at = self.visited_flat.data
        """:attr:`visited_flat` as a memoryview, fast to index one by one."""
        self.offsets = (1, self.width, -1, -self.width)
        """Index offset of each move of :data:`MOVES`."""
        self._heading_of = {offset: k for k, offset in enumerate(self.offsets)}
        self._diamond_steps = tuple(
            tuple(dr * self.width + dc for dr, dc in diamond) for diamond in _DIAMONDS
        )
        self._wide = np.pad(free, WINDOW + 1)
        self._memory: dict[tuple[object, ...], tuple[int, ...]] = {}
        self._dtype = np.int32 if self._free.size < 2**31 else np.int64
        self._path = np.empty(1024, dtype=self._dtype)
        self._length = 0
        self.at = self.index(start)
        """The index of the position."""
        self.heading_index = NO_HEADING
        """The last move (an index into :data:`MOVES`), :data:`NO_HEADING` before any."""
        self.remaining = int(np.count_nonzero(free))
        self.advance(self.at)
        self.heading_index = NO_HEADING

    @classmethod
    def along(cls, free: NDArray[np.bool_], cells: NDArray[np.int64]) -> Walk:
        """The walk on ``free`` that has walked ``cells`` ``(K, 2)`` (a path of free cells,
        each a 4-neighbour of the one before), to go on from where it ends.

        Raises
        ------
        PathError
            A cell of ``cells`` is not free.
        """
        walk = cls(free, (int(cells[0, 0]), int(cells[0, 1])))
        indices = (cells[1:, 0] + 1) * walk.width + cells[1:, 1] + 1
        if len(indices) == 0:
            return walk
        if not walk._free.reshape(-1)[indices].all():
            raise PathError("a walk to go on from enters a cell that is not free")
        seen = walk.visited_flat
        walk.remaining -= len(np.unique(indices[~seen[indices]]))
        seen[indices] = True
        walk._reserve(len(indices))
        walk._path[1 : 1 + len(indices)] = indices
        walk._length = 1 + len(indices)
        walk.at = int(indices[-1])
        before = int(indices[-2]) if len(indices) > 1 else walk._path[0]
        walk.heading_index = walk._heading_of[walk.at - int(before)]
        return walk

    def index(self, cell: Cell) -> int:
        """The index of a cell."""
        return (int(cell[0]) + 1) * self.width + int(cell[1]) + 1

    def cell(self, index: int) -> Cell:
        """The cell of an index."""
        row, col = divmod(index, self.width)
        return (row - 1, col - 1)

    def padded(self, values: NDArray[np.integer[Any]], fill: int) -> NDArray[np.int32]:
        """``values`` ``(rows, cols)`` as a flat ``int32`` array by index (``fill`` on the
        border)."""
        out = np.full(self._free.shape, fill, dtype=np.int32)
        out[1:-1, 1:-1] = values
        return out.reshape(-1)

    @property
    def moves(self) -> int:
        """Moves walked so far."""
        return self._length - 1

    @property
    def position(self) -> Cell:
        """The cell the walk is in."""
        return self.cell(self.at)

    @property
    def heading(self) -> Cell | None:
        """The last move ``(drow, dcol)``, ``None`` before the first."""
        return None if self.heading_index == NO_HEADING else MOVES[self.heading_index]

    @heading.setter
    def heading(self, move: Cell | None) -> None:
        self.heading_index = NO_HEADING if move is None else MOVES.index(move)

    def advance(self, index: int) -> None:
        """Move to ``index``, a 4-neighbour of the position (or the position itself at the
        start)."""
        if not self.seen_at[index]:
            self.seen_at[index] = True
            self.remaining -= 1
        if self._length == len(self._path):
            self._reserve(1)
        self._path[self._length] = index
        self._length += 1
        self.heading_index = self._heading_of.get(index - self.at, self.heading_index)
        self.at = index

    def _reserve(self, n: int) -> None:
        """Room for ``n`` more indices in the path buffer, grown by half again when it is full
        (a walk of K steps holds at most 1.5 K indices)."""
        if self._length + n > len(self._path):
            grown = np.empty(max(3 * len(self._path) // 2, self._length + n), dtype=self._dtype)
            grown[: self._length] = self._path[: self._length]
            self._path = grown

    def _append(self, indices: NDArray[np.int64]) -> None:
        """Append a piece of consecutive indices (a sweep or a shortest path, so no index
        repeats in it)."""
        n = len(indices)
        if n == 0:
            return
        seen = self.visited_flat
        self.remaining -= int(np.count_nonzero(~seen[indices]))
        seen[indices] = True
        self._reserve(n)
        self._path[self._length : self._length + n] = indices
        self._length += n
        last = int(indices[-1])
        before = int(indices[-2]) if n > 1 else self.at
        self.heading_index = self._heading_of[last - before]
        self.at = last

    def extend(self, indices: NDArray[np.int64], *, new: int) -> None:
        """Walk consecutive indices (the first a 4-neighbour of the position, each after it a
        4-neighbour of the one before) that the caller has marked visited already in
        :attr:`seen_at`, ``new`` of them for the first time."""
        self.remaining -= new
        self._append(indices)

    def path_indices(self, start: int = 0) -> NDArray[np.signedinteger[Any]]:
        """The indices of the walk from step ``start`` on (a view of the walk's buffer)."""
        return np.asarray(self._path[start : self._length], dtype=self._dtype)

    def step(self, cell: Cell) -> None:
        """Move to a 4-neighbour of the position."""
        self.advance(self.index(cell))

    def sweep(self, row: int, first: int, last: int) -> None:
        """Walk row ``row`` from column ``first`` to ``last`` (inclusive), which must start
        at or next to the position; a start at the position itself is not repeated."""
        base = (row + 1) * self.width + 1
        if first == last and base + first == self.at:
            return
        step = 1 if last >= first else -1
        indices = np.arange(base + first, base + last + step, step, dtype=np.int64)
        if indices[0] == self.at:
            indices = indices[1:]
        self._append(indices)

    def go_to_run(self, run: Run) -> int:
        """Transfer to the nearer end of a run (by shortest path) and return the other end's
        column, so that ``sweep(row, end, other)`` follows.

        The transfer is :meth:`transfer`'s, remembered by what it depends on (see
        :meth:`_remembered`): on a mask with a repeating pattern (posts, a checker) most
        transfers are the same few, and each is searched once."""
        row, a, b = run
        width = self.width
        r, c = divmod(self.at, width)
        if r == row + 1 and c in (a + 1, b + 1):  # at an end already
            return b if c == a + 1 else a
        ends = ((row + 1) * width + a + 1, (row + 1) * width + b + 1)
        near = abs(row + 1 - r) <= WINDOW
        places = tuple(
            col - c if near and abs(col - c) <= WINDOW else None for col in (a + 1, b + 1)
        )
        if places == (None, None):
            reached = self.transfer(ends.__contains__, lambda: np.array(ends, dtype=np.int64))
        else:
            reached = self._remembered(ends, (row + 1 - r, *places))
        return b if reached == ends[0] else a

    def _remembered(self, ends: tuple[int, int], goals: tuple[int | None, ...]) -> int:
        """:meth:`transfer` to the nearest of ``ends`` (indices), looked up first among the
        transfers made before from the same :data:`WINDOW` of free cells around the position
        with the same heading and the same ``goals`` in it (the rows the ends are down from
        the position, and the columns each is across, ``None`` when outside the window).

        Why the lookup gives the transfer's own path: a transfer that ends in :meth:`_direct`
        or in the first (unsteered) search, L moves long, reads the free mask only within L +
        1 moves of the position (the unsteered search expands states at most L moves away,
        in order of cost; :meth:`_direct` reads the box between the position and a goal L
        away) and tests for goals only there, so when L + 1 <= :data:`WINDOW` it is a
        function of the heading, the window's free cells and the goals in the window (a goal
        outside is more than L away and never the nearest). Only such transfers are kept; a
        walk keeps at most :data:`REMEMBERED` of them (it forgets them all when full)."""
        at = self.at
        r, c = divmod(at, self.width)
        key = (
            self.heading_index,
            goals,
            self._wide[r : r + 2 * WINDOW + 1, c : c + 2 * WINDOW + 1].tobytes(),
        )
        moves = self._memory.get(key)
        if moves is None:
            indices, local = self._transfer(
                ends.__contains__, lambda: np.array(ends, dtype=np.int64), "search"
            )
            self._append(indices)
            if local and len(indices) + 1 <= WINDOW:
                if len(self._memory) >= REMEMBERED:
                    self._memory.clear()
                self._memory[key] = tuple((indices - at).tolist())
            return int(indices[-1])
        self._walk_moves(moves)
        return self.at

    def _walk_moves(self, moves: tuple[int, ...]) -> None:
        """Walk the indices ``position + moves`` (a short piece of consecutive indices, one by
        one: cheaper than :meth:`_append`'s array operations for a few cells)."""
        at = self.at
        self._reserve(len(moves))
        seen, path, n = self.seen_at, self._path, self._length
        for move in moves:
            index = at + move
            if not seen[index]:
                seen[index] = True
                self.remaining -= 1
            path[n] = index
            n += 1
        self._length = n
        before = moves[-2] if len(moves) > 1 else 0
        self.heading_index = self._heading_of[moves[-1] - before]
        self.at = at + moves[-1]

    def transfer_to(self, cell: Cell) -> None:
        """Walk a shortest path to ``cell``."""
        end = self.index(cell)
        self.transfer(end.__eq__, lambda: np.array([end], dtype=np.int64))

    def transfer(
        self,
        goal: Callable[[int], bool],
        goals: Callable[[], NDArray[np.int64]],
        *,
        ties: Ties = "search",
    ) -> int:
        """Walk a shortest path through free cells to the nearest goal, with the fewest turns
        among the shortest (a reversal counts two); nothing when the position is a goal.
        Return the index reached.

        ``goal(index)`` tells whether an index is a goal; ``goals()`` lists them all (indices
        of free cells), and is called only when no goal is two moves away. First a straight
        run or an L to a goal nearest by Manhattan distance, when it provably costs least
        (:meth:`_direct`; ``ties`` says what to do when several such cost the same); failing
        that, three searches, each taken only when the one before gives up:

        1. A* with no estimate (Dijkstra), up to :data:`LOCAL` states: exact, for the goals a
           few moves away (most transfers: a ring that continues diagonally, the next strip);
        2. A* steered by the Manhattan distance to the box around the :data:`STEER` goals
           nearest that way, up to ``4 d + 256`` states (d that distance at the start): on
           open ground it expands little more than the path, and it reaches the nearest of
           those goals (or a nearer goal met on the way);
        3. a dynamic program over the exact distance to the nearest goal
           (:meth:`_fewest_turns`; searched from both ends in Python while the fronts stay
           narrow, else one numpy pass per step of the path): when obstacles, or ties
           between many shortest paths, make A* expand too much.

        With ``ties="ends"`` the second and third become one breadth-first search traced
        back (:meth:`_traced`): a shortest path to a nearest goal with few turns, not always
        the fewest. Every transfer is a shortest path to a nearest goal.
        """
        if goal(self.at):
            return self.at
        indices, _ = self._transfer(goal, goals, ties)
        self._append(indices)
        return int(indices[-1])

    def _transfer(
        self, goal: Callable[[int], bool], goals: Callable[[], NDArray[np.int64]], ties: Ties
    ) -> tuple[NDArray[np.int64], bool]:
        """The indices after the position of :meth:`transfer`'s path (the position is not a
        goal), and whether :meth:`_direct` or the first search found it."""
        direct = self._direct(goal, goals, ties)
        if direct is not None:
            return direct, True
        path = self._search(goal, _nothing, budget=LOCAL)
        if path is not None:
            return np.array(path[1:], dtype=np.int64), True
        if ties == "ends":
            return self._traced(goals()), False
        every = goals()
        r, c = divmod(self.at, self.width)
        rows, cols = np.divmod(every, self.width)
        if len(every) > STEER:
            near = np.argpartition(np.abs(rows - r) + np.abs(cols - c), STEER)[:STEER]
            rows, cols = rows[near], cols[near]
        box = (int(rows.min()), int(rows.max()), int(cols.min()), int(cols.max()))
        path = self._search(
            goal,
            _to_box(box, self.width),
            budget=STEERED * ((_to_box(box, self.width)(self.at, 0) >> 32) + 64),
        )
        if path is None:
            return self._fewest_turns(every), False
        return np.array(path[1:], dtype=np.int64), False

    def _direct(
        self,
        goal: Callable[[int], bool],
        goals: Callable[[], NDArray[np.int64]],
        ties: Ties,
    ) -> NDArray[np.int64] | None:
        """The indices after the position of a transfer made of straight legs, when one
        provably costs least; ``None`` when the searches of :meth:`transfer` must decide.

        A path of Manhattan length to a goal is a shortest path (no path is shorter than the
        Manhattan distance to the nearest goal). Some of them are listed here, each with its
        cost ``(steps, turns)``: straight runs and Ls (one turn) to the goals nearest by
        Manhattan distance, and with ``ties="ends"`` Zs (two turns) too. Every unlisted
        shortest path to a goal in line with the position is none (the straight run is the
        only one); to a diagonal goal it turns at least twice (``"search"``) or three times
        (``"ends"``) plus the turn onto its first move (:meth:`_unlisted`). The cheapest
        listed path is taken when it costs less than that bound for every goal (``"ends"``:
        no more) and, with ``ties="search"``, no other listed path costs as little: then it
        is *the* cheapest transfer, and every search of :meth:`transfer` finds that same
        path (their tie rules never come into play), so the walks are the searches' own.

        ``ties="ends"`` (a planner's own rule for equally cheap transfers): of the cheapest
        listed paths, those with fewer legs first, then the one to the goal with the fewest
        goals among its 4 neighbours (the end of a chain of goals, so a walk along them
        leaves no tail behind), then the first listed; a Z turns as late as it can.

        Goals up to :data:`NEAR` moves away (the hop past a visited cell, most transfers of
        ring peeling) are found from the cells around the position with ``goal``, without
        listing the goals; farther ones from ``goals()``.
        """
        at, width = self.at, self.width
        r, c = divmod(at, width)
        for offset in self.offsets:
            if goal(at + offset):
                return None  # a goal one move away: the local search takes it
        if NEAR <= r < self.rows + 2 - NEAR and NEAR <= c < width - NEAR:
            # every cell of the diamonds is on the padded mask: test indices alone
            for steps in self._diamond_steps:
                hits = [step for step in steps if goal(at + step)]
                if hits:
                    near = [divmod(at + step, width) for step in hits]
                    return self._cheapest_legs(goal, near, ties)
        else:
            for diamond in _DIAMONDS:
                near = [
                    (r + dr, c + dc)
                    for dr, dc in diamond
                    if self._inside(r + dr, c + dc) and goal((r + dr) * width + c + dc)
                ]
                if near:
                    return self._cheapest_legs(goal, near, ties)
        every = goals()
        if len(every) == 0:
            return None
        rows, cols = np.divmod(every, width)
        manhattan = np.abs(rows - r) + np.abs(cols - c)
        nearest = np.flatnonzero(manhattan == manhattan.min())
        if len(nearest) > STEER:
            return None  # many goals tie: leave it to the searches
        near = list(zip(rows[nearest].tolist(), cols[nearest].tolist(), strict=True))
        return self._cheapest_legs(goal, near, ties)

    def _cheapest_legs(
        self, goal: Callable[[int], bool], near: list[tuple[int, int]], ties: Ties
    ) -> NDArray[np.int64] | None:
        """The cheapest listed path of :meth:`_direct` to padded goals ``near``, all at one
        Manhattan distance, or ``None`` (see there)."""
        r, c = divmod(self.at, self.width)
        turns = _TURNS[self.heading_index]
        cheapest: list[tuple[int, int, list[tuple[int, int]]]] = []  # (cost, legs, corners)
        bound = 1 << 30
        for gr, gc in near:
            down = 1 if gr > r else 3
            across = 0 if gc > c else 2
            if gr == r or gc == c:
                options = [(turns[across if gr == r else down], [(gr, gc)])]
            else:
                bound = min(bound, self._unlisted(r, c, gr, gc, turns, down, across, ties))
                options = [(turns[across] + 1, [(r, gc), (gr, gc)])]
                options.append((turns[down] + 1, [(gr, c), (gr, gc)]))
            for cost, corners in options:
                if self._clear(r, c, corners):
                    cheapest.append((cost, len(corners), corners))
                elif ties == "ends" and len(corners) == 2:
                    # a Z leaving the same way costs one turn more than the L: it can be
                    # among the cheapest only when the L is blocked
                    z = self._z(r, c, gr, gc, across_first=corners[0][0] == r)
                    if z is not None:
                        cheapest.append((cost + 1, 3, z))
        if not cheapest:
            return None
        least = min(cost for cost, _, _ in cheapest)
        cheapest = [option for option in cheapest if option[0] == least]
        if least > bound or (ties == "search" and (least == bound or len(cheapest) > 1)):
            return None
        if len(cheapest) > 1:
            cheapest.sort(key=lambda o: (o[1], self._goal_neighbours(goal, *o[2][-1])))
        return self._along(r, c, cheapest[0][2])

    def _z(
        self, r: int, c: int, gr: int, gc: int, *, across_first: bool
    ) -> list[tuple[int, int]] | None:
        """The corners of the free Z from padded ``(r, c)`` to ``(gr, gc)`` that turns last,
        leaving along the row (``across_first``) or the column; ``None`` when none is free."""
        if across_first:
            x = _z_turn(self._free, r, c, gr, gc)
            return None if x is None else [(r, x), (gr, x), (gr, gc)]
        y = _z_turn(self._free.T, c, r, gc, gr)
        return None if y is None else [(y, c), (y, gc), (gr, gc)]

    def _unlisted(
        self,
        r: int,
        c: int,
        gr: int,
        gc: int,
        turns: tuple[int, ...],
        down: int,
        across: int,
        ties: Ties,
    ) -> int:
        """A lower bound on the turns of every shortest path from padded ``(r, c)`` to the
        diagonal goal ``(gr, gc)`` that :meth:`_direct` does not list: three turns plus the
        turn onto its first move with ``ties="ends"``; else two plus that turn (a Z), at
        least 3 unless a Z leaves straight ahead."""
        if ties == "ends":
            return 3 + min(turns[down], turns[across])
        if turns[across] == 0 and _z_turn(self._free, r, c, gr, gc) is not None:
            return 2
        if turns[down] == 0 and _z_turn(self._free.T, c, r, gc, gr) is not None:
            return 2
        return 2 + max(1, min(turns[down], turns[across]))

    def _goal_neighbours(self, goal: Callable[[int], bool], row: int, col: int) -> int:
        """How many of the 4 neighbours of padded ``(row, col)`` are goals."""
        index = row * self.width + col
        return sum(goal(index + offset) for offset in self.offsets)

    def _inside(self, row: int, col: int) -> bool:
        """Whether padded ``(row, col)`` lies on the padded mask."""
        return 0 <= row < self.rows + 2 and 0 <= col < self.width

    def _clear(self, r: int, c: int, corners: list[tuple[int, int]]) -> bool:
        """Whether the straight legs from padded ``(r, c)`` through padded ``corners`` run
        through free cells only (each leg's flags sliced from :attr:`free_at` at once)."""
        free, width = self.free_at, self.width
        at = r * width + c
        for row, col in corners:
            end = row * width + col
            stride = 1 if row == r else width
            if b"\x00" in free[min(at, end) : max(at, end) + 1 : stride].tobytes():
                return False
            at, r = end, row
        return True

    def _along(self, r: int, c: int, corners: list[tuple[int, int]]) -> NDArray[np.int64]:
        """The indices after padded ``(r, c)`` of the straight legs through ``corners``."""
        width = self.width
        at = r * width + c
        legs: list[range] = []
        for row, col in corners:
            end = row * width + col
            step = (1 if row == r else width) * (1 if end > at else -1)
            legs.append(range(at + step, end + step, step))
            at, r = end, row
        return np.fromiter(
            chain.from_iterable(legs), dtype=np.int64, count=sum(len(leg) for leg in legs)
        )

    def _fewest_turns(self, goals: NDArray[np.int64]) -> NDArray[np.int64]:
        """The indices after the position of a shortest path to the nearest of ``goals``, with
        the fewest turns among the shortest (ties: the first move in :data:`MOVES` order).

        First searched from both ends until they meet
        (:func:`~robosurvey.coverage.planners.meeting.fewest_turns_meeting`: cheap when the
        fronts stay narrow, as up and down the teeth of a comb); when that gives up, by
        :meth:`_fewest_turns_by_layers`. Both give the same path.

        Raises
        ------
        InputError
            No goal can be reached.
        """
        if len(goals) <= MEETING_GOALS:
            met = fewest_turns_meeting(
                self.free_at, self.offsets, self.at, self.heading_index, goals.tolist()
            )
            if met is not None:
                return np.array(met, dtype=np.int64)
        return self._fewest_turns_by_layers(goals)

    def _fewest_turns_by_layers(self, goals: NDArray[np.int64]) -> NDArray[np.int64]:
        """:meth:`_fewest_turns` by two numpy passes, one array operation per layer of cells:

        1. breadth-first from the position until a layer holds a goal (:meth:`_layers`):
           ``depth`` of every cell up to there; that layer's goals are the nearest, L moves
           away. It first tries the moves away from the position inside the box around it
           and the goals nearest by Manhattan distance d: when a goal is reached in d such
           moves, the shortest paths are exactly these monotone paths, and the box is a
           quarter of the disk a breadth-first search of radius d covers;
        2. back from those goals over the moves that go one layer deeper (the shortest
           paths), ``rest[x, h]``: the fewest turns from x, arrived by heading h, to a
           nearest goal (0 at the goals). With ``ahead[x, k] = rest[x + offset_k, k]`` for
           the moves k on a shortest path, ``rest[x, h]`` is the least over k of the turn
           from h to k plus ``ahead[x, k]``; the best k is kept to trace the path forward.

        Raises
        ------
        InputError
            No goal can be reached.
        """
        free = self._free.reshape(-1)
        wanted = np.zeros(free.size, dtype=bool)
        wanted[goals] = True
        r, c = divmod(self.at, self.width)
        rows, cols = np.divmod(goals, self.width)
        manhattan = np.abs(rows - r) + np.abs(cols - c)
        nearest = manhattan == manhattan.min()
        box = (
            min(r, int(rows[nearest].min())),
            max(r, int(rows[nearest].max())),
            min(c, int(cols[nearest].min())),
            max(c, int(cols[nearest].max())),
        )
        found = self._layers(wanted, box, int(manhattan.min()))
        found = found or self._layers(wanted, None, 0)
        assert found is not None  # without a box the search reaches a goal or raises
        layers, depth = found
        offsets = np.array(self.offsets, dtype=np.int64)
        turn = np.array(_TURNS, dtype=np.int64)  # (heading before, move); row 4: no heading
        never = np.iinfo(np.int64).max // 4
        choice = np.zeros(5 * free.size, dtype=np.int8)  # the best move from (x, heading)
        cells = layers[-1][wanted[layers[-1]]]
        rest = np.zeros((len(cells), 5), dtype=np.int64)
        headings = np.arange(5)
        slot_of = np.empty(free.size, dtype=np.int32)  # scratch: a cell's place in a layer
        counts = np.arange(4 * max(len(layer) for layer in layers), dtype=np.int32)
        for layer in range(len(layers) - 2, -1, -1):
            back = (cells[:, None] - offsets[None, :]).ravel()  # x = y - offset_k, k fastest
            on = np.flatnonzero(depth[back] == layer)
            moves = on % 4
            # the distinct cells x (in the order they first come) and each one's place:
            # tag each with its position (the last write wins), keep those whose tag stayed
            xs = back[on]
            slot_of[xs] = counts[: len(xs)]
            before = xs[slot_of[xs] == counts[: len(xs)]]
            slot_of[before] = counts[: len(before)]
            slot = slot_of[xs]
            ahead = np.full((len(before), 4), never, dtype=np.int64)
            ahead[slot, moves] = rest[on // 4, moves]
            options = turn[None, :, :] + ahead[:, None, :]  # (x, heading before, move)
            rest = options.min(axis=2)
            choice[5 * before[:, None] + headings[None, :]] = options.argmin(axis=2)
            cells = before
        path = []
        index, heading = self.at, self.heading_index
        while not wanted[index] or index == self.at:
            heading = int(choice[5 * index + heading])
            index += int(offsets[heading])
            path.append(index)
        return np.array(path, dtype=np.int64)

    def _traced(self, goals: NDArray[np.int64]) -> NDArray[np.int64]:
        """The indices after the position of a shortest path to the nearest of ``goals``,
        traced back from the first nearest goal over the breadth-first layers
        (:meth:`_layers`), keeping the direction of the step before when it can (few turns,
        though not always the fewest: the one numpy pass of :meth:`_fewest_turns` is
        skipped)."""
        wanted = np.zeros(self._free.size, dtype=bool)
        wanted[goals] = True
        found = self._layers(wanted, None, 0, keep=False)
        assert found is not None  # without a box the search reaches a goal or raises
        (last,), depth = found
        index = int(last[wanted[last]][0])
        path = [index]
        move = 0
        offsets = self.offsets
        for layer in range(int(depth[index]) - 1, 0, -1):
            for k in (move, 0, 1, 2, 3):
                if depth[index - offsets[k]] == layer:
                    move = k
                    break
            index -= offsets[move]
            path.append(index)
        return np.array(path[::-1], dtype=np.int64)

    def _layers(
        self,
        wanted: NDArray[np.bool_],
        box: tuple[int, int, int, int] | None,
        moves: int,
        *,
        keep: bool = True,
    ) -> tuple[list[NDArray[np.int64]], NDArray[np.int32]] | None:
        """Breadth-first layers from the position until one holds a wanted cell, and the
        ``depth`` (layer) of every cell reached (negative elsewhere). With a ``box`` ``(row0,
        row1, col0, col1)`` only moves away from the position inside it are taken, and
        ``None`` is returned when no wanted cell is reached in ``moves`` of them. Without
        ``keep`` only the last layer is returned (the depths say the rest).

        Raises
        ------
        InputError
            No wanted cell can be reached (without a box).
        """
        # -1: free, not reached yet; -2: blocked (one pass, a tenth of np.where's time)
        depth = np.subtract(self._free.reshape(-1), np.int32(2), dtype=np.int32)
        depth[self.at] = 0
        offsets = np.array(self.offsets, dtype=np.int64)
        last = np.array([self.at], dtype=np.int64)
        layers = [last]
        layer = 0  # of last
        r, c = divmod(self.at, self.width)
        tags = np.arange(-3, -7, -1, dtype=np.int32)  # a distinct tag for each place
        while not wanted[last].any():
            layer += 1
            if box is not None and layer > moves:
                return None
            near = (last[:, None] + offsets[None, :]).ravel()
            near = near[depth[near] == -1]
            if box is not None:
                rows, cols = np.divmod(near, self.width)
                away = np.abs(rows - r) + np.abs(cols - c) == layer
                inside = (rows >= box[0]) & (rows <= box[1]) & (cols >= box[2]) & (cols <= box[3])
                near = near[away & inside]
            n = len(near)
            if len(tags) < n:
                tags = np.arange(-3, -3 - 2 * n, -1, dtype=np.int32)
            # keep one of each cell: tag each with its place (the last write wins), keep
            # those whose tag stayed
            depth[near] = tags[:n]
            near = near[depth[near] == tags[:n]]
            if len(near) == 0:
                if box is not None:
                    return None
                raise InputError(
                    f"no free path from cell {self.position}: the free cells are not connected"
                )
            depth[near] = layer
            last = near
            if keep:
                layers.append(near)
        return (layers if keep else [last]), depth

    def _search(
        self, goal: Callable[[int], bool], estimate: Estimate, *, budget: int
    ) -> list[int] | None:
        """Shortest path from the position to the nearest goal, with the fewest turns
        among the shortest (a reversal counts two): A* on (index, heading) with the cost
        ``(steps, turns)`` compared in that order, plus ``estimate(index, heading)``, a
        lower bound on the rest that is consistent in that order. Among equal priorities the
        deeper state goes first, then the one pushed first, so the walk is deterministic.
        ``None`` when more than ``budget`` states are expanded.

        States are ``5 index + heading`` and costs ``steps * 2^32 + turns``, plain integers
        (the search runs in Python; these keep each step to a few operations)."""
        free, offsets = self.free_at, self.offsets
        start = self.at
        first = 5 * start + self.heading_index
        best = {first: 0}
        parent: dict[int, int] = {}
        queue = [(estimate(start, self.heading_index), 0, 0, first, 0)]
        order = 0
        expanded = 0
        while queue:
            _, _, _, state, cost = heapq.heappop(queue)
            if best[state] != cost:
                continue  # a stale entry: the state was reached more cheaply since
            index, came = divmod(state, 5)
            if index != start and goal(index):
                path = [index]
                while state in parent:
                    state = parent[state]
                    path.append(state // 5)
                return path[::-1]
            expanded += 1
            if expanded > budget:
                return None
            turns_from = _TURNS[came]
            for k in range(4):
                nxt = index + offsets[k]
                if not free[nxt]:
                    continue
                new = cost + _STEP + turns_from[k]
                key = 5 * nxt + k
                old = best.get(key)
                if old is None or new < old:
                    best[key] = new
                    parent[key] = state
                    order += 1
                    priority = new + estimate(nxt, k)
                    heapq.heappush(queue, (priority, -(new >> 32), order, key, new))
        raise InputError(
            f"no free path from cell {self.position}: the free cells are not connected"
        )

    def cells(self) -> NDArray[np.int64]:
        """The walk as an ``(K, 2)`` int64 array of ``(row, col)``."""
        out = np.empty((self._length, 2), dtype=np.int64)
        path = self._path[: self._length]
        np.floor_divide(path, self.width, out=out[:, 0], casting="unsafe")
        np.remainder(path, self.width, out=out[:, 1], casting="unsafe")
        out -= 1
        return out


def _z_turn(free: NDArray[np.bool_], r: int, c: int, gr: int, gc: int) -> int | None:
    """The column of the Z through ``free`` from ``(r, c)`` to ``(gr, gc)`` (both rows and
    columns differ) that turns last: along row ``r`` to a column strictly between, along
    that column to row ``gr``, along row ``gr`` to ``gc``; ``None`` when no Z is free."""
    step = 1 if gc > c else -1
    if abs(gc - c) < 2:
        return None
    between = slice(c + step, gc, step)
    first = np.logical_and.accumulate(free[r, between])  # row r clear up to the column
    last = np.logical_and.accumulate(free[gr, between][::-1])[::-1]  # row gr clear from it
    lo, hi = min(r, gr), max(r, gr)
    down = free[lo : hi + 1, between].all(axis=0)
    ok = np.flatnonzero(first & last & down)
    return None if len(ok) == 0 else c + step * (1 + int(ok[-1]))


def _nothing(index: int, heading: int) -> int:
    """The estimate of an unsteered search."""
    return 0


def _to_box(box: tuple[int, int, int, int], width: int) -> Estimate:
    """The estimate steering toward the box ``(row0, row1, col0, col1)`` of cells, packed as
    a cost (``steps << 32 | turns``): the Manhattan distance to the box, and the fewest turns
    of a path that long from the heading (none when the box is straight ahead, one when it
    lies to one side or ahead and to one side, two when behind; a first move is free).

    Both bound what any goal inside the box costs, and neither drops by more than what a
    move toward the box costs (a move away adds a step), so A* with it is exact."""
    r0, r1, c0, c1 = box

    def estimate(index: int, heading: int) -> int:
        r, c = divmod(index, width)
        # the moves the box needs: south (1) or north (3), east (0) or west (2); -1 for none
        down, across = (1, r0 - r) if r < r0 else (3, r - r1) if r > r1 else (-1, 0)
        side, along = (0, c0 - c) if c < c0 else (2, c - c1) if c > c1 else (-1, 0)
        steps = across + along
        if down < 0 or side < 0:
            need = side if down < 0 else down
            if need < 0 or heading in (need, NO_HEADING):
                turns = 0
            else:
                turns = 2 if (heading - need) % 4 == 2 else 1
        else:
            turns = 1 if heading in (down, side, NO_HEADING) else 2
        return steps << 32 | turns

    return estimate
