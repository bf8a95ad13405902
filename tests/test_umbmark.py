import dataclasses
import math
import re

import numpy as np
import pytest

from robosurvey.data import optiodom_set
from robosurvey.errors import InputError
from robosurvey.io.optiodom import read_optiodom
from robosurvey.odometry.calibration import calibrate_lsq
from robosurvey.odometry.runs import TruthRun
from robosurvey.odometry.simulator import (
    EDGE,
    RobotErrors,
    arc,
    pivot,
    simulate,
    spin,
    straight,
    wait,
)
from robosurvey.odometry.streaming import Odometry
from robosurvey.odometry.umbmark import (
    calibrate_recorded,
    calibrate_simulated,
    estimate_corrections,
    simulate_runs,
    simulate_umbmark,
    umbmark_from_runs,
    umbmark_result,
)
from robosurvey.robot import PAPER_ROBOT, robot_from_toml

DATA = optiodom_set("square-230620202317")
RUNS = sorted(DATA.glob("*_run-*.csv"))
REAL_SIZE = RobotErrors(ed=1.001, eb=0.995)  # a few decimetres on a 4 m square


def test_first_order_errors_give_back_alpha_and_beta():
    # x_cw = -2 L (a + beta), x_ccw = -2 L (a - beta) for turn error a and leg curvature beta
    side, a, beta = 4.0, 0.004, -0.01
    cw = [[-2 * side * (a + beta), 0.0]] * 3
    ccw = [[-2 * side * (a - beta), 0.0]] * 3
    e = estimate_corrections(umbmark_result(cw, ccw), side, PAPER_ROBOT)
    assert e.alpha == pytest.approx(a, rel=1e-12)
    assert e.beta == pytest.approx(beta, rel=1e-12)
    radius = (side / 2) / math.sin(beta / 2)
    b = PAPER_ROBOT.wheel_separation
    assert e.ed == pytest.approx((radius + b / 2) / (radius - b / 2), rel=1e-12)
    assert e.eb == pytest.approx(90 / (90 - math.degrees(a)), rel=1e-12)
    # corrections keep the mean diameter
    scales = np.array([e.corrected.left_scale, e.corrected.right_scale])
    assert scales.mean() == pytest.approx(1.0, abs=1e-6)
    assert scales[1] / scales[0] == pytest.approx(e.ed, rel=1e-12)


def test_quantization_alone_leaves_the_square_closed_to_far_below_a_pulse():
    # every move ends just past an encoder edge and the square stops between moves, so the
    # counts are exact at every stop and no interval mixes two moves: exact odometry closes
    # the square to the hair past the edge, whichever way the robot turns
    hair = EDGE * PAPER_ROBOT.resolution
    for turns in ("pivot", "spin"):
        floor = simulate_umbmark(
            PAPER_ROBOT, errors=RobotErrors(), turns=turns, method="exact"
        ).emax_syst
        assert floor == pytest.approx(hair, rel=0.01)
    # the midpoint method is not exact on the turns' intervals on one wheel: a floor, but far
    # below a pulse (measured 0.02 mm); a stop a hair short of the edge, which left the last
    # pulse to floating-point rounding, made it 7.8 mm
    floor = simulate_umbmark(PAPER_ROBOT, errors=RobotErrors(), turns="pivot").emax_syst
    assert 100 * hair < floor < PAPER_ROBOT.resolution / 20


def test_one_calibration_reduces_emax_eight_times_and_three_recover_ed_and_eb():
    once = calibrate_simulated(PAPER_ROBOT, errors=REAL_SIZE, turns="pivot")
    assert 0.2 < once.before.emax_syst < 0.6
    assert once.improvement >= 8
    thrice = calibrate_simulated(PAPER_ROBOT, errors=REAL_SIZE, turns="pivot", iterations=3)
    c = thrice.corrected
    assert c.right_scale / c.left_scale - 1 == pytest.approx(REAL_SIZE.ed - 1, rel=0.05)
    assert c.wheel_separation / PAPER_ROBOT.wheel_separation - 1 == pytest.approx(
        REAL_SIZE.eb - 1, rel=0.05
    )


def test_spin_turns_on_a_finer_encoder_calibrate_as_well():
    fine = dataclasses.replace(PAPER_ROBOT, resolution=PAPER_ROBOT.resolution / 10)
    once = calibrate_simulated(fine, errors=REAL_SIZE, turns="spin")
    assert once.improvement >= 8


