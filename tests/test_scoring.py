"""Scoring only what a try changes: the models' ``from_step``, ``ExpectedTime.changed``, and
walks that go on from a shared prefix (``walk_through(..., walked=...)``, ``Walk.along``)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.coverage.blocks import block_model, block_model_support
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.planners import plan
from robosurvey.coverage.planners.defer import _order, walk_through
from robosurvey.coverage.planners.registry import PlanRequest
from robosurvey.coverage.planners.scoring import ExpectedTime, expected_time
from robosurvey.coverage.planners.walks import Walk, components
from robosurvey.errors import PathError
from robosurvey.robot import PAPER_ROBOT

OBJECTS = [(0.0, 0.0), (0.25, 0.25), (0.5, 0.5), (0.9, 0.4), (1.0, 1.0), (1.4, 0.6), (2.0, 1.0)]


@st.composite
def fields(draw):
    """A rectangle, with or without round ponds (its largest 4-connected part kept), with or
    without a prior, and a free start cell."""
    rows, cols = draw(st.integers(3, 10)), draw(st.integers(3, 10))
    rng = np.random.default_rng(draw(st.integers(0, 999)))
    r, c = np.mgrid[0:rows, 0:cols]
    free = np.ones((rows, cols), dtype=bool)
    for _ in range(draw(st.integers(0, 3))):
        cy, cx = rng.integers(rows), rng.integers(cols)
        free &= (r - cy) ** 2 + (c - cx) ** 2 > rng.integers(1, 3) ** 2
    if not free.any():
        free[0, 0] = True
    kept = np.zeros_like(free)
    for row, a, b in components(free)[0]:
        kept[row, a : b + 1] = True
    prior = rng.uniform(0.1, 2.0, size=(rows, cols)) if draw(st.booleans()) else None
    return Grid(rows=rows, cols=cols, cell_size=1.0, free=kept, prior=prior)


@st.composite
def tries(draw):
    """A request, a walk covering its field, and a try made from it as the planner makes
    them: its order of first visits changed from position q on (cells moved later or to the
    end), the walk rebuilt from there."""
    grid = draw(fields())
    dx, dy = draw(st.sampled_from(OBJECTS))
    cells_free = np.argwhere(grid.free_mask())
    start = tuple(int(v) for v in cells_free[draw(st.integers(0, len(cells_free) - 1))])
    request = PlanRequest(
        grid=grid,
        target=Target(dx=dx, dy=dy),
        sensor_range=draw(st.sampled_from([0.3, 0.5, 0.7])),
        start=start,
        robot=PAPER_ROBOT if draw(st.booleans()) else None,
    )
    name = draw(st.sampled_from(["lawnmower", "floodfill"]))
    base = plan(name, grid, request.target, start=start)
    order, steps, _ = _order(base)
    q = draw(st.integers(1, max(1, len(order) - 1)))
    rest = list(order[q:])
    moved = draw(st.permutations(rest)) if draw(st.booleans()) else rest[::-1]
    shared = steps[q - 1] + 1
    trial = walk_through(moved, grid.free_mask(), walked=base[:shared])
    return request, base, trial, shared


@settings(max_examples=50, deadline=None)
@given(case=tries())
def test_a_try_scored_from_where_it_leaves_the_walk_scores_as_the_whole(case):
    request, base, trial, shared = case
    score = ExpectedTime(request)
    full = expected_time(trial, request)
    assert score.changed(trial, base, shared) == pytest.approx(full, rel=1e-12, abs=0)
    assert score.changed(trial, base, shared) == score(trial)  # bit for bit, as it claims
    # the probabilities of the steps computed are the whole path's, bit for bit
    whole = score.probabilities(trial)
    later = score.probabilities(trial, from_step=shared)[shared:]
    np.testing.assert_array_equal(later, whole[shared:])
    # and those of the shared steps are the base walk's
    np.testing.assert_array_equal(score.probabilities(base)[:shared], whole[:shared])


def test_the_block_model_from_a_step_computes_only_the_steps_after_it():
    """Against the model of the whole path, on a 9 x 9 field with a prior; a path that
    differs from step 40 on has the same first 40 probabilities and other ones after."""
    grid = Grid(rows=9, cols=9, cell_size=1.0, prior=np.linspace(1, 3, 81).reshape(9, 9))
    target = Target(dx=0.9, dy=0.4)
    assert block_model_support(grid, target, None) is None
    model = block_model(grid, target)
    lawn = plan("lawnmower", grid, target)
    flood = plan("floodfill", grid, target)
    k = 40
    spliced = walk_through(_order(flood)[0], grid.free_mask(), walked=lawn[:k])
    whole = model.probabilities(spliced)
    later = model.probabilities(spliced, from_step=k)
    np.testing.assert_array_equal(later[k:], whole[k:])
    assert not later[:k].any()  # not computed: 0, as the exact model leaves them
    np.testing.assert_array_equal(model.probabilities(lawn)[:k], whole[:k])
    assert not np.array_equal(model.probabilities(lawn)[k:], whole[k : len(lawn)])
    assert whole.sum() == pytest.approx(1.0, abs=1e-12)


def test_changed_refuses_walks_that_do_not_share_the_prefix():
    grid = Grid(rows=5, cols=5, cell_size=1.0)
    request = PlanRequest(grid=grid, target=Target(dx=0.5, dy=0.5), sensor_range=0.5, start=(0, 0))
    lawn = plan("lawnmower", grid)
    flood = plan("floodfill", grid)
    score = ExpectedTime(request)
    # the two share their first 6 cells, (0, 0) .. (1, 4), not their 7th
    assert score.changed(flood, lawn, 6) == expected_time(flood, request)
    with pytest.raises(ValueError, match="do not share their first 7 cells"):
        score.changed(flood, lawn, 7)


@settings(max_examples=40, deadline=None)
@given(grid=fields(), data=st.data())
def test_a_walk_through_goes_on_from_its_own_prefix_as_it_would_have(grid, data):
    free = grid.free_mask()
    cells = np.argwhere(free)
    shuffled = data.draw(st.permutations(range(len(cells))))
    order = [tuple(int(v) for v in cells[i]) for i in shuffled]
    whole = walk_through(order, free)
    firsts, steps, _ = _order(whole)
    q = data.draw(st.integers(1, len(firsts)))
    shared = steps[q - 1] + 1
    rest = [cell for cell in order if cell not in set(firsts[:q])]
    np.testing.assert_array_equal(walk_through(rest, free, walked=whole[:shared]), whole)


def test_a_walk_along_cells_is_the_walk_that_stepped_through_them():
    free = np.ones((4, 5), dtype=bool)
    free[1, 2] = False
    path = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 2), (0, 1), (1, 1), (2, 1)]
    stepped = Walk(free, path[0])
    for cell in path[1:]:
        stepped.step(cell)
    along = Walk.along(free, np.array(path))
    assert along.position == stepped.position == (2, 1)
    assert along.heading == stepped.heading == (1, 0)
    assert along.remaining == stepped.remaining == 19 - 6
    np.testing.assert_array_equal(along.visited, stepped.visited)
    np.testing.assert_array_equal(along.cells(), stepped.cells())
    along.transfer_to((1, 3))
    stepped.transfer_to((1, 3))
    np.testing.assert_array_equal(along.cells(), stepped.cells())
    with pytest.raises(PathError, match="a walk to go on from enters a cell that is not free"):
        Walk.along(free, np.array([(0, 2), (1, 2)]))
