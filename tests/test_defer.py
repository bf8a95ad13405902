import numpy as np

from robosurvey.coverage.blocks import block_model, expected_sum
from robosurvey.coverage.grid import Grid, Target, check_cells
from robosurvey.coverage.planners import plan
from robosurvey.coverage.planners.defer import defer_hop_cells
from robosurvey.coverage.planners.lawnmower import boustrophedon
from robosurvey.coverage.planners.probabilistic import strip_layout


def expected(cells, grid, target):
    return expected_sum(block_model(grid, target).probabilities(cells))


def revisits_before(cells, step):
    """Steps before ``step`` that enter a cell already visited."""
    flat = [tuple(c) for c in cells[:step].tolist()]
    return len(flat) - len(set(flat))


def covers(cells, grid):
    seen = np.zeros(grid.shape, dtype=bool)
    seen[cells[:, 0], cells[:, 1]] = True
    return bool((seen == grid.free_mask()).all())


def test_deferring_a_strips_end_cell_shortens_each_hop_and_lowers_e_t():
    grid, target = Grid(rows=16, cols=16, cell_size=1.0), Target(dx=0.5, dy=0.5)
    strips = strip_layout(grid.free_mask(), (0, 0), parity=1, sense=1, spacing=2)
    deferred = defer_hop_cells(strips, grid.free_mask())
    check_cells(deferred, grid, start=(0, 0))
    assert covers(deferred, grid)
    # phase three's seven hops take one move through explored cells instead of two: the seven
    # end cells left out (in the columns next to the border ring) are entered last
    first = sorted(
        {tuple(c): k for k, c in reversed(list(enumerate(deferred.tolist())))}.items(),
        key=lambda item: item[1],
    )
    late = first[-7:]
    assert {col for (_, col), _ in late} == {1, 14}
    assert all(row % 2 == 0 for (row, _), _ in late)  # the strips swept last
    assert revisits_before(strips, len(strips)) == 16
    assert revisits_before(deferred, late[0][1]) == 10  # 2 + 7 hops of one, and the tour's first
    assert (
        expected(deferred, grid, target) < expected(strips, grid, target) - 0.5
    )  # 89.13 -> 88.60
    # the planner keeps it: at or below both
    planned = expected(plan("probabilistic", grid, target), grid, target)
    assert planned <= expected(deferred, grid, target) + 1e-9


def test_deferring_loses_when_the_prior_sits_on_the_deferred_cells():
    prior = np.ones((16, 16))
    prior[:, [1, 14]] = 30.0  # the columns of the strips' end cells
    grid = Grid(rows=16, cols=16, cell_size=1.0, prior=prior)
    target = Target(dx=0.5, dy=0.5)
    strips = strip_layout(grid.free_mask(), (0, 0), parity=1, sense=1, spacing=2)
    deferred = defer_hop_cells(strips, grid.free_mask())
    assert (
        expected(deferred, grid, target) > expected(strips, grid, target) + 0.5
    )  # 75.75 -> 76.68
    planned = expected(plan("probabilistic", grid, target), grid, target)
    assert planned <= min(expected(deferred, grid, target), expected(strips, grid, target))


def test_a_walk_without_hops_is_returned_as_it_is():
    cells = boustrophedon(5, 7)
    assert defer_hop_cells(cells, np.ones((5, 7), dtype=bool)) is cells


def test_deferred_walks_stay_on_a_mask_and_cover_it():
    free = np.ones((14, 18), dtype=bool)
    free[5:9, 6:10] = False  # a pond
    free[0, :4] = False  # a notch in the border
    grid = Grid(rows=14, cols=18, cell_size=1.0, free=free)
    for parity in (0, 1):
        for spacing in (2, 4):
            start = (1, 0)
            strips = strip_layout(free, start, parity=parity, sense=1, spacing=spacing)
            deferred = defer_hop_cells(strips, free)
            check_cells(deferred, grid, start=start)
            assert covers(deferred, grid)
