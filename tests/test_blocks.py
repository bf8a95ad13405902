import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.coverage.blocks import (
    CENTRE,
    block_model,
    block_model_support,
    expected_sum,
    uncovered_table,
)
from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.planners import PLANNERS, plan
from robosurvey.coverage.planners.walks import components
from robosurvey.errors import InputError


def random_walk(free, start, rng, steps):
    """A random 4-neighbour walk over free cells (revisits allowed)."""
    walk = [start]
    for _ in range(steps):
        r, c = walk[-1]
        options = [
            (r + dr, c + dc)
            for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0))
            if 0 <= r + dr < free.shape[0] and 0 <= c + dc < free.shape[1] and free[r + dr, c + dc]
        ]
        if not options:
            break
        walk.append(options[rng.integers(len(options))])
    return np.array(walk)


@settings(max_examples=20, deadline=None)
@given(
    rows=st.integers(1, 7),
    cols=st.integers(1, 7),
    seed=st.integers(0, 2**31),
    dx=st.sampled_from([0.0, 0.25, 0.5, 0.9, 1.0]),
    dy=st.sampled_from([0.0, 0.25, 0.4, 1.0]),
    r=st.sampled_from([0.5, 0.7, 0.8]),
    prior=st.booleans(),
)
def test_the_block_model_equals_the_exact_model(rows, cols, seed, dx, dy, r, prior):
    rng = np.random.default_rng(seed)
    mask = rng.random((rows, cols)) < 0.8
    mask.flat[rng.integers(mask.size)] = True
    free = np.zeros_like(mask)
    for row, a, b in components(mask)[0]:
        free[row, a : b + 1] = True
    weights = rng.random((rows, cols)) ** 2 if prior else None
    if weights is not None and not (weights * free).sum() > 0:
        weights = None
    grid = Grid(rows=rows, cols=cols, cell_size=0.3, free=free, prior=weights)
    target = Target.in_cells(dx, dy, cell_size=0.3)
    if block_model_support(grid, target, r * 0.3) is not None:
        return
    start = tuple(int(v) for v in np.argwhere(free)[rng.integers(free.sum())])
    cells = random_walk(free, start, rng, 3 * rows * cols)
    exact = detection_probabilities(cells, grid, target, sensor_range=r * 0.3)
    blocks = block_model(grid, target, r * 0.3).probabilities(cells)
    np.testing.assert_allclose(blocks, exact, rtol=0, atol=1e-12)


def test_the_block_model_on_every_planner_with_a_pond_and_a_prior():
    free = np.ones((7, 9), dtype=bool)
    free[2:4, 3:6] = False
    prior = np.linspace(1.0, 5.0, 63).reshape(7, 9)
    grid = Grid(rows=7, cols=9, cell_size=1.0, free=free, prior=prior)
    target = Target(dx=0.9, dy=0.4)
    model = block_model(grid, target)
    for name in PLANNERS:
        cells = plan(name, grid, target, beam=0)
        exact = detection_probabilities(cells, grid, target)
        np.testing.assert_allclose(model.probabilities(cells), exact, rtol=0, atol=1e-12)
        # every object is found, so E[T] is the sum of the undetected probability before moves
        assert expected_sum(exact) == pytest.approx(
            float(np.dot(np.arange(len(exact)), exact)), abs=1e-9
        )


@pytest.mark.parametrize(("dx", "dy"), [(0.5, 0.25), (1.0, 1.0), (0.0, 0.0)])
def test_the_table_is_one_when_nothing_is_explored_and_shrinks_as_more_is(dx, dy):
    table = uncovered_table(0.5, dx, dy, 128)
    assert table[0] == pytest.approx(1.0, abs=1e-15)
    patterns = np.arange(512)
    assert np.all(table[(patterns >> CENTRE) & 1 == 1] == 0)
    for bit in range(9):
        more = patterns | (1 << bit)
        assert np.all(table[more] <= table + 1e-15)  # exploring more never uncovers anything
    if dx == dy == 0:  # a point is seen only from its own cell
        np.testing.assert_array_equal(table, ((patterns >> CENTRE) & 1 == 0).astype(float))
    else:  # a neighbour's node square sees the objects that protrude into it
        assert table[1 << 5] < 1


def test_cases_outside_the_block_model_are_named():
    grid = Grid(rows=4, cols=4, cell_size=1.0)
    assert "below half a cell" in block_model_support(grid, Target(dx=0.5, dy=0.5), 0.3)
    assert "1.5 cells" in block_model_support(grid, Target(dx=1.5, dy=1.5), 0.5)
    assert block_model_support(grid, Target(dx=1.4, dy=1.4), 0.5) is None
    with pytest.raises(InputError, match="does not apply"):
        block_model(grid, Target(dx=0.5, dy=0.5), 0.3)
