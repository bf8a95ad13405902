import dataclasses
import math

import numpy as np
import pytest

from robosurvey.errors import InputError
from robosurvey.odometry.bounds import bound_table, interval_error_bound
from robosurvey.odometry.simulator import RobotErrors, pivot, simulate, straight, wait
from robosurvey.odometry.square import run_square
from robosurvey.robot import PAPER_ROBOT
from robosurvey.units import RPM

QUAD = dataclasses.replace(PAPER_ROBOT, encoder="quadrature")


def test_encoders_carry_the_fraction_and_never_lose_a_pulse():
    sim = simulate([straight(PAPER_ROBOT, 1.0), wait(1.0)], PAPER_ROBOT)
    total_rotation = 1.0 / (PAPER_ROBOT.wheel_diameter / 2)
    pulses = total_rotation * PAPER_ROBOT.pulses_per_revolution / (2 * math.pi)
    assert sim.counts.sum(axis=0).tolist() == [math.floor(pulses)] * 2
    # per full interval the counts are 7 or 8 (P_max = 7.22), not a rounded 7 every time
    moving = sim.counts[sim.movements == 1, 0][:-1]  # the last one ends with the leg
    assert set(moving.tolist()) == {7, 8}
    assert (moving == 8).mean() == pytest.approx(PAPER_ROBOT.p_max - 7, abs=0.05)


def test_single_channel_counts_are_unsigned_and_directions_carry_the_sign():
    backwards = simulate([straight(PAPER_ROBOT, -0.5)], PAPER_ROBOT)
    assert np.all(backwards.counts >= 0)
    assert np.all(backwards.directions[backwards.counts[:, 0] > 0] == -1)
    quad = simulate([straight(QUAD, -0.5)], QUAD)
    assert np.all(quad.counts <= 0)


def test_pivot_turn_moves_the_axle_centre_on_a_circle_about_the_stopped_wheel():
    sim = simulate([pivot(PAPER_ROBOT, math.pi / 2)], PAPER_ROBOT)
    w = PAPER_ROBOT.wheel_separation
    # turning left about the left wheel at (0, W/2): the centre ends at (W/2, W/2)
    np.testing.assert_allclose(sim.end_pose, [w / 2, w / 2, math.pi / 2], atol=1e-12)
    centre = np.array([0.0, w / 2])
    np.testing.assert_allclose(np.hypot(*(sim.poses[:, :2] - centre).T), w / 2, atol=1e-12)
    # six intervals of 15 degrees (eq. 3, not eq. 4's 30 degrees)
    assert len(sim.times) - 1 == 6 and np.all(sim.movements == 2)


def test_a_movement_change_inside_an_interval_is_movement_3():
    half = straight(PAPER_ROBOT, PAPER_ROBOT.d_max / 2)
    sim = simulate([half, pivot(PAPER_ROBOT, -0.5)], PAPER_ROBOT)
    assert sim.movements[0] == 3


def test_slip_and_bumps_are_seeded():
    errors = RobotErrors(slip=0.02, bump_rate=0.1, bump_heading=0.05)
    program = [straight(PAPER_ROBOT, 3.0)]
    a = simulate(program, PAPER_ROBOT, errors=errors, rng=4)
    b = simulate(program, PAPER_ROBOT, errors=errors, rng=4)
    c = simulate(program, PAPER_ROBOT, errors=errors, rng=5)
    np.testing.assert_array_equal(a.poses, b.poses)
    assert not np.array_equal(a.poses, c.poses)
    np.testing.assert_array_equal(
        a.counts, simulate(program, PAPER_ROBOT).counts
    )  # encoders see the roll


def test_bad_errors_and_programs():
    with pytest.raises(InputError, match=r"ed must be between 0\.5 and 2"):
        RobotErrors(ed=0)
    with pytest.raises(InputError, match="probability"):
        RobotErrors(bump_rate=2)
    with pytest.raises(InputError, match="at least one segment"):
        simulate([], PAPER_ROBOT)


def test_error_bound_matches_a_hand_computation_for_the_papers_robot():
    # Both cases share the turn part, so eq. 16 is |straight part rotated by A - straight part|
    # = 2 v (T - x) sin(A(x) / 2). Paper's constants: A(x) = 6 S D_w x / W degrees.
    v = 60 * RPM * 0.025  # 0.157 m/s
    x = np.linspace(0, 0.25, 200_001)
    paper = 2 * v * (0.25 - x) * np.sin(np.radians(6 * 60 * (5 / 15) * x) / 2)
    correct = 2 * v * (0.25 - x) * np.sin(v * x / 0.15 / 2)
    b_paper = interval_error_bound(PAPER_ROBOT, kinematics="paper")
    b_correct = interval_error_bound(PAPER_ROBOT, kinematics="correct")
    assert b_paper.emax == pytest.approx(paper.max(), rel=1e-9)
    assert b_correct.emax == pytest.approx(correct.max(), rel=1e-9)
    assert b_paper.emax_mid == b_paper.emax / 2  # eq. 17
    # at x = T / 2: 2 * 0.019635 m * sin(7.5 deg) = 0.5126 cm
    assert 2 * v * 0.125 * math.sin(math.radians(7.5)) == pytest.approx(0.005126, abs=1e-6)
    assert b_paper.emax == pytest.approx(0.005126, abs=2e-6)


def test_bound_grows_with_speed_and_interval_and_checks_the_papers_claim():
    rows = bound_table(PAPER_ROBOT, rpms=(20, 60, 99.9), intervals=(0.1, 0.5, 0.999))
    emax = {(r.rpm, r.interval): r.correct.emax_mid for r in rows}
    assert emax[(20, 0.1)] < emax[(60, 0.5)] < emax[(99.9, 0.999)]
    # "an error in cm scale with S < 100 rpm and T < 1 s": the midpoint bound stays below 10 cm
    assert max(emax.values()) < 0.10
    assert max(r.paper.emax for r in rows) > 0.10  # eq. 16 with the paper's constant does not


def test_square_path_tables():
    result = run_square(PAPER_ROBOT)
    # noise-free pivot square closes on itself
    np.testing.assert_allclose(result.simulation.end_pose[:2], 0.0, atol=1e-12)
    assert result.truth.shape == (8, 3)
    np.testing.assert_allclose(result.corners["paper"], result.corners["midpoint"], atol=1e-12)
    # quantization alone: about a centimetre; the accumulated half heading: metres
    assert result.final_errors["midpoint"] < 0.02
    assert result.final_errors["recursive-half"] > 1.0
