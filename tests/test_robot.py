import dataclasses
import math

import numpy as np
import pytest

from robosurvey.errors import InputError, SpecError
from robosurvey.odometry.uncertainty import integrate_with_covariance
from robosurvey.robot import (
    PAPER_ROBOT,
    RobotSpec,
    load_robot,
    resolve_robot,
    robot_from_toml,
    robot_to_toml,
)

PAPER_TOML = """
name = "paper"
resolution = "0.544cm"
width = "15cm"
wheel_diameter = "5cm"
speed = "60rpm"
interval = "0.25s"
"""


def test_paper_robot_derived_quantities_by_hand():
    # eq. 2: D_max = S C_w T / 60 = 60 * (pi * 5 cm) * 0.25 / 60 = 1.25 pi cm
    assert PAPER_ROBOT.d_max == pytest.approx(0.0125 * math.pi, rel=1e-12)
    # eq. 3 correct: 15 degrees; the paper's eq. 4 constant gives 30 degrees
    assert math.degrees(PAPER_ROBOT.a_max) == pytest.approx(15.0, rel=1e-12)
    assert math.degrees(PAPER_ROBOT.a_max_paper) == pytest.approx(30.0, rel=1e-12)
    # eq. 5: P_max = D_max / R = 3.927 cm / 0.544 cm
    assert PAPER_ROBOT.p_max == pytest.approx(1.25 * math.pi / 0.544, rel=1e-12)
    # a 90-degree pivot turn drives the outer wheel a quarter circle of radius W
    assert PAPER_ROBOT.turn_time("pivot") == pytest.approx(
        (math.pi / 2 * 0.15) / (0.05 * math.pi), rel=1e-12
    )
    assert PAPER_ROBOT.turn_time("spin") == pytest.approx(PAPER_ROBOT.turn_time("pivot") / 2)


def test_toml_reads_the_paper_robot_and_round_trips():
    assert robot_from_toml(PAPER_TOML) == PAPER_ROBOT
    assert robot_from_toml(robot_to_toml(PAPER_ROBOT)) == PAPER_ROBOT
    calibrated = RobotSpec(**{**_fields(PAPER_ROBOT), "left_scale": 1.001, "right_scale": 0.999})
    assert robot_from_toml(robot_to_toml(calibrated)) == calibrated
    covariance = ((1.6e-5, 1.5e-5, 1.8e-5), (1.5e-5, 1.5e-5, 1.6e-5), (1.8e-5, 1.6e-5, 4.8e-5))
    stated = RobotSpec(**{**_fields(calibrated), "calibration_covariance": covariance})
    assert robot_from_toml(robot_to_toml(stated)) == stated
    assert "calibration_covariance = [[1.6e-05, 1.5e-05, 1.8e-05], [" in robot_to_toml(stated)


def _fields(spec):
    return {f: getattr(spec, f) for f in spec.__dataclass_fields__}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ('width = "15"', "needs a unit"),
        ('colour = "red"', "unknown key"),
        ('speed = "-60rpm"', "positive"),
        ('encoder = "optical"', "encoder must be one of"),
        ("pulses_per_revolution = 28", "exactly one of"),
        ("calibration_covariance = [[1, 0], [0, 1]]", r"3 x 3 matrix \(nested"),
        ("calibration_covariance = 0.1", r"3 x 3 matrix \(nested"),
        ("calibration_covariance = [[1, 2, 0], [2, 1, 0], [0, 0, 1]]", "not positive semi"),
        ("calibration_covariance = [[1, 0, 0], [0.5, 1, 0], [0, 0, 1]]", "symmetric"),
    ],
)
def test_toml_errors_name_the_problem(change, message):
    key = change.split("=")[0].strip()
    lines = [line for line in PAPER_TOML.splitlines() if not line.startswith(key + " ")]
    with pytest.raises(SpecError, match=message):
        robot_from_toml("\n".join([*lines, change]))


def test_missing_keys_are_listed():
    with pytest.raises(SpecError, match="missing width"):
        robot_from_toml(
            'wheel_diameter = "5cm"\nspeed = "60rpm"\ninterval = "1s"\nresolution = "1cm"'
        )


