"""A transfer's shortest path with the fewest turns, searched from both ends until they meet.

:meth:`~robosurvey.coverage.planners.walks.Walk.transfer`'s last resort is a dynamic program
over the breadth-first layers from the position (``Walk._fewest_turns``): one numpy pass per
layer, over every cell as near as the nearest goal. On a field cut into long thin pieces (a
comb of ditches, a comb of one-cell teeth: up one tooth, along the back, down the next) the
nearest goal is 2000 moves away, those layers cover most of the field, and the numpy
passes cost some 30 us each however few cells a layer holds. Here the same path is found by
two breadth-first searches in Python, one from the position and one from the goals, each
layer of the side with the smaller frontier first, until they meet; on such a field they
meet after a few cells a layer (the frontiers run up and down the teeth), not a field's
width.

Why it is the same path. Let ``d_s`` be the distance from the position and ``d_g`` the
distance to the nearest goal, and let the searches have completed ``a`` layers from the
position and ``b`` from the goals without meeting. No cell then has ``d_s <= a`` and ``d_g <=
b``, and every shortest path (L moves) has a cell with each ``d_s`` from 0 to L, so L > a +
b. When the next layer (say ``a + 1``) holds cells already reached from the goals, each of
those has ``d_g <= b``, so L <= a + 1 + b, hence L = a + 1 + b and those cells have ``d_g =
b`` exactly. The cells on shortest paths to the nearest goals are those with ``d_s + d_g =
L``: the meeting cells, then on each side the cells one layer back that are next to a cell
already found (a cell next to one on a shortest path, one layer closer to its end, is on one
too). Over those cells, from the goals back, the fewest turns to a nearest goal by each
heading of arrival and the first best move in the order east, south, west, north are those of
``Walk._fewest_turns`` (the same recurrence, on the same cells), and so is the path traced
from the position.

A search that reaches too many cells for the layers it has walked (a wide front on open
ground, where numpy's passes win) gives up, and ``Walk._fewest_turns`` runs as before.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Final

__all__ = ["PER_LAYER", "SLACK", "fewest_turns_meeting"]

PER_LAYER: Final = 32
"""Cells a search from both ends may reach per layer walked (plus :data:`SLACK`) before it
gives up: a numpy pass over a layer costs about as much as this many cells in Python."""
SLACK: Final = 4096
"""Cells a search from both ends may reach whatever the layers."""
_NEVER: Final = 1 << 30

# turns from the heading before a move (0-3, or 4 before the first move) to the move: none
# straight on or at the start, two for a reversal, one otherwise
_TURNS: Final = tuple(
    tuple(0 if came in (k, 4) else 2 if (came - k) % 4 == 2 else 1 for k in range(4))
    for came in range(5)
)


def fewest_turns_meeting(
    free: memoryview,
    offsets: Sequence[int],
    start: int,
    heading: int,
    goals: Sequence[int],
) -> list[int] | None:
    """The indices after ``start`` of the shortest path to a nearest goal with the fewest
    turns (ties: the first move in east, south, west, north order), or ``None`` when the
    searches give up: they reach more than :data:`PER_LAYER` cells a layer walked plus
    :data:`SLACK`, or no goal can be reached (``Walk._fewest_turns`` then says so).

    Parameters
    ----------
    free
        Whether each index of the padded mask is free (a border of blocked cells around it).
    offsets
        The index offset of each move, east, south, west, north.
    start
        The position's index (not a goal).
    heading
        The move that led there (an index into ``offsets``), 4 before the first move.
    goals
        The goals' indices (free cells).
    """
    if len(goals) > SLACK:
        return None
    reached = ({start: 0}, dict.fromkeys(goals, 0))  # index -> layer, from each end
    fronts = [[start], list(reached[1])]
    done = [0, 0]
    count = len(reached[0]) + len(reached[1])
    while True:
        side = 0 if len(fronts[0]) <= len(fronts[1]) else 1
        mine, theirs = reached[side], reached[1 - side]
        layer = done[side] + 1
        new = []
        meet = []
        for x in fronts[side]:
            for offset in offsets:
                y = x + offset
                if free[y] and y not in mine:
                    mine[y] = layer
                    new.append(y)
                    if y in theirs:
                        meet.append(y)
        if not new:
            return None
        done[side] = layer
        fronts[side] = new
        if meet:
            return _traced(reached, meet, done, offsets, start, heading)
        count += len(new)
        if count > PER_LAYER * (done[0] + done[1]) + SLACK:
            return None


def _traced(
    reached: tuple[dict[int, int], dict[int, int]],
    meet: list[int],
    done: list[int],
    offsets: Sequence[int],
    start: int,
    heading: int,
) -> list[int]:
    """The path of :func:`fewest_turns_meeting` once the searches have met at ``meet``: the
    cells on shortest paths, the fewest turns from each, the path traced (see the module).

    Plain loops over the cells (no array or comprehension per layer): on a comb a layer
    holds one or two cells, and a move costs a few dictionary lookups."""
    a, b = done
    total = a + b
    togo = dict.fromkeys(meet, b)  # a cell on a shortest path -> the moves left from it
    layers: list[list[int]] = [[] for _ in range(total + 1)]
    layers[b] = meet
    for labels, first, step in ((reached[0], a, 1), (reached[1], b, -1)):
        layer = meet
        for depth in range(first - 1, -1, -1):
            left = b + step * (first - depth)
            back = layers[left]
            for y in layer:
                for offset in offsets:
                    x = y + offset
                    if labels.get(x) == depth and x not in togo:
                        togo[x] = left
                        back.append(x)
            layer = back
    # fewest turns to a nearest goal by the heading of arrival (a move k from x to y costs
    # the turn onto k plus y's turns by heading k), from the goals back
    rest: dict[int, tuple[int, ...]] = dict.fromkeys(layers[0], (0, 0, 0, 0, 0))
    moved = _moved()
    for moves in range(1, total + 1):
        ahead = moves - 1
        for x in layers[moves]:
            first_move = -1
            options: list[tuple[int, int]] | None = None
            for k in range(4):
                y = x + offsets[k]
                if togo.get(y) == ahead:
                    if first_move < 0:
                        first_move, v = k, rest[y][k]
                    else:
                        if options is None:
                            options = [(first_move, v)]
                        options.append((k, rest[y][k]))
            if options is None:
                rest[x] = moved(first_move, v)
            else:
                rest[x] = tuple(min(turns[k] + v for k, v in options) for turns in _TURNS)
    path = []
    at = start
    for moves in range(total - 1, -1, -1):
        turns = _TURNS[heading]
        best = _NEVER
        nxt = at
        for k in range(4):
            y = at + offsets[k]
            if togo.get(y) == moves:
                cost = turns[k] + rest[y][k]
                if cost < best:
                    best, heading, nxt = cost, k, y
        at = nxt
        path.append(at)
    return path


def _moved() -> Callable[[int, int], tuple[int, ...]]:
    """``moved(k, v)``: the turns by each heading of arrival from a cell whose only move on a
    shortest path is ``k``, to a cell with ``v`` turns left by heading ``k`` (remembered:
    along a corridor the same few come again and again)."""
    table: dict[tuple[int, int], tuple[int, ...]] = {}

    def moved(k: int, v: int) -> tuple[int, ...]:
        key = (k, v)
        row = table.get(key)
        if row is None:
            row = table[key] = tuple(turns[k] + v for turns in _TURNS)
        return row

    return moved
