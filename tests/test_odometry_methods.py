import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.errors import InputError, UnknownNameError
from robosurvey.odometry.methods import METHODS, classify_movements, integrate, integrate_travel
from robosurvey.odometry.simulator import RobotErrors, arc, simulate, spin, straight
from robosurvey.odometry.streaming import Odometry
from robosurvey.robot import PAPER_ROBOT

QUAD = dataclasses.replace(PAPER_ROBOT, encoder="quadrature")


def unquantized(sim, spec):
    """Wheel travel an encoder of infinite resolution would report (rotation x radius)."""
    radius = spec.wheel_diameter / 2
    return sim.rotation[:, 0] * radius, sim.rotation[:, 1] * radius


@pytest.mark.parametrize("name", list(METHODS))
def test_straight_runs_are_exact_before_quantization(name):
    sim = simulate([straight(PAPER_ROBOT, 2.345)], PAPER_ROBOT)
    poses = integrate_travel(
        *unquantized(sim, PAPER_ROBOT), PAPER_ROBOT.wheel_separation, method=name
    )
    np.testing.assert_allclose(poses, sim.poses, atol=1e-12)
    assert poses[-1, 0] == pytest.approx(2.345, abs=1e-12)


@pytest.mark.parametrize("name", list(METHODS))
def test_spin_in_place_leaves_the_position_unchanged(name):
    sim = simulate([spin(QUAD, 3.0)], QUAD)
    poses = integrate_travel(*unquantized(sim, QUAD), QUAD.wheel_separation, method=name)
    np.testing.assert_allclose(poses[:, :2], 0.0, atol=1e-15)
    np.testing.assert_allclose(poses[:, 2], sim.poses[:, 2], atol=1e-12)
    np.testing.assert_allclose(sim.poses[:, :2], 0.0, atol=1e-15)
    # with counts, the heading is the count difference times R / W (quantization: a wheel
    # may count one pulse more than the other in an interval, a millimetre of motion)
    counted = integrate(sim.counts[:, 0], sim.counts[:, 1], QUAD, method=name)
    diff = sim.counts[:, 1].sum() - sim.counts[:, 0].sum()
    assert counted[-1, 2] == pytest.approx(
        diff * QUAD.resolution / QUAD.wheel_separation, rel=1e-12
    )
    assert np.max(np.abs(counted[:, :2])) < QUAD.resolution


@pytest.mark.parametrize(("radius", "angle"), [(0.4, 2.5), (1.5, -4.0), (0.075, 1.0)])
def test_exact_method_matches_the_simulator_on_constant_curvature_arcs(radius, angle):
    sim = simulate([arc(PAPER_ROBOT, radius, angle)], PAPER_ROBOT)
    poses = integrate_travel(
        *unquantized(sim, PAPER_ROBOT), PAPER_ROBOT.wheel_separation, method="exact"
    )
    np.testing.assert_allclose(poses, sim.poses, atol=1e-12)


def test_halving_the_interval_halves_euler_and_quarters_midpoint_errors():
    errors = {"euler": [], "midpoint": []}
    for interval in (0.2, 0.1, 0.05):
        spec = dataclasses.replace(PAPER_ROBOT, interval=interval)
        sim = simulate([arc(spec, 0.3, 6.0)], spec)
        travel = unquantized(sim, spec)
        for name in errors:
            poses = integrate_travel(*travel, spec.wheel_separation, method=name)
            errors[name].append(np.max(np.hypot(*(poses[:, :2] - sim.poses[:, :2]).T)))
    for name, expected in (("euler", 2.0), ("midpoint", 4.0)):
        ratios = np.array(errors[name][:-1]) / np.array(errors[name][1:])
        np.testing.assert_allclose(ratios, expected, rtol=0.05)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), quadrature=st.booleans())
