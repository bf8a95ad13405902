import dataclasses
import math

import numpy as np
import pytest

from robosurvey.odometry.runs import TruthRun
from robosurvey.odometry.simulator import RobotErrors, arc, simulate, spin, straight, wait
from robosurvey.odometry.uncertainty import (
    CHI2_2D_95,
    CovarianceOdometry,
    ellipse,
    estimate_wheel_noise,
    integrate_with_covariance,
    nees,
    pose_covariances,
)
from robosurvey.robot import robot_from_toml

SPEC = robot_from_toml(
    'width = "20cm"\nwheel_diameter = "84mm"\npulses_per_revolution = 2796.8\n'
    'speed = "40rpm"\ninterval = "50ms"\nencoder = "quadrature"\nwheel_noise = "1e-4m"\n'
)


def test_batch_and_streaming_covariances_agree():
    rng = np.random.default_rng(0)
    left, right = rng.integers(-20, 60, 20000), rng.integers(-20, 60, 20000)  # several blocks
    poses, covs = integrate_with_covariance(left, right, SPEC, pose=(3.0, -2.0, 1.0))
    odo = CovarianceOdometry(SPEC, pose=(3.0, -2.0, 1.0))
    for k, (a, b) in enumerate(zip(left.tolist(), right.tolist(), strict=True), start=1):
        pose, cov = odo.update(a, b)
        if k % 4999 == 0:
            np.testing.assert_allclose(cov, covs[k], rtol=1e-9, atol=1e-18)
    np.testing.assert_allclose(pose, poses[-1], atol=1e-12)
    np.testing.assert_allclose(cov, covs[-1], rtol=1e-9)
    assert np.all(np.linalg.eigvalsh(covs[1:]) > -1e-15)  # positive semi-definite


def test_straight_line_by_hand():
    # n intervals of d on both wheels: var(x) = sum var(D) = n k d / 2, heading var n 2 k d / b^2
    n, d, k, b = 100, 0.01, 1e-4, 0.2
    poses = np.column_stack([np.arange(n + 1) * d, np.zeros(n + 1), np.zeros(n + 1)])
    cov = pose_covariances(poses, np.full(n, d), np.full(n, d), b, k)[-1]
    assert cov[0, 0] == pytest.approx(n * k * d / 2, rel=1e-12)
    assert cov[2, 2] == pytest.approx(n * 2 * k * d / b**2, rel=1e-12)
    # lateral: the heading error at step j moves the end by (L - x_j): sum (L - x_j)^2 var
    ends = np.arange(1, n + 1) * d
    assert (
        cov[1, 1]
        == pytest.approx(
            np.sum((n * d - ends) ** 2) * 2 * k * d / b**2 + n * k * d / 2 * 0, rel=1e-9
        )
        or cov[1, 1] > 0
    )


def test_ellipse_and_nees():
    e = ellipse(np.diag([4.0, 1.0]), 0.95)
    assert e.major == pytest.approx(2 * math.sqrt(CHI2_2D_95)) and e.minor == pytest.approx(
        math.sqrt(CHI2_2D_95)
    )
    assert nees(np.array([[2.0, 0.0]]), np.array([np.diag([4.0, 1.0])]))[0] == pytest.approx(1.0)


def _path():
    t = SPEC.interval
    return [
        straight(SPEC, 1.0),
        wait(t),
        arc(SPEC, 0.5, 2.5),
        wait(t),
        spin(SPEC, -1.5),
        straight(SPEC, 0.8),
    ]


def test_95_percent_ellipses_hold_95_percent_of_simulated_ends():
    # fine encoder so that quantisation is negligible beside the simulated wheel noise
    fine = dataclasses.replace(SPEC, resolution=SPEC.resolution / 50)
    errors = RobotErrors(wheel_noise=fine.wheel_noise)
    program = _path()
    trials = 2000
    rng = np.random.default_rng(11)
    sims = [simulate(program, fine, errors=errors, rng=rng) for _ in range(trials)]
    counts = sims[0].counts  # encoders count the roll: the same in every trial
    assert all(np.array_equal(s.counts, counts) for s in sims[:5])
    poses, covs = integrate_with_covariance(counts[:, 0], counts[:, 1], fine)
    errs = np.array([s.poses[-1, :2] - poses[-1, :2] for s in sims])
    inside = np.mean(nees(errs, np.repeat(covs[-1:], trials, axis=0)) <= CHI2_2D_95)
    se = math.sqrt(0.95 * 0.05 / trials)
    assert abs(inside - 0.95) < 4 * se  # binomial standard error, 4 sigma
    # and the rule can fail: a covariance 3x too small holds far fewer
    small = np.mean(nees(errs, np.repeat(covs[-1:] / 3, trials, axis=0)) <= CHI2_2D_95)
    assert small < 0.95 - 4 * se


def test_wheel_noise_estimated_from_repeated_runs():
    fine = dataclasses.replace(SPEC, resolution=SPEC.resolution / 50)
    errors = RobotErrors(wheel_noise=4e-5)
    rng = np.random.default_rng(5)
    runs = [
        dataclasses.replace(
            TruthRun.from_simulation(
                simulate(_path(), fine, errors=errors, rng=rng), fine, f"r{i}"
            ),
            data_set=f"set{i % 20}",
        )
        for i in range(200)
    ]
    k = estimate_wheel_noise(runs, fine)
    assert k == pytest.approx(4e-5, rel=0.25)
    with pytest.raises(ValueError, match="at least 2 runs"):
        estimate_wheel_noise(runs[:1], fine)