def test_realistic_slip_still_allows_a_fourfold_improvement():
    # slip 0.2 % of each wheel's travel per interval: return scatter of about a centimetre
    errors = dataclasses.replace(REAL_SIZE, slip=0.002)
    gains = [
        calibrate_simulated(PAPER_ROBOT, errors=errors, turns="pivot", rng=seed).improvement
        for seed in range(9)
    ]
    assert np.median(gains) >= 4


def test_errors_that_cancel_clockwise_are_caught_counter_clockwise():
    # A leg of side L curves by beta = L (D_R - D_L) / (D b) = 2 L (E_d - 1) / ((E_d + 1) b);
    # a wheelbase error that turns every corner beta too far cancels it on clockwise runs
    # (x_cw = -2 L (a + beta) = 0) and doubles it counter-clockwise.
    side, b, ed = 4.0, PAPER_ROBOT.wheel_separation, 1.001
    beta = 2 * side * (ed - 1) / ((ed + 1) * b)
    eb = (math.pi / 2) / (math.pi / 2 + beta)
    result = simulate_umbmark(PAPER_ROBOT, errors=RobotErrors(ed=ed, eb=eb), turns="pivot")
    r_cw, r_ccw = np.hypot(*result.cg_cw), np.hypot(*result.cg_ccw)
    assert r_cw < 0.15 * r_ccw  # the unidirectional (clockwise) test would pass this robot
    assert result.emax_syst == pytest.approx(r_ccw)
    assert r_ccw > 0.3


def _hand_errors():
    """The fixture's return errors computed without robosurvey's readers: numpy.loadtxt and the
    streaming odometry, one tick pair at a time (ticks per revolution = 43.7 * 64)."""
    spec = robot_from_toml(
        'width = "0.2m"\nwheel_diameter = "0.084m"\npulses_per_revolution = 2796.8\n'
        'speed = "1rad/s"\ninterval = "0.05s"\nencoder = "quadrature"\n'
    )
    out = {"cw": [], "ccw": []}
    for path in RUNS:
        data = np.loadtxt(path, delimiter=",")
        odo = Odometry(spec, pose=tuple(data[0, 1:4]))
        for right, left in data[1:, 4:6]:
            pose = odo.update(int(left), int(right))
        turn = np.unwrap(data[:, 3])[-1] - data[0, 3]
        out["cw" if turn < 0 else "ccw"].append(data[-1, 1:3] - np.array(pose[:2]))
    return np.array(out["cw"]), np.array(out["ccw"])


def test_real_runs_match_a_hand_computation_and_calibration_helps_in_sample():
    spec, side, runs = read_optiodom(RUNS)
    assert side == 0.75
    assert spec.resolution == pytest.approx(math.pi * 0.084 / (43.7 * 64), rel=1e-12)
    result = umbmark_from_runs(runs, spec, side=side)
    cw, ccw = _hand_errors()
    np.testing.assert_allclose(result.errors_cw, cw, atol=1e-9)
    np.testing.assert_allclose(result.errors_ccw, ccw, atol=1e-9)
    assert result.emax_syst == pytest.approx(0.02985, abs=5e-5)  # the counter-clockwise centre
    calibrated = calibrate_recorded(runs, spec, side=side)
    assert calibrated.after.emax_syst < result.emax_syst / 10
    # least squares (pieces of the same runs) agrees with UMBmark on this robot
    lsq = calibrate_lsq([p for r in runs for p in r.pieces(4)], spec)
    umb = calibrated.corrected
    assert lsq.corrected.right_scale / lsq.corrected.left_scale == pytest.approx(
        umb.right_scale / umb.left_scale, abs=2e-4
    )
    assert lsq.wheelbase == pytest.approx(umb.wheel_separation, rel=1e-3)


def test_least_squares_recovers_simulated_radii_and_wheelbase():
    spec = robot_from_toml(
        'width = "20cm"\nwheel_diameter = "84mm"\npulses_per_revolution = 2796.8\n'
        'speed = "40rpm"\ninterval = "50ms"\nencoder = "quadrature"\n'
    )
    t = spec.interval
    errors = RobotErrors(ed=1.003, eb=0.99, scale=1.002)
    programs = [
        [straight(spec, 3.0)],
        [straight(spec, 1.5), wait(t), pivot(spec, math.pi / 2), wait(t), straight(spec, 1.5)],
        [straight(spec, 1.5), wait(t), spin(spec, -math.pi / 2), wait(t), straight(spec, 1.5)],
        [arc(spec, 1.0, 2.0)],
        [arc(spec, 0.8, -2.5)],
    ]
    runs = [
        TruthRun.from_simulation(simulate(p, spec, errors=errors), spec, str(i))
        for i, p in enumerate(programs)
    ]
    cal = calibrate_lsq(runs, spec)
    r_left, r_right, b = errors.true_geometry(spec)
    np.testing.assert_allclose(cal.wheel_radii, (r_left, r_right), rtol=1e-3)
    assert cal.wheelbase == pytest.approx(b, rel=1e-3)


