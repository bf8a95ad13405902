import itertools
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.coverage.blocks import CENTRE, block_model, expected_sum, uncovered_table
from robosurvey.coverage.bounds import (
    _caps,
    _charged_sum,
    detection_time_bound,
    piece_areas,
    revisit_charged_bound,
)
from robosurvey.coverage.exact import DEFAULT_ORIENTATIONS
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.optimum import optimum
from robosurvey.coverage.planners.probabilistic import strip_layout
from robosurvey.coverage.strips import strip_widths
from robosurvey.errors import InputError

OBJECTS = [(0.25, 0.25), (0.5, 0.5), (0.9, 0.4), (1.0, 1.0)]


@pytest.mark.parametrize(("dx", "dy"), OBJECTS)
def test_the_pieces_rebuild_the_block_table(dx, dy):
    table = uncovered_table(0.5, dx, dy, DEFAULT_ORIENTATIONS)
    area = piece_areas(table)
    assert (area >= 0).all()
    assert area.sum() == pytest.approx(1.0, abs=1e-12)  # every object centre of the cell
    sets = np.arange(256)
    neighbours = [b for b in range(9) if b != CENTRE]
    for pattern in range(512):
        if pattern >> CENTRE & 1:
            continue
        explored = sum(1 << i for i, b in enumerate(neighbours) if pattern >> b & 1)
        # Phi(P): the pieces seen by no explored cell
        assert area[(sets & explored) == 0].sum() == pytest.approx(table[pattern], abs=1e-12)


def l_shaped_field() -> Grid:
    free = np.ones((4, 4), dtype=bool)
    free[:2, 2:] = False
    prior = np.arange(16, dtype=float).reshape(4, 4) + 1.0
    return Grid(rows=4, cols=4, cell_size=1.0, free=free, prior=prior)


@pytest.mark.parametrize(
    ("grid", "dx", "dy"),
    [
        (Grid(rows=3, cols=4, cell_size=1.0), 0.5, 0.5),
        (Grid(rows=4, cols=4, cell_size=1.0), 0.9, 0.4),
        (Grid(rows=3, cols=3, cell_size=1.0), 1.0, 1.0),
        (l_shaped_field(), 0.5, 0.25),
    ],
)
def test_the_bounds_are_below_the_exact_optima(grid, dx, dy):
    target = Target(dx=dx, dy=dy)
    bound = detection_time_bound(grid, target)
    once = optimum(grid, target, start="auto", revisits=False).expected_steps
    walks = optimum(grid, target, start="auto").expected_steps
    assert bound.any_walk <= bound.once <= once + 1e-9
    assert bound.any_walk <= walks + 1e-9
    if bound.spanning == 0:  # and not trivially low (pieces of a spanning object count as 0)
        assert bound.once > 0.6 * once


@pytest.mark.parametrize(("dx", "dy"), [(0.5, 0.5), (0.9, 0.4)])
def test_far_from_the_border_the_bound_is_the_limit_of_strips_two_apart(dx, dy):
    target = Target(dx=dx, dy=dy)
    side = 160
    bound = detection_time_bound(Grid(rows=side, cols=side, cell_size=1.0), target)
    # 1/4 + w0/4 cells' worth per cell, w0 measured by the exact model on a strip
    limit = 0.25 + strip_widths(target).both_explored / 4
    assert bound.once / side**2 == pytest.approx(limit, abs=1e-3)
    assert bound.any_walk < bound.once - 0.01 * side**2  # revisits: a lower bound, not attained
    assert bound.spanning == 0.0
    # the strip layout on 64 x 64: above the bound, and within 0.6 % of it
    grid = Grid(rows=64, cols=64, cell_size=1.0)
    strips = strip_layout(grid.free_mask(), (0, 0), parity=1, sense=1, spacing=2)
    value = expected_sum(block_model(grid, target).probabilities(strips))
    once = detection_time_bound(grid, target).once
    assert once < value < 1.006 * once


def test_pieces_of_an_object_spanning_a_cell_are_counted_as_found_at_once():
    grid = Grid(rows=6, cols=6, cell_size=1.0)
    assert detection_time_bound(grid, Target(dx=0.9, dy=0.4)).spanning == 0.0
    spanning = detection_time_bound(grid, Target(dx=1.0, dy=1.0)).spanning
    assert 0.3 < spanning < 0.5  # seen from opposite sides of the cell


