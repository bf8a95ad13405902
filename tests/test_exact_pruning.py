"""The exact model's explored footprints pruned to what matters (``_relevant_boxes``) and its
regions cached: the same probabilities as the union of every explored footprint's octagon."""

import numpy as np
import pytest

import robosurvey.coverage.exact as exact
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.planners import plan

CACHED = ("_pattern_probability", "_pattern_cell_areas", "_new_region", "_mean_area_inside")


def _clear():
    for name in CACHED:
        getattr(exact, name).cache_clear()


def _every_footprint(boxes, new, reach):
    """What the model did before: every explored footprint of the window, merged."""
    return tuple(exact._merge_boxes(boxes))


def _cases():
    free = np.ones((6, 7), dtype=bool)
    free[2:4, 2:4] = False
    prior = np.add.outer(np.arange(6.0), np.arange(7.0)) + 1
    pond = Grid(rows=6, cols=7, cell_size=0.3, free=free, prior=prior)
    open_grid = Grid(rows=8, cols=8, cell_size=0.3)
    for grid, r, sides in [
        (open_grid, 1.0, (0.5, 0.25)),  # robosurvey mission --range 1m
        (open_grid, 0.4, (0.9, 0.4)),
        (open_grid, 0.1, (0.5, 0.5)),  # a footprint narrower than a cell: edge rectangles
        (pond, 0.5, (0.5, 0.25)),  # with a prior: the per-cell areas
    ]:
        target = Target.in_cells(*sides, cell_size=grid.cell_size)
        for name in ("lawnmower", "floodfill"):
            yield grid, target, r, plan(name, grid, target, sensor_range=r)


@pytest.mark.parametrize("case", list(_cases()), ids=lambda c: f"r={c[2]}")
def test_pruned_footprints_give_the_probabilities_of_every_footprint(case, monkeypatch):
    grid, target, r, cells = case
    _clear()
    pruned = exact.detection_probabilities(cells, grid, target, sensor_range=r)
    regions = exact._new_region.cache_info().currsize
    with monkeypatch.context() as m:
        m.setattr(exact, "_relevant_boxes", _every_footprint)
        _clear()
        every = exact.detection_probabilities(cells, grid, target, sensor_range=r)
        regions_before = exact._new_region.cache_info().currsize
    _clear()
    np.testing.assert_allclose(pruned, every, rtol=1e-13, atol=1e-16)
    steps = np.arange(len(cells))
    assert abs(pruned @ steps - every @ steps) <= 1e-12 * (every @ steps)
    if r >= 0.4:  # wide footprints: fewer distinct regions to compute
        assert regions < regions_before


def test_clipping_keeps_every_box_that_reaches_the_new_octagon():
    new = (0.0, 0.0, 1.0, 1.0)
    reach = 0.5
    far = (1.6, 0.0, 2.0, 1.0)  # 0.6 away: its octagon cannot meet the new one's
    near = (1.4, 0.0, 3.0, 1.0)  # 0.4 away, clipped at 1.5
    inside = (1.45, 0.2, 1.5, 0.8)  # held in the clipped near box
    assert exact._relevant_boxes([far, near, inside], new, reach) == ((1.4, 0.0, 1.5, 1.0),)
    assert exact._relevant_boxes([far], new, reach) == ()
