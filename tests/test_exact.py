import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.coverage import exact as exact_module
from robosurvey.coverage.exact import detection_cdf, detection_probabilities, minkowski_octagons
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.planners import PLANNERS, plan
from robosurvey.coverage.planners.walks import components


def test_minkowski_octagon_has_the_area_of_steiners_formula():
    # area(B + O) = area(B) + area(O) + (sum of the mixed terms) for one orientation:
    # a 2 x 1 box plus a 0.5 x 0.25 rectangle turned by a
    a = np.array([0.0, 0.3, 1.2, 2.0, 3.0])
    rings = minkowski_octagons((0.0, 0.0, 2.0, 1.0), 0.5, 0.25, a)
    areas = shapely.area(shapely.polygons(rings))
    c, s = np.abs(np.cos(a)), np.abs(np.sin(a))
    ex, ey = 0.5 * c + 0.25 * s, 0.5 * s + 0.25 * c  # full extents along x and y
    np.testing.assert_allclose(areas, 2 * 1 + 0.5 * 0.25 + 2 * ey + 1 * ex, rtol=1e-12)


def test_point_object_on_narrow_footprint_counts_rectangles_exactly():
    # R = 0.3 S: step 0 explores a 0.6 x 0.6 square, each move a 1.0 x 0.6 rectangle more
    grid = Grid(rows=2, cols=3, cell_size=1.0)
    cells = plan("lawnmower", grid)
    cdf = detection_cdf(cells, grid, Target(dx=0, dy=0), sensor_range=0.3)
    np.testing.assert_allclose(cdf, (0.36 + 0.6 * np.arange(6)) / 6, rtol=1e-12)


def test_a_move_into_open_ground_detects_a_cell_plus_the_mean_width_of_the_object():
    # Entering a cell whose surroundings are unexplored except the cell behind adds the
    # rectangle (B u P) + O minus P + O; by Steiner's formula averaged over orientations
    # (Cauchy), that is 1 + perimeter(O) / pi = 1 + 2 (dx + dy) / pi cell areas.
    grid = Grid(rows=7, cols=7, cell_size=1.0)
    cells = np.array([(0, 0), (1, 0), (2, 0), (3, 0), (3, 1), (3, 2), (3, 3), (3, 4)])
    for dx, dy in [(0.5, 0.25), (0.3, 0.0)]:
        p = detection_probabilities(cells, grid, Target(dx=dx, dy=dy), orientations=1024)
        assert p[6] * grid.n_free == pytest.approx(1 + 2 * (dx + dy) / math.pi, rel=1e-6)


@pytest.mark.parametrize(("rows", "cols"), [(2, 3), (5, 6)])
@pytest.mark.parametrize(("dx", "dy"), [(0.5, 0.25), (1.0, 1.0), (1.5, 0.1)])
def test_orientation_quadrature_error_is_below_1e_4(rows, cols, dx, dy):
    # The midpoint rule's error falls as the square of the spacing, so 1024 orientations are
    # 64 times closer to the integral than the default 128: their difference is the error.
    # (Measured: at most 7e-6 on these cases.)
    grid = Grid(rows=rows, cols=cols, cell_size=1.0)
    target = Target(dx=dx, dy=dy)
    for name in PLANNERS:
        cells = plan(name, grid, target, beam=0)
        coarse = detection_cdf(cells, grid, target)
        fine = detection_cdf(cells, grid, target, orientations=1024)
        assert np.max(np.abs(coarse - fine)) < 1e-4


@settings(max_examples=40, deadline=None)
@given(
    rows=st.integers(1, 9),
    cols=st.integers(1, 9),
    dx=st.sampled_from([0.0, 0.25, 0.5, 1.0]),
    dy=st.sampled_from([0.0, 0.25, 0.8]),
    r=st.sampled_from([0.5, 0.3, 0.8]),
    name=st.sampled_from(sorted(PLANNERS)),
    seed=st.one_of(st.none(), st.integers(0, 2**31)),
)
def test_cdf_is_monotone_in_unit_interval_and_reaches_one_when_everything_is_seen(
    rows, cols, dx, dy, r, name, seed
):
    free = prior = None
    if seed is not None:  # a random connected mask and a random prior
        rng = np.random.default_rng(seed)
        mask = rng.random((rows, cols)) < 0.8
        mask[0, 0] = True
        free = np.zeros_like(mask)
        for row, a, b in components(mask)[0]:
            free[row, a : b + 1] = True
        prior = rng.random((rows, cols)) + 0.01
    grid = Grid(rows=rows, cols=cols, cell_size=1.0, free=free, prior=prior)
    target = Target(dx=min(dx, cols), dy=min(dy, rows))
    cells = plan(name, grid, target, sensor_range=r, beam=0)
    p = detection_probabilities(cells, grid, target, sensor_range=r)
    assert np.all(p >= -1e-12)
    cdf = np.cumsum(p)
    assert cdf[-1] <= 1 + 1e-9
    if r >= 0.5:  # node squares tile the area: every object is found
        assert cdf[-1] == pytest.approx(1.0, abs=1e-9)