def backbite(path: list[tuple[int, int]], rows: int, cols: int, moves: list[int]) -> None:
    """Random Hamiltonian paths by the backbite move (Mansfield 1982): join an end to one of
    its grid neighbours on the path and cut the path edge that closes the loop."""
    for move in moves:
        if move & 1:
            path.reverse()
        r, c = path[-1]
        dr, dc = ((0, 1), (1, 0), (0, -1), (-1, 0))[(move >> 1) % 4]
        y = (r + dr, c + dc)
        if not (0 <= y[0] < rows and 0 <= y[1] < cols) or y == path[-2]:
            continue
        i = path.index(y)
        path[i + 1 :] = path[:i:-1]


@settings(max_examples=25, deadline=None)
@given(
    rows=st.integers(2, 9),
    cols=st.integers(2, 9),
    moves=st.lists(st.integers(0, 7), min_size=0, max_size=400),
    size=st.sampled_from([(0.5, 0.25), (0.5, 0.5), (0.9, 0.4)]),
)
def test_no_path_entering_each_cell_once_beats_the_bound(rows, cols, moves, size):
    grid = Grid(rows=rows, cols=cols, cell_size=1.0)
    path = [(r, c if r % 2 == 0 else cols - 1 - c) for r in range(rows) for c in range(cols)]
    backbite(path, rows, cols, moves)
    cells = np.array(path, dtype=np.int64)
    assert len({tuple(x) for x in path}) == rows * cols
    assert (np.abs(np.diff(cells, axis=0)).sum(axis=1) == 1).all()
    target = Target(dx=size[0], dy=size[1])
    value = expected_sum(block_model(grid, target).probabilities(cells))
    assert detection_time_bound(grid, target).once <= value + 1e-9


def test_the_bound_needs_the_block_model():
    grid = Grid(rows=4, cols=4, cell_size=1.0)
    with pytest.raises(InputError, match="block model does not apply"):
        detection_time_bound(grid, Target(dx=0.5, dy=0.5), sensor_range=0.3)


@pytest.mark.parametrize("bound", [detection_time_bound, revisit_charged_bound])
def test_a_map_in_two_parts_is_refused_naming_both(bound):
    # a wall down column 2 cuts a 3 x 5 field into 3 x 2 and 3 x 2 cells: no walk covers it
    free = np.ones((3, 5), dtype=bool)
    free[:, 2] = False
    grid = Grid(rows=3, cols=5, cell_size=1.0, free=free)
    with pytest.raises(InputError, match=r"2 separate areas \(6 cells at \(0, 0\), 6 cells at"):
        bound(grid, Target(dx=0.5, dy=0.5))
    free[1, 2] = True  # one gap in the wall joins them: bounded as before
    joined = Grid(rows=3, cols=5, cell_size=1.0, free=free)
    assert detection_time_bound(joined, Target(dx=0.5, dy=0.5)).once > 0


def test_the_revisit_charged_bound_is_below_every_stored_optimum_and_above_the_free_one(
    stored_optima,
):
    optima = stored_optima
    assert len(optima) == 25
    for (rows, cols, dx, dy), value in optima.items():
        grid, target = Grid(rows=rows, cols=cols, cell_size=1.0), Target(dx=dx, dy=dy)
        charged = revisit_charged_bound(grid, target)
        free = detection_time_bound(grid, target).any_walk
        assert free <= charged <= value + 1e-9  # any start is below the corner start
        if dx < 1.0:  # not a spanning object: charging the dead ends raises the bound
            assert charged > free + 1e-3


CORRIDOR = Grid(rows=1, cols=6, cell_size=1.0)


@pytest.mark.parametrize(
    ("grid", "dx", "dy"),
    [
        *((Grid(rows=4, cols=4, cell_size=1.0), dx, dy) for dx, dy in OBJECTS),
        (CORRIDOR, 0.5, 0.5),
        (CORRIDOR, 0.25, 0.25),
        (Grid(rows=2, cols=3, cell_size=1.0), 0.25, 0.25),
        (l_shaped_field(), 0.5, 0.25),
    ],
)
def test_the_revisit_charged_bound_is_below_the_optimum_from_any_start(grid, dx, dy):
    target = Target(dx=dx, dy=dy)
    best = optimum(grid, target, start="auto").expected_steps
    charged = revisit_charged_bound(grid, target)
    assert detection_time_bound(grid, target).any_walk <= charged <= best + 1e-9
    assert charged > 0.7 * best or dx == 1.0  # and not trivially low


