import dataclasses
import math

import numpy as np
import pytest

from robosurvey.errors import InputError
from robosurvey.odometry.runs import TruthRun
from robosurvey.odometry.simulator import RobotErrors, arc, simulate, spin, straight, wait
from robosurvey.odometry.truth_error import (
    TruthError,
    clock_drift,
    clock_offset,
    estimate_truth_error,
    jitter,
    retimed,
    spin_offset,
    yaw_offsets,
)
from robosurvey.odometry.uncertainty import (
    CHI2_2D_95,
    EllipseCoverage,
    integrate_with_covariance,
    nees,
    position_blocks,
)
from robosurvey.robot import robot_from_toml

SPEC = robot_from_toml(
    'width = "20cm"\nwheel_diameter = "84mm"\npulses_per_revolution = 2796.8\n'
    'speed = "40rpm"\ninterval = "50ms"\nencoder = "quadrature"\n'
)
FINE = dataclasses.replace(SPEC, resolution=SPEC.resolution / 50, wheel_noise=1e-6)


def _marked(run: TruthRun, offset) -> TruthRun:
    """``run`` whose truth follows a marker ``offset`` (robot frame) off the axle centre,
    referred to its start as OptiOdom's truth is."""
    o = np.asarray(offset, dtype=float)
    th = run.truth[:, 2]
    c, s = np.cos(th), np.sin(th)
    marker = run.truth[:, :2] + np.column_stack([c * o[0] - s * o[1], s * o[0] + c * o[1]])
    truth = run.truth.copy()
    truth[:, :2] = marker - (marker[0] - run.truth[0, :2])
    return dataclasses.replace(run, truth=truth)


def test_moments_match_the_hand_derived_cases():
    t = np.arange(5) * 0.05
    # half a turn on the spot: R(pi) - R(0) = -2 I, so the mean is -2 o and the covariance 4 S
    spin_poses = np.column_stack([np.zeros(5), np.zeros(5), np.linspace(0, math.pi, 5)])
    s = np.array([[4e-6, 1e-6], [1e-6, 1e-6]])
    model = TruthError(
        marker_offset=(1e-3, 2e-3),
        marker_covariance=((4e-6, 1e-6), (1e-6, 1e-6)),
        position_sd=1e-4,
    )
    mean, cov = model.moments(spin_poses, t)
    np.testing.assert_allclose(mean[-1], [-2e-3, -4e-3], atol=1e-15)
    np.testing.assert_allclose(cov[-1], 4 * s + 2e-8 * np.eye(2), rtol=1e-12)
    # a quarter turn: R(pi/2) - I = [[-1, -1], [1, -1]], so o = (a, b) gives (-a - b, a - b)
    np.testing.assert_allclose(mean[2], [-3e-3, -1e-3], atol=1e-15)
    np.testing.assert_allclose(cov[0], np.zeros((2, 2)))  # the start is the truth's origin
    # a straight at 0.2 m/s along x: the clock offset shifts the truth by v d, its scatter
    # gives (sd v)^2 along the motion; the start heading's error turns the path about the
    # start, sd_h^2 x^2 across it; a yaw offset alpha moves the truth alpha x to the left,
    # with sd_alpha^2 x^2 more across
    line = np.column_stack([0.2 * t, np.zeros(5), np.zeros(5)])
    model = TruthError(clock_offset=0.02, clock_sd=0.03, heading_sd=1e-3, yaw_offset=6e-3)
    mean, cov = model.moments(line, t)
    np.testing.assert_allclose(mean, np.column_stack([np.full(5, 0.2 * 0.02), 6e-3 * 0.2 * t]))
    x = 0.2 * t[3]
    np.testing.assert_allclose(cov[3], [[(0.03 * 0.2) ** 2, 0], [0, (1e-3 * x) ** 2]], atol=1e-18)
    wider = dataclasses.replace(model, yaw_sd=2e-3).moments(line, t)[1]
    np.testing.assert_allclose(wider[3] - cov[3], [[0, 0], [0, (2e-3 * x) ** 2]], atol=1e-18)
    # an exact truth adds nothing
    mean, cov = TruthError().moments(line, t)
    assert not mean.any() and not cov.any()


def test_a_truth_error_is_checked():
    with pytest.raises(InputError, match="marker_covariance"):
        TruthError(marker_covariance=((1.0, 0.0), (0.0, -1.0)))
    # the one covariance rule (robosurvey.covariances): symmetric to a relative 1e-9, so a
    # 3 % asymmetry at a marker covariance's size is refused ...
    with pytest.raises(InputError, match="marker_covariance must be symmetric"):
        TruthError(marker_covariance=((4e-7, 3e-7), (3e-7 + 9e-9, 5e-7)))
    with pytest.raises(InputError, match="2 x 2"):
        TruthError(marker_covariance=np.eye(3))
    # ... and rounding below zero is judged against the largest eigenvalue
    rounded = TruthError(marker_covariance=((1.0, 0.0), (0.0, -1e-12)))
    assert rounded.marker_covariance == ((1.0, 0.0), (0.0, -1e-12))
    with pytest.raises(InputError, match="clock_sd"):
        TruthError(clock_sd=-1.0)
    with pytest.raises(InputError, match="poses must be"):
        TruthError().moments(np.zeros((3, 2)), np.zeros(3))