def test_transposed_grid_and_path_give_the_same_curve():
    grid, flipped = Grid(rows=5, cols=7, cell_size=1.0), Grid(rows=7, cols=5, cell_size=1.0)
    target = Target(dx=0.6, dy=0.2)
    cells = plan("floodfill", grid, target)
    np.testing.assert_allclose(
        detection_cdf(cells, grid, target),
        detection_cdf(cells[:, ::-1], flipped, target),
        atol=1e-12,
    )


def test_revisits_detect_nothing_new():
    grid = Grid(rows=1, cols=4, cell_size=1.0)
    cells = np.array([(0, 0), (0, 1), (0, 2), (0, 1), (0, 2), (0, 3)])
    p = detection_probabilities(cells, grid, Target(dx=0.5, dy=0.25))
    assert p[3] == 0 and p[4] == 0 and p[5] > 0


def test_scale_invariance_in_cell_units():
    target_cells = (0.5, 0.25)
    cdfs = []
    for s in (1.0, 0.3):
        grid = Grid(rows=4, cols=5, cell_size=s)
        target = Target.in_cells(*target_cells, cell_size=s)
        cdfs.append(detection_cdf(plan("lawnmower", grid), grid, target, sensor_range=0.4 * s))
    np.testing.assert_allclose(cdfs[0], cdfs[1], atol=1e-12)


def test_a_prior_that_is_the_same_everywhere_gives_the_uniform_numbers():
    grid = Grid(rows=5, cols=6, cell_size=0.3)
    flat = Grid(rows=5, cols=6, cell_size=0.3, prior=np.full((5, 6), 3.7))
    target = Target.in_cells(0.9, 0.4, cell_size=0.3)
    for name in PLANNERS:
        for r in (0.15, 0.09, 0.24):
            cells = plan(name, grid, target, sensor_range=r, beam=0)
            np.testing.assert_allclose(
                detection_probabilities(cells, flat, target, sensor_range=r),
                detection_probabilities(cells, grid, target, sensor_range=r),
                rtol=0,
                atol=1e-15,
            )


def test_a_prior_weights_each_cell_by_its_share_for_a_point_object():
    # with R = S / 2 a point object is found exactly when its cell is entered, so the
    # detection probabilities are the normalised prior in visiting order
    prior = np.arange(1.0, 7.0).reshape(2, 3)
    grid = Grid(rows=2, cols=3, cell_size=1.0, prior=prior)
    cells = plan("lawnmower", Grid(rows=2, cols=3, cell_size=1.0))
    p = detection_probabilities(cells, grid, Target(dx=0, dy=0))
    np.testing.assert_allclose(p, prior[cells[:, 0], cells[:, 1]] / prior.sum(), atol=1e-15)


def test_prior_pieces_add_up_to_the_whole_detected_area():
    # the per-cell pieces of one pattern sum to the area the uniform model clips in one piece
    grid = Grid(rows=6, cols=6, cell_size=1.0)
    target = Target(dx=0.9, dy=0.4)
    cells = plan("floodfill", grid, target)
    window = exact_module._window(False, 0.5, 0.9, 0.4, 128)
    reached = exact_module.first_steps(cells, grid)
    padded = exact_module._Padded.build(grid.free_mask(), reached, window.reach + 1)
    keys = exact_module._pattern_keys(
        window, np.arange(1, 20), cells, exact_module._ROTATIONS[(0, 1)], padded
    )
    for row in keys:
        key = tuple(int(v) for v in row)
        assert exact_module._pattern_cell_areas(window, key).sum() == pytest.approx(
            exact_module._pattern_probability(window, key), abs=1e-13
        )