def test_charging_cells_with_one_unexplored_neighbour_too_is_wrong_and_caught():
    # A cell entered with one unexplored neighbour may leave to it: charging it a revisit (and
    # letting only cells with two carry two edges, their two least) puts the bound above the
    # exact optimum of a corridor, where every cell but the start has at most one.
    target = Target(dx=0.5, dy=0.5)
    caps = _caps(CORRIDOR, target, None)
    wrong = replace(caps, toward=caps.toward[:, :2].sum(-1, keepdims=True))
    best = optimum(CORRIDOR, target, start="auto").expected_steps
    assert _charged_sum(caps) <= best
    assert _charged_sum(wrong) > 1.03 * best


@settings(max_examples=30, deadline=None)
@given(
    rows=st.integers(1, 7),
    cols=st.integers(2, 7),
    seed=st.integers(0, 2**32 - 1),
    size=st.sampled_from([(0.25, 0.25), (0.5, 0.5), (0.9, 0.4)]),
)
def test_no_walk_with_revisits_beats_the_revisit_charged_bound(rows, cols, seed, size):
    # random walks from a random start: at each step a random unexplored neighbour if there
    # is one, else a shortest way (through explored cells) to a random unexplored cell
    grid = Grid(rows=rows, cols=cols, cell_size=1.0)
    rng = np.random.default_rng(seed)
    seen = np.zeros((rows, cols), dtype=bool)
    here = (int(rng.integers(rows)), int(rng.integers(cols)))
    seen[here], cells = True, [here]
    while not seen.all():
        fresh = [y for y in _around(here, rows, cols) if not seen[y]]
        if fresh and rng.random() < 0.8:
            way = [fresh[rng.integers(len(fresh))]]
        else:
            left = np.argwhere(~seen)
            way = _way(here, tuple(int(v) for v in left[rng.integers(len(left))]), rows, cols)
        for cell in way:
            seen[cell] = True
            cells.append(cell)
        here = cells[-1]
    target = Target(dx=size[0], dy=size[1])
    value = expected_sum(block_model(grid, target).probabilities(np.array(cells)))
    assert revisit_charged_bound(grid, target) <= value + 1e-9


def _around(cell, rows, cols):
    r, c = cell
    near = ((r, c + 1), (r + 1, c), (r, c - 1), (r - 1, c))
    return [(i, j) for i, j in near if 0 <= i < rows and 0 <= j < cols]


def _way(start, goal, rows, cols):
    """A shortest grid path from start to goal (its cells after start): rows, then columns."""
    (r, c), way = start, []
    while (r, c) != goal:
        if r != goal[0]:
            r += 1 if goal[0] > r else -1
        else:
            c += 1 if goal[1] > c else -1
        way.append((r, c))
    return way


@pytest.mark.parametrize(
    ("grid", "dx", "dy"),
    [
        (Grid(rows=3, cols=3, cell_size=1.0), 0.5, 0.5),
        (Grid(rows=2, cols=5, cell_size=1.0), 0.9, 0.4),
        (l_shaped_field(), 0.25, 0.25),
    ],
)
def test_the_dynamic_program_finds_the_cheapest_sequence_of_dead_ends(grid, dx, dy):
    # every sequence of dead ends (D) and other cells (N) for cells 2 .. n, costed directly
    caps = _caps(grid, Target(dx=dx, dy=dy), None)
    n = len(caps.own)
    own_low = np.concatenate([[0.0], np.cumsum(np.sort(caps.own))])
    leave_low = np.concatenate([[0.0], np.cumsum(np.sort(caps.leave))])

    def g(k, m):
        return max(caps.total - caps.any_walk[k - 1], own_low[n - k] + leave_low[m])

    costs = []
    for dead in itertools.product((False, True), repeat=n - 1):  # cells 2 .. n
        left = [sum(not d for d in dead[k - 1 :]) for k in range(1, n)]  # N among k+1 .. n
        cost = sum(g(k, left[k - 1]) for k in range(1, n))
        cost += sum(g(k, left[k - 1]) for k in range(2, n) if dead[k - 2])  # revisit after k
        costs.append(cost)
    assert _charged_sum(caps) == pytest.approx(min(costs), rel=1e-12)
    assert min(costs) < costs[0]  # a dead end somewhere is cheaper than none