def _spin_runs(count, offsets, rng):
    program = [wait(0.5), spin(FINE, math.pi), wait(0.5)]
    errors = RobotErrors(wheel_noise=FINE.wheel_noise)
    runs = []
    for i in range(count):
        sim = simulate(program, FINE, errors=errors, rng=rng)
        run = TruthRun.from_simulation(sim, FINE, f"spin {i}")
        runs.append(_marked(run, offsets[i]))
    return runs


def test_simulated_truth_with_a_marker_offset_is_covered_only_with_its_term():
    # each run's marker is off the rotation centre by a draw from N(mu, S); half a turn on
    # the spot moves the truth by about -2 o, four times the odometry's own ellipse
    rng = np.random.default_rng(3)
    mu, s = np.array([1e-3, 5e-4]), np.diag([1e-3, 4e-4]) ** 2
    trials = 600
    offsets = rng.multivariate_normal(mu, s, size=trials)
    runs = _spin_runs(trials, offsets, rng)
    model = TruthError(
        marker_offset=(mu[0], mu[1]), marker_covariance=((s[0, 0], 0.0), (0.0, s[1, 1]))
    )
    counts = [0, 0]
    for run in runs:
        poses, covs = integrate_with_covariance(
            run.ticks[:, 0], run.ticks[:, 1], FINE, wheel_noise=FINE.wheel_noise
        )
        error = run.truth[-1:, :2] - poses[-1:, :2]
        mean, spread = model.moments(poses, run.times)
        with_term = nees(error - mean[-1:], position_blocks(covs[-1:]) + spread[-1:])
        counts[0] += int(with_term[0] <= CHI2_2D_95)
        counts[1] += int(nees(error, covs[-1:])[0] <= CHI2_2D_95)
    held, without = (EllipseCoverage(inside=c, trials=trials) for c in counts)
    assert held.consistent, held.fraction
    assert not without.consistent and without.fraction < 0.5, without.fraction
    # the spin estimator recovers each run's offset
    np.testing.assert_allclose(spin_offset(runs[0], FINE), offsets[0], atol=1e-4)


def test_truth_error_estimated_from_simulated_sets():
    # two sets with known marker offsets, and a run whose truth runs 30 ms ahead
    rng = np.random.default_rng(4)
    a = [dataclasses.replace(r, data_set="a") for r in _spin_runs(2, [(1e-3, 0)] * 2, rng)]
    b = [dataclasses.replace(r, data_set="b") for r in _spin_runs(2, [(3e-3, 1e-3)] * 2, rng)]
    model = estimate_truth_error([*a, *b], FINE)
    np.testing.assert_allclose(model.marker_offset, (2e-3, 5e-4), atol=1e-4)
    # the covariance of two sets' offsets (1, 0) and (3, 1) mm, times 1 + 1/2 (each set's
    # estimate off by the wheel noise, about 0.1 mm)
    expected = np.cov(np.array([[1e-3, 0], [3e-3, 1e-3]]).T) * 1.5
    np.testing.assert_allclose(model.marker_covariance, expected, atol=2e-7)  # of 0.75-3e-6
    assert model.position_sd < 1e-15 and model.heading_sd < 1e-15  # the simulated truth is exact
    program = [wait(1), straight(FINE, 0.5), wait(1), straight(FINE, 0.5), wait(1)]
    run = TruthRun.from_simulation(simulate(program, FINE, rng=5), FINE, "line")
    late = retimed(run, -0.03)  # the truth at t is the true pose at t + 30 ms
    d, se = clock_offset(late, FINE)
    assert d == pytest.approx(0.03, abs=2e-3) and se < 2e-3
    assert abs(clock_offset(run, FINE)[0]) < 2e-3
    # retiming a truth that moves at 0.2 m/s by d moves it back by 0.2 d (held at the ends)
    t = np.arange(11) * 0.05
    moving = dataclasses.replace(
        run, times=t, truth=np.column_stack([0.2 * t, np.zeros(11), 0.1 * t]), ticks=run.ticks[:10]
    )
    shifted = retimed(moving, 0.03).truth
    np.testing.assert_allclose(shifted[1:], moving.truth[1:] - 0.03 * np.array([0.2, 0, 0.1]))
    np.testing.assert_allclose(shifted[0], moving.truth[0])