def test_speed_and_interval_are_needed_only_where_they_are_used(tmp_path):
    """A robot file without speed and interval loads (integrating a timed log needs
    neither) and round-trips; what needs them raises naming the key and the file."""
    from robosurvey.odometry.bounds import interval_error_bound
    from robosurvey.odometry.simulator import simulate, straight

    path = tmp_path / "r.toml"
    text = "\n".join(line for line in PAPER_TOML.splitlines() if not line.startswith(("sp", "in")))
    path.write_text(text)
    spec = load_robot(path)
    assert spec.wheel_speed is None and spec.interval is None
    assert spec == dataclasses.replace(PAPER_ROBOT, wheel_speed=None, interval=None)
    assert robot_from_toml(robot_to_toml(spec)) == spec and "speed" not in robot_to_toml(spec)
    with pytest.raises(
        SpecError,
        match=r"simulating needs the robot's speed .*add speed = .* "
        r"to .*r\.toml$",
    ):
        straight(spec, 1.0)
    timed = dataclasses.replace(spec, wheel_speed=PAPER_ROBOT.wheel_speed)
    assert timed.source == str(path)  # a copy still names its file
    with pytest.raises(SpecError, match=r"simulating needs the robot's interval .*r\.toml"):
        simulate([straight(timed, 1.0)], timed)
    with pytest.raises(SpecError, match="the error bound needs the robot's interval"):
        interval_error_bound(timed)
    with pytest.raises(SpecError, match=r"D_max \(eq. 2\) needs the robot's interval"):
        _ = timed.d_max
    with pytest.raises(SpecError, match=r"needs the robot's speed .* to the robot 'x'"):
        RobotSpec(**{**_fields(spec), "name": "x", "source": None}).turn_time()


def test_spec_rejects_non_positive_dimensions():
    with pytest.raises(SpecError, match="wheel_separation must be positive"):
        RobotSpec(
            resolution=0.01, wheel_separation=0.0, wheel_diameter=0.05, wheel_speed=1, interval=0.1
        )


def test_resolve_robot_by_name_and_file(tmp_path):
    assert resolve_robot("paper") is PAPER_ROBOT
    path = tmp_path / "bot.toml"
    path.write_text(PAPER_TOML.replace('"paper"', '"bot"'))
    assert load_robot(path).name == "bot"
    assert resolve_robot(str(path)).name == "bot"
    with pytest.raises(SpecError, match="preset"):
        resolve_robot("no-such-robot")
    with pytest.raises(SpecError, match="cannot read"):
        resolve_robot(str(tmp_path / "missing.toml"))


def test_a_stated_top_wheel_speed_is_read_kept_and_turned_into_a_pulse_rate():
    spec = dataclasses.replace(PAPER_ROBOT, max_wheel_speed=2 * math.pi)  # one turn a second
    assert spec.max_pulse_rate == pytest.approx(PAPER_ROBOT.pulses_per_revolution)
    assert robot_from_toml(robot_to_toml(spec)) == spec
    assert PAPER_ROBOT.max_pulse_rate is None
    text = robot_to_toml(PAPER_ROBOT).replace("\n", '\nmax_wheel_speed = "300rpm"\n', 1)
    assert robot_from_toml(text).max_wheel_speed == pytest.approx(10 * math.pi)
    with pytest.raises(SpecError, match="max_wheel_speed must be positive"):
        dataclasses.replace(PAPER_ROBOT, max_wheel_speed=-1.0)
    with pytest.raises(SpecError, match="needs a unit"):
        robot_from_toml(robot_to_toml(PAPER_ROBOT) + "max_wheel_speed = 300\n")


@pytest.mark.parametrize(("smallest", "accepted"), [(-1e-11, True), (-1e-7, False)])
def test_calibration_covariance_is_semi_definite_by_the_propagators_rule(smallest, accepted):
    """The spec and the uncertainty propagator it feeds take the same matrices: the smallest
    eigenvalue at least -1e-9 times the largest (a spec once refused what the propagator
    takes, by a rule of its own on the principal minors)."""
    turn = np.linalg.qr(np.arange(1.0, 10.0).reshape(3, 3) ** 2)[0]
    matrix = 1e-5 * turn @ np.diag([1.0, 0.5, smallest]) @ turn.T
    matrix = 0.5 * (matrix + matrix.T)
    rows = tuple(tuple(r) for r in matrix.tolist())
    counts = np.full(4, 10)
    if accepted:
        spec = RobotSpec(**{**_fields(PAPER_ROBOT), "calibration_covariance": rows})
        _, covs = integrate_with_covariance(counts, counts, spec, wheel_noise=0.0)
        assert covs[-1, 0] > 0  # the straight run's x variance from the wheel scales
    else:
        with pytest.raises(SpecError, match="not positive semi-definite"):
            RobotSpec(**{**_fields(PAPER_ROBOT), "calibration_covariance": rows})
        with pytest.raises(InputError, match="positive semi-definite"):
            integrate_with_covariance(
                counts, counts, PAPER_ROBOT, wheel_noise=0.0, parameter_covariance=matrix
            )


def test_a_spec_built_in_python_refuses_a_top_wheel_speed_below_its_speed():
    """The rule lives in RobotSpec, not only in the TOML reader: 30 rpm against 60 rpm."""
    fields = _fields(PAPER_ROBOT)
    with pytest.raises(SpecError, match="max_wheel_speed 30 rpm is below speed 60 rpm"):
        RobotSpec(**{**fields, "max_wheel_speed": 0.5 * PAPER_ROBOT.wheel_speed})
    same = RobotSpec(**{**fields, "max_wheel_speed": PAPER_ROBOT.wheel_speed})
    assert same.max_wheel_speed == PAPER_ROBOT.wheel_speed
