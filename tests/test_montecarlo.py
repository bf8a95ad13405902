import numpy as np
import pytest

from robosurvey.coverage.exact import detection_cdf, detection_probabilities
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.montecarlo import empirical_cdf, simulate_detections
from robosurvey.coverage.objects import random_objects
from robosurvey.coverage.planners import plan
from robosurvey.errors import InputError

CASES = [
    # rows, cols, planner, dx, dy (cells), sensor range (cells)
    (2, 3, "lawnmower", 0.5, 0.25, 0.5),
    (5, 6, "probabilistic", 0.5, 0.25, 0.5),
    (8, 8, "floodfill", 1.0, 1.0, 0.5),
    (4, 5, "lawnmower", 0.5, 0.25, 0.3),
    (4, 4, "probabilistic", 0.0, 0.0, 0.35),
    (3, 6, "floodfill", 1.2, 0.2, 0.8),
]
TRIALS = 200_000


@pytest.mark.parametrize(("rows", "cols", "name", "dx", "dy", "r"), CASES)
def test_exact_cdf_and_monte_carlo_agree_within_four_standard_errors(rows, cols, name, dx, dy, r):
    s = 0.3
    grid = Grid(rows=rows, cols=cols, cell_size=s)
    target = Target.in_cells(dx, dy, cell_size=s)
    cells = plan(name, grid, target, sensor_range=r * s, beam=0)
    exact = detection_cdf(cells, grid, target, sensor_range=r * s)
    result = simulate_detections(cells, grid, target, trials=TRIALS, sensor_range=r * s, rng=7)
    empirical = empirical_cdf(result, len(cells))
    sigma = np.sqrt(np.clip(exact * (1 - exact), 0, None) / TRIALS) + 1e-12
    assert np.all(np.abs(empirical - exact) <= 4 * sigma + 1e-9)
    # and the expected detection step lies in its confidence interval (4 sigma wide here)
    p = detection_probabilities(cells, grid, target, sensor_range=r * s)
    mean_exact = np.dot(np.arange(len(p)), p) / p.sum()
    mean, lo, hi = result.expected()
    assert abs(mean - mean_exact) <= 4 * (hi - lo) / (2 * 1.96)
    assert result.detected_fraction == pytest.approx(exact[-1], abs=4 * np.sqrt(0.25 / TRIALS))


def test_a_seed_fixes_the_objects():
    grid = Grid(rows=4, cols=4, cell_size=1.0)
    cells = plan("lawnmower", grid)
    target = Target(dx=0.5, dy=0.25)
    a = simulate_detections(cells, grid, target, trials=100_000, rng=3)
    b = simulate_detections(cells, grid, target, trials=100_000, rng=np.random.default_rng(3))
    c = simulate_detections(cells, grid, target, trials=100_000, rng=4)
    np.testing.assert_array_equal(a.steps, b.steps)
    assert not np.array_equal(a.steps, c.steps)


def test_trials_must_be_positive():
    grid = Grid(rows=2, cols=2)
    with pytest.raises(InputError, match="trials must be a positive integer, got 0"):
        simulate_detections(plan("lawnmower", grid), grid, Target(dx=0, dy=0), trials=0)


# a 5 x 6 field with three blocked cells and a prior that varies 1000-fold, and a walk over
# it with revisits; sensor ranges below, at and above S / 2
MASK = np.ones((5, 6), dtype=bool)
MASK[2, 2] = MASK[2, 3] = MASK[0, 5] = False
PRIOR = np.random.default_rng(0).random((5, 6)) ** 3
WALK = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (1, 4), (1, 5), (2, 5), (2, 4), (3, 4), (3, 3)]
WALK += [(3, 2), (3, 1), (2, 1), (1, 1), (1, 2), (1, 3), (1, 2), (1, 1), (1, 0), (2, 0), (3, 0)]
WALK += [(4, 0), (4, 1), (4, 2), (4, 3), (4, 4), (4, 5), (3, 5)]


@pytest.mark.parametrize(("dx", "dy", "r"), [(0.5, 0.25, 0.5), (1.0, 1.0, 0.5), (0.5, 0.25, 0.3)])
def test_exact_and_monte_carlo_agree_with_a_prior_and_obstacles(dx, dy, r):
    s = 0.3
    grid = Grid(rows=5, cols=6, cell_size=s, free=MASK, prior=PRIOR)
    target = Target.in_cells(dx, dy, cell_size=s)
    cells = np.array(WALK)
    exact = detection_cdf(cells, grid, target, sensor_range=r * s)
    result = simulate_detections(cells, grid, target, trials=TRIALS, sensor_range=r * s, rng=11)
    empirical = empirical_cdf(result, len(cells))
    sigma = np.sqrt(np.clip(exact * (1 - exact), 0, None) / TRIALS) + 1e-12
    assert np.all(np.abs(empirical - exact) <= 4 * sigma + 1e-9)
    # the prior matters: the uniform model's curve is far outside the same band
    uniform = detection_cdf(cells, Grid(rows=5, cols=6, cell_size=s, free=MASK), target)
    assert np.max(np.abs(empirical - uniform) / sigma) > 20


def test_objects_are_drawn_from_the_prior():
    grid = Grid(rows=5, cols=6, cell_size=1.0, free=MASK, prior=PRIOR)
    objects = random_objects(grid, 200_000, np.random.default_rng(5))
    counts = np.zeros((5, 6))
    np.add.at(counts, (objects[:, 1].astype(int), objects[:, 0].astype(int)), 1)
    w = grid.cell_weights()
    sigma = np.sqrt(w * (1 - w) / len(objects))
    assert np.all(np.abs(counts / len(objects) - w) <= 4 * sigma + 1e-12)
    assert counts[~MASK].sum() == 0


def test_a_sliver_left_by_the_octagons_is_clipped_and_the_model_still_agrees():
    # Found by hypothesis (tests/test_scoring.py): on this mask, with a prior, a 1.4 x 0.6
    # object and R = 0.3 S, the difference of octagons leaves a three-point sliver ring on
    # which GEOS's clip_by_rect raises; the exact model now clips that one by the full overlay
    rows = ["...#####", "....###.", ".....#..", "........", "........", "........"]
    free = np.array([[c == "." for c in row] for row in rows])
    grid = Grid(
        rows=6, cols=8, cell_size=1.0, free=free, prior=np.where(free, 1.0 + np.arange(8), 0)
    )
    # the walk, two digits (row, column) a cell
    digits = (
        "2120304050515253545556574737271727263635342423131202010010112131414243444546363534333222"
    )
    walk = np.array([int(v) for v in digits]).reshape(-1, 2)
    target = Target(dx=1.4, dy=0.6)
    exact = detection_cdf(walk, grid, target, sensor_range=0.3)
    result = simulate_detections(walk, grid, target, trials=TRIALS, sensor_range=0.3, rng=11)
    empirical = empirical_cdf(result, len(walk))
    sigma = np.sqrt(np.clip(exact * (1 - exact), 0, None) / TRIALS) + 1e-12
    assert np.all(np.abs(empirical - exact) <= 4 * sigma + 1e-9)
    assert exact[-1] == pytest.approx(1.0, abs=1e-12)  # every free cell is entered