def test_clock_drift_recovers_a_known_rate():
    # a free-path-like run: starts, stops and turns of both signs over about 40 s
    program = [wait(1)]
    for k in range(6):
        program += [straight(FINE, 0.4), arc(FINE, 0.3, (-1) ** k * 1.5), wait(0.5)]
    run = TruthRun.from_simulation(simulate(program, FINE, rng=8), FINE, "free-like")
    span = run.times[-1] - run.times[0]
    assert span > 30
    # the truth at t is the true pose at t + 20 ms + 2 ms/s (t - t_mid): a lag of 20 +- 40 ms
    t_mid = run.times.mean()
    true_time = run.times + 0.02 + 2e-3 * (run.times - t_mid)
    drifting = dataclasses.replace(
        run,
        truth=np.column_stack(
            [np.interp(true_time, run.times, c) for c in np.unwrap(run.truth, axis=0).T]
        ),
    )
    d, rate, se_d, se_rate = clock_drift(drifting, FINE)
    assert d == pytest.approx(0.02, abs=2e-3) and rate == pytest.approx(2e-3, abs=2e-4)
    assert se_d < 2e-3 and se_rate < 2e-4
    # the offset alone finds the mean lag and not the drift; the exact truth has neither
    assert clock_offset(drifting, FINE)[0] == pytest.approx(0.02, abs=3e-3)
    d0, rate0, _, _ = clock_drift(run, FINE)
    assert abs(d0) < 2e-3 and abs(rate0) < 2e-4

    # moving the truth back onto the encoders' clock undoes the drift (up to the linear
    # interpolation's error at the speed steps, v dt / 4 = 2.5 mm); the offset alone does not
    def rms(truth):
        return float(np.sqrt(np.mean((truth[:, :2] - run.truth[:, :2]) ** 2)))

    before = rms(drifting.truth)
    assert rms(retimed(drifting, d, rate).truth) < 0.1 * before
    assert rms(retimed(drifting, clock_offset(drifting, FINE)[0]).truth) > 0.4 * before
    # a run that never moves determines neither
    still = TruthRun.from_simulation(simulate([wait(3)], FINE, rng=1), FINE, "still")
    assert clock_drift(still, FINE)[2:] == (math.inf, math.inf)


def test_retimed_with_a_rate_is_hand_derived():
    # a truth moving at 0.2 m/s: retimed by offset d and rate r it is the recorded truth at
    # q = (t - d + r t_mid) / (1 + r)
    t = np.arange(21) * 0.05
    run = TruthRun(
        name="line",
        ticks=np.zeros((20, 2), dtype=np.int64),
        truth=np.column_stack([0.2 * t, np.zeros(21), np.zeros(21)]),
        times=t,
    )
    d, r = 0.01, 0.05
    q = (t - d + r * 0.5) / (1 + r)
    inside = (q >= 0) & (q <= 1)
    np.testing.assert_allclose(retimed(run, d, r).truth[inside, 0], 0.2 * q[inside], atol=1e-15)
    still = (t >= d) & (t <= 1 + d)  # no rate: the recorded truth at t - d
    np.testing.assert_allclose(retimed(run, d).truth[still, 0], 0.2 * (t - d)[still], atol=1e-15)


def test_jitter_is_the_scatter_in_stops():
    rng = np.random.default_rng(6)
    program = [wait(2), straight(FINE, 0.3), wait(2)]
    run = TruthRun.from_simulation(simulate(program, FINE, rng=rng), FINE, "r")
    truth = run.truth.copy()
    truth += rng.normal(0, [2e-4, 2e-4, 1e-3], size=truth.shape)
    position, heading = jitter([dataclasses.replace(run, truth=truth)])
    assert position == pytest.approx(2e-4, rel=0.15) and heading == pytest.approx(1e-3, rel=0.15)


def test_yaw_offset_is_the_direction_of_travel_in_the_truths_frame():
    # the truth's positions turned by alpha about the start, its headings not: on every
    # straight the robot drives alpha to the left of the truth's heading
    program = [wait(1), straight(FINE, 0.6), wait(1), spin(FINE, math.pi / 2), wait(1)]
    program += [straight(FINE, -0.4), wait(1)]
    rng = np.random.default_rng(8)
    runs = []
    for name, alpha in (("a", 4e-3), ("b", 8e-3)):
        run = TruthRun.from_simulation(simulate(program, FINE, rng=rng), FINE, name)
        z = (run.truth[:, 0] + 1j * run.truth[:, 1]) * np.exp(1j * alpha)
        truth = np.column_stack([z.real, z.imag, run.truth[:, 2]])
        runs.append(dataclasses.replace(run, truth=truth, data_set=name))
    found = yaw_offsets(runs)
    assert found == pytest.approx({"a": 4e-3, "b": 8e-3}, abs=1e-4)  # forwards and backwards
    model = estimate_truth_error(runs, FINE)
    assert model.yaw_offset == pytest.approx(6e-3, abs=1e-4)
    assert model.yaw_sd == pytest.approx(np.std([4e-3, 8e-3], ddof=1) * math.sqrt(1.5), rel=0.05)