def test_paper_method_is_the_midpoint_method(seed, quadrature):
    spec = QUAD if quadrature else PAPER_ROBOT
    rng = np.random.default_rng(seed)
    low = -8 if quadrature else 0
    left, right = rng.integers(low, 9, 5000), rng.integers(low, 9, 5000)
    same = rng.random(5000) < 0.3  # many straight intervals (P_diff = 0, movement 1)
    right[same] = left[same]
    paper = integrate(left, right, spec, method="paper")
    midpoint = integrate(left, right, spec, method="midpoint")
    np.testing.assert_allclose(paper, midpoint, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", list(METHODS))
@pytest.mark.parametrize(
    "spec",
    [
        PAPER_ROBOT,
        dataclasses.replace(QUAD, left_scale=1.01, right_scale=0.995),
        dataclasses.replace(PAPER_ROBOT, scrub=0.2),
    ],
    ids=["single", "quadrature-calibrated", "scrub"],
)
def test_streaming_and_batch_agree(name, spec):
    rng = np.random.default_rng(5)
    n = 20_000
    low = 0 if spec.encoder == "single" else -8
    left, right = rng.integers(low, 9, n), rng.integers(low, 9, n)
    directions = None
    if spec.encoder == "single":
        directions = np.where(rng.random((n, 2)) < 0.1, -1, 1)
    batch = integrate(left, right, spec, method=name, directions=directions, pose=(1.0, -2.0, 0.3))
    odo = Odometry(spec, method=name, pose=(1.0, -2.0, 0.3))
    stream = [odo.pose]
    for k in range(n):
        d = (1, 1) if directions is None else (int(directions[k, 0]), int(directions[k, 1]))
        stream.append(odo.update(int(left[k]), int(right[k]), directions=d))
    np.testing.assert_array_equal(batch, np.array(stream))  # same order of operations


def test_recursive_half_accumulates_half_the_heading():
    # a quarter turn on one wheel, then 1 m straight: recursive-half heads along 45 degrees
    spec = QUAD
    turn = round((math.pi / 2) * spec.wheel_separation / spec.resolution)
    left = np.array([0, 100])
    right = np.array([turn, 100])
    poses = integrate(left, right, spec, method="recursive-half")
    heading = math.atan2(poses[2, 1] - poses[1, 1], poses[2, 0] - poses[1, 0])
    assert heading == pytest.approx(
        0.5 * turn * spec.resolution / spec.wheel_separation, rel=1e-12
    )


@pytest.mark.parametrize(
    ("left", "right", "message"),
    [
        ([1, 2.5], [1, 2], "left count of interval 1 must be a finite integer, got 2.5"),
        ([1, 2], [1, float("nan")], "right count of interval 1 must be a finite integer"),
        ([1, -2], [1, 2], "left count of interval 1 is -2: a single-channel encoder"),
        ([1, 2, 3], [1, 2], "differ in length"),
        (["a"], [1], "must be integers"),
    ],
)
def test_bad_counts_name_the_interval(left, right, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(")):
        integrate(left, right, PAPER_ROBOT)


def test_unknown_method_lists_the_registry():
    with pytest.raises(UnknownNameError, match="paper, midpoint, euler, exact, recursive-half"):
        integrate([1], [1], PAPER_ROBOT, method="kalman")
    with pytest.raises(UnknownNameError):
        Odometry(PAPER_ROBOT, method="kalman")


def test_streaming_rejects_bad_counts():
    odo = Odometry(PAPER_ROBOT)
    with pytest.raises(InputError, match="cannot be negative"):
        odo.update(-1, 3)
    with pytest.raises(InputError, match="finite integer"):
        odo.update(1.5, 3)
    assert odo.update(7.0, 7) == pytest.approx((7 * PAPER_ROBOT.resolution, 0.0, 0.0))


def test_movement_classification_with_a_one_pulse_tolerance():
    # P_max = 7.22 for the paper's robot: |P_diff| of 7 or more is a turn on one wheel
    moves = classify_movements([7, 7, 0, 7, 3], [7, 0, 7, 4, 7], PAPER_ROBOT.p_max)
    assert moves.tolist() == [1, 2, 2, 3, 3]


def test_systematic_errors_bend_a_straight_leg_as_the_kinematics_say():
    errors = RobotErrors(ed=1.01, eb=1.0)
    sim = simulate([straight(PAPER_ROBOT, 2.0)], PAPER_ROBOT, errors=errors)
    r_left, r_right, b = errors.true_geometry(PAPER_ROBOT)
    rotation = 2.0 / (PAPER_ROBOT.wheel_diameter / 2)  # commanded wheel rotation [rad]
    assert sim.end_pose[2] == pytest.approx(rotation * (r_right - r_left) / b, rel=1e-12)
    # the encoders count rotation, so odometry believes it drove straight
    poses = integrate(sim.counts[:, 0], sim.counts[:, 1], PAPER_ROBOT)
    assert poses[-1, 2] == pytest.approx(
        0.0, abs=PAPER_ROBOT.resolution / PAPER_ROBOT.wheel_separation
    )