def test_bad_runs_are_named():
    spec, side, runs = read_optiodom(RUNS)
    with pytest.raises(InputError, match="at least 1 counter-clockwise run, got none"):
        umbmark_from_runs(runs[:5], spec, side=side)
    open_run = dataclasses.replace(
        runs[0],
        truth=runs[0].truth[: len(runs[0].truth) // 2],
        ticks=runs[0].ticks[: len(runs[0].truth) // 2 - 1],
    )
    with pytest.raises(InputError, match="run 230620202317_run-01 does not close a square"):
        umbmark_from_runs([open_run, *runs[1:]], spec, side=side)
    with pytest.raises(InputError, match="at least 2 runs"):
        calibrate_lsq(runs[:1], spec)


@pytest.mark.parametrize(
    ("runs", "message"),
    [(0, "positive integer"), (2.5, "got 2.5")],
)
def test_simulated_umbmark_rejects_too_few_runs(runs, message):
    with pytest.raises(InputError, match=message):
        simulate_umbmark(PAPER_ROBOT, runs=runs, side=0.5)


def test_one_run_per_direction_is_a_measurement_with_a_warning():
    spec, side, runs = read_optiodom(RUNS)
    one_each = umbmark_from_runs([runs[0], runs[5]], spec, side=side)
    assert len(one_each.warnings) == 2 and "one clockwise run" in one_each.warnings[0]
    np.testing.assert_allclose(one_each.cg_cw, runs[0].return_error(spec), atol=1e-12)
    assert umbmark_from_runs(runs, spec, side=side).warnings == ()
    assert len(simulate_umbmark(PAPER_ROBOT, runs=1, side=0.5).warnings) == 2


def test_simulated_runs_report_each_run_and_the_calibration_shows_progress(capsys):
    calls = []
    runs = simulate_runs(
        PAPER_ROBOT, side=1.0, runs=2, turns="pivot", on_run=lambda: calls.append(1)
    )
    assert len(calls) == len(runs) == 4
    cal = calibrate_simulated(
        PAPER_ROBOT, errors=REAL_SIZE, side=1.0, runs=2, turns="pivot", iterations=2, progress=True
    )
    assert len(cal.history) >= 2
    err = capsys.readouterr().err  # a bar of at most 2 runs x 2 directions x 3 rounds
    assert "0/12 [" in err and "run/s" in err


def test_a_perfect_robot_has_nothing_to_correct(capsys):
    """`umbmark simulate` with its default perfect wheels printed "improvement 1.1x", the
    ratio of two 5 nm round-off errors (and "infx" for 0 over 0): below a micrometre there is
    nothing to correct, and the factor is undefined (null in the JSON)."""
    from robosurvey.cli import main
    from robosurvey.odometry.umbmark import NOTHING_TO_CORRECT, improvement

    assert math.isnan(improvement(5.4e-9, 5.0e-9)) and math.isnan(improvement(0.0, 0.0))
    assert improvement(NOTHING_TO_CORRECT, NOTHING_TO_CORRECT / 2) == 2.0
    assert improvement(0.3, 0.0) == math.inf and improvement(0.3, 0.1) == pytest.approx(3.0)
    assert main(["umbmark", "simulate", "--runs", "2", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "(nothing to correct: E_max,syst before is below 1e-06 m)" in out, out
    assert main(["umbmark", "simulate", "--runs", "2", "--quiet", "--ed", "1.001"]) == 0
    out = capsys.readouterr().out
    before, after = (
        float(re.search(rf"E_max,syst {w}: +([\d.]+) cm", out)[1]) for w in ("before", "after")
    )
    factor = float(re.search(r"\(improvement (\d+\.\d)x\)", out)[1])
    assert factor > 1 and factor == pytest.approx(before / after, abs=0.051), out
