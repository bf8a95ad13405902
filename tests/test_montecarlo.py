import numpy as np
import pytest

from robosurvey.coverage.exact import detection_cdf, detection_probabilities
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.montecarlo import empirical_cdf, simulate_detections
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
    cells = plan(name, grid, target, sensor_range=r * s)
    exact = detection_cdf(cells, grid, target, sensor_range=r * s)
    result = simulate_detections(cells, grid, target, trials=TRIALS, sensor_range=r * s, rng=7)
    empirical = empirical_cdf(result, len(cells))
    sigma = np.sqrt(exact * (1 - exact) / TRIALS) + 1e-12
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
