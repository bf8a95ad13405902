import argparse
import dataclasses
import json

import numpy as np
import pytest

from robosurvey.cli import main
from robosurvey.odometry.methods import integrate
from robosurvey.robot import PAPER_ROBOT, robot_to_toml


def test_square_json(capsys, tmp_path, assert_figure):
    assert main(["odometry", "square", "--json", "-", "--plot", str(tmp_path / "sq.png")]) == 0
    doc = json.loads(capsys.readouterr().out)
    names = [m["name"] for m in doc["methods"]]
    assert names == ["paper", "midpoint", "euler", "exact", "recursive-half"]
    assert len(doc["truth"]["corners"]) == 8
    by_name = {m["name"]: m for m in doc["methods"]}
    assert by_name["paper"]["final_error_m"] == pytest.approx(by_name["midpoint"]["final_error_m"])
    assert_figure(tmp_path / "sq.png")


def test_bound_json(capsys):
    assert main(["odometry", "bound", "--json", "-"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["paper_constants"]["emax_m"] == pytest.approx(0.005126, abs=2e-6)
    assert doc["corrected"]["emax_mid_m"] < doc["paper_constants"]["emax_mid_m"]
    assert {"rpm", "T", "emax_m", "emax_mid_m"} <= set(doc["table"][0])


def test_run_integrates_a_log(capsys, tmp_path):
    log = tmp_path / "log.csv"
    log.write_text("t,left,right\n0.25,7,7\n0.5,7,8\n0.75,0,7\n")
    out = tmp_path / "traj.csv"
    assert (
        main(
            [
                "odometry",
                "run",
                str(log),
                "--robot",
                "paper",
                "--method",
                "exact",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    lines = out.read_text().splitlines()
    assert lines[0] == "t,x,y,theta,method"
    assert all(line.endswith(",exact") for line in lines[1:])
    rows = np.array([[float(v) for v in line.split(",")[:4]] for line in lines[1:]])
    np.testing.assert_allclose(rows[:, 0], [0.0, 0.25, 0.5, 0.75])
    expected = integrate([7, 7, 0], [7, 8, 7], PAPER_ROBOT, method="exact")
    np.testing.assert_allclose(rows[:, 1:], expected, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize(
    ("content", "argv", "message"),
    [
        ("left,right\n1,2\n3\n", ["--strict"], "line 3: expected 2 columns, got 1"),
        ("left,right\n1,2\n3,x\n", ["--strict"], "line 3: a value is not a number"),
        ("a,b\n1,2\n", [], "expected columns left,right (per interval) or left_total,right_total"),
        (  # Serial.println(...) of the readings alone
            "1000,20,22\r\n1050,40,44\r\n",
            [],
            "line 1: the log starts with numbers (1000, 20, 22), not a header; add a first line "
            "naming the columns, such as t,left_total,right_total (counters)",
        ),
        (  # a sketch's banner from setup() before its header
            "Encoder test v1.2\nt,left_total,right_total\n0.05,20,22\n",
            [],
            "found Encoder, test, v1.2 (the header is the first line that is neither blank nor "
            "a # comment)",
        ),
        (  # an Arduino sketch's or a European spreadsheet's CSV
            "\ufefft;left_total;right_total\r\n0.05;20;22\r\n",
            [],
            "line 1: the columns are separated by ';' (t;left_total;right_total); the log "
            "reader takes commas or blanks (spaces, tabs): replace each ';' with ','",
        ),
        (
            "ms;enc_l;enc_r\n50;20;22\n",
            ["--columns", "left_total=enc_l,right_total=enc_r"],
            "line 1: the columns are separated by ';' (ms;enc_l;enc_r)",
        ),
        ("left,right\n1,2\n", ["--method", "kalman"], "unknown odometry method 'kalman'"),
        (
            "left,right\n1,2\n",
            ["--columns", "left=L"],
            "column 'L' (for left) not found; the log has left, right",
        ),
        (
            "left_total,right_total\n1,2\n70000,3\n",
            ["--counter", "u16"],
            "line 3: counter reading (70000, 3) does not fit a u16 counter (0 to 65535)",
        ),
    ],
)
def test_run_bad_input_is_one_line(capsys, tmp_path, content, argv, message):
    log = tmp_path / "log.csv"
    log.write_text(content)
    status = main(
        ["odometry", "run", str(log), "--robot", "paper", "--out", str(tmp_path / "t.csv"), *argv]
    )
    err = capsys.readouterr().err
    assert status == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "t.csv").exists()


def test_run_on_a_timed_log_needs_no_speed_or_interval(capsys, tmp_path):
    """A robot file without speed and interval integrates a timed log; a log without times
    needs the interval, and the error names the key and the file."""
    robot = tmp_path / "r.toml"
    text = robot_to_toml(PAPER_ROBOT).splitlines()
    robot.write_text("\n".join(line for line in text if not line.startswith(("sp", "in"))))
    log = tmp_path / "log.csv"
    log.write_text("t,left,right\n0.25,10,10\n0.5,10,12\n")
    out = tmp_path / "out.csv"
    assert main(["odometry", "run", str(log), "--robot", str(robot), "--out", str(out)]) == 0
    want = integrate([10, 10], [10, 12], PAPER_ROBOT)
    got = np.loadtxt(out, delimiter=",", skiprows=1, usecols=(1, 2, 3))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
    log.write_text("left,right\n10,10\n10,12\n")
    capsys.readouterr()
    assert main(["odometry", "run", str(log), "--robot", str(robot), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "a log without timestamps" in err and "add interval = " in err
    assert err.strip().endswith(f"to {robot}") and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(("unit", "per_second"), [("ms", 1000), ("us", 1_000_000)])
def test_a_millis_or_micros_clock_is_read_with_its_time_unit(capsys, tmp_path, unit, per_second):
    """An Arduino's millis() or micros() in t: read as seconds it is warned of, naming
    --time-unit; with it, the poses are those of the same log in seconds, at the same times to
    the bit (1050 ms is the float 1.05), with no warning."""
    rows = [(1050 + 250 * k, 7 * k, 8 * k) for k in range(6)]
    header = "t,left_total,right_total\n"
    clock, seconds = tmp_path / f"{unit}.csv", tmp_path / "s.csv"
    clock.write_text(header + "".join(f"{t * per_second // 1000},{a},{b}\n" for t, a, b in rows))
    seconds.write_text(header + "".join(f"{t / 1000},{a},{b}\n" for t, a, b in rows))
    tables = {}
    for log, extra in ((clock, []), (clock, ["--time-unit", unit]), (seconds, [])):
        out = tmp_path / f"{log.stem}{len(extra)}-poses.csv"
        argv = ["odometry", "run", str(log), "--robot", "paper", "--out", str(out), *extra]
        assert main(argv) == 0
        err = capsys.readouterr().err
        warned = "a millis() or micros() clock is read with --time-unit ms or us" in err
        assert warned == (log is clock and not extra), err
        tables[log.stem + str(len(extra))] = out.read_text().splitlines()
    assert tables[f"{unit}2"] == tables["s0"]
    assert [line.split(",")[0] for line in tables["s0"][1:3]] == ["1.05", "1.3"]
    assert tables[f"{unit}0"][1].split(",")[0] == str(1050 * per_second // 1000) + ".0"


@pytest.mark.parametrize(
    ("content", "argv", "message"),
    [
        (
            "stamp_ns,left_total,right_total\n1000,1,1\n2000,2,2\n",
            ["--time-unit", "ms"],
            "--time-unit ms: LOG has no t column (stamp_ns is always nanoseconds); leave "
            "--time-unit out",
        ),
        (
            "left_total,right_total\n1,1\n2,2\n",
            ["--time-unit", "us"],
            "--time-unit us: LOG has no t column; leave --time-unit out",
        ),
        (
            "stamp_ns,left_total,right_total\n1000,1,1\n2000,2,2\n",
            ["--time-wraps"],
            "--time-wraps: LOG has no t column (stamp_ns is always nanoseconds); leave "
            "--time-wraps out",
        ),
        ("t,left,right\n1,1,1\n", ["--time-unit", "min"], "invalid choice: 'min'"),
    ],
)
def test_time_unit_without_a_t_column_is_one_line(capsys, tmp_path, content, argv, message):
    log = tmp_path / "log.csv"
    log.write_text(content)
    out = tmp_path / "t.csv"
    status = main(["odometry", "run", str(log), "--robot", "paper", "--out", str(out), *argv])
    err = capsys.readouterr().err
    assert status == 2
    assert message.replace("LOG", str(log)) in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(
    ("argv", "option"),
    [(["--time-unit", "us"], "--time-unit us"), (["--time-wraps"], "--time-wraps")],
)
def test_live_refuses_a_time_option_without_a_t_field(capsys, argv, option):
    # refused before the port is opened (there is none here), as `odometry run` refuses it
    base = ["odometry", "live", "--port", "/dev/no-such-port", "--robot", "paper"]
    status = main([*base, "--fields", "left_total,right_total", *argv])
    err = capsys.readouterr().err
    assert status == 2
    assert err.strip() == (
        f"robosurvey: error: {option} is about a t field, and --fields left_total,right_total "
        "has none"
    )
    assert main([*base, "--fields", "t,left_total,right_total", *argv]) == 2
    assert "is about a t field" not in capsys.readouterr().err  # the port's error instead


def test_the_time_unit_choices_are_the_readers():
    from robosurvey.cli import odometry
    from robosurvey.io.logs import TIME_UNITS

    parser = argparse.ArgumentParser()
    odometry._time_unit_argument(parser)
    (action,) = [a for a in parser._actions if a.dest == "time_unit"]
    assert tuple(action.choices) == tuple(TIME_UNITS)


def _covariance_log(tmp_path):
    log = tmp_path / "log.csv"
    rng = np.random.default_rng(4)
    left, right = rng.integers(0, 9, 200), rng.integers(0, 9, 200)
    rows = [
        f"{0.25 * (k + 1)},{a},{b}\n" for k, (a, b) in enumerate(zip(left, right, strict=True))
    ]
    log.write_text("t,left,right\n" + "".join(rows))
    return log, left, right


def test_run_writes_the_covariance_columns_and_the_ellipse_figure(tmp_path, assert_figure):
    from robosurvey.odometry.uncertainty import integrate_with_covariance

    log, left, right = _covariance_log(tmp_path)
    out, fig = tmp_path / "traj.csv", tmp_path / "traj.png"
    argv = ["odometry", "run", str(log), "--robot", "paper", "--method", "midpoint"]
    assert main([*argv, "--out", str(out), "--wheel-noise", "2e-5m", "--plot", str(fig)]) == 0
    lines = out.read_text().splitlines()
    assert lines[0] == "t,x,y,theta,method,cov_xx,cov_xy,cov_xt,cov_yy,cov_yt,cov_tt"
    table = np.array(
        [[float(v) for i, v in enumerate(line.split(",")) if i != 4] for line in lines[1:]]
    )
    poses, covs = integrate_with_covariance(left, right, PAPER_ROBOT, wheel_noise=2e-5)
    np.testing.assert_allclose(table[:, 1:4], poses, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(table[:, 4:], covs, rtol=1e-8, atol=1e-15)
    assert_figure(fig)
    # a spec that states its calibration's own error: the covariance includes it
    c = ((4e-6, 3e-6, 1e-6), (3e-6, 5e-6, -2e-6), (1e-6, -2e-6, 9e-6))
    spec = dataclasses.replace(PAPER_ROBOT, calibration_covariance=c)
    (tmp_path / "r.toml").write_text(robot_to_toml(spec))
    argv[4] = str(tmp_path / "r.toml")
    assert main([*argv, "--out", str(out), "--wheel-noise", "2e-5m"]) == 0
    lines = out.read_text().splitlines()
    table = np.array(
        [[float(v) for i, v in enumerate(line.split(",")) if i != 4] for line in lines[1:]]
    )
    _, stated = integrate_with_covariance(left, right, spec, wheel_noise=2e-5)
    np.testing.assert_allclose(table[:, 4:], stated, rtol=1e-8, atol=1e-15)
    assert np.all(stated[-1, [0, 3, 5]] > 1.05 * covs[-1, [0, 3, 5]])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--covariance"], "--covariance needs a wheel noise: give --wheel-noise or set"),
        (["--wheel-noise", "-1m"], "--wheel-noise"),
        (["--wheel-noise", "1e-5m", "--out", "t.tum"], "only a CSV trajectory has"),
        (["--covariance", "--wheel-noise", "1e-5m", "--out", "-"], "only a CSV trajectory has"),
    ],
)
def test_run_covariance_bad_input_is_one_line(capsys, tmp_path, argv, message):
    log, _, _ = _covariance_log(tmp_path)
    out = [] if "--out" in argv else ["--out", str(tmp_path / "t.csv")]
    argv = [a if a != "t.tum" else str(tmp_path / "t.tum") for a in argv]
    status = main(["odometry", "run", str(log), "--robot", "paper", *out, *argv])
    err = capsys.readouterr().err
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "t.csv").exists() and not (tmp_path / "t.tum").exists()


ROBOT_TOML = (
    'width = "20cm"\nwheel_diameter = "84mm"\npulses_per_revolution = 2796.8\n'
    'speed = "100rpm"\ninterval = "50ms"\nencoder = "quadrature"\nmax_wheel_speed = "300rpm"\n'
)


@pytest.mark.parametrize("fmt", ["csv", "tum"])
def test_run_in_small_chunks_writes_the_bytes_of_the_whole_trajectory(tmp_path, monkeypatch, fmt):
    # the streamed path (chunks read, integrated and formatted in a background thread) against
    # the log read whole, integrated in one call and written in one go
    import robosurvey.io.logs as logs
    from robosurvey.io.logs import reader
    from robosurvey.io.trajectories import trajectory_text
    from robosurvey.robot import robot_from_toml

    spec = robot_from_toml(ROBOT_TOML)
    rng = np.random.default_rng(4)
    n = 3000
    t = np.round(np.arange(n + 1) * 0.05, 2).tolist()
    left = (np.cumsum(rng.integers(-40, 41, n + 1)) % 65536).tolist()  # wraps the u16 counter
    right = (np.cumsum(rng.integers(-40, 41, n + 1)) % 65536).tolist()
    log = tmp_path / "log.csv"
    rows = "".join(f"{a!r},{b},{c}\n" for a, b, c in zip(t, left, right, strict=True))
    log.write_text("t,left_total,right_total\n" + rows)
    whole = logs.read_encoder_log(log, counter="u16", spec=spec)
    poses = integrate(whole.left, whole.right, spec, method="midpoint")
    want = trajectory_text(fmt, whole.times, poses, method="midpoint")

    made = []  # the command's own reader (its rules from iter_encoder_log), in small blocks

    def small_blocks(*args, **options):
        made.append(logs.LogReader(*args, **options, chunk_bytes=600))  # about 30 lines
        return made[-1]

    monkeypatch.setattr(reader, "LogReader", small_blocks)
    robot = tmp_path / "robot.toml"
    robot.write_text(ROBOT_TOML)
    out = tmp_path / f"traj.{fmt}"
    argv = ["odometry", "run", str(log), "--robot", str(robot), "--counter", "u16"]
    argv += ["--method", "midpoint", "--out"]
    assert main([*argv, str(out)]) == 0
    assert len(made) == 1 and made[0].intervals == n  # the command read through it
    assert len(want) > 100_000 and out.read_text() == want


def _joint_state_bag(path, positions, stamped=True, stamps=None):
    """A rosbag2 of JointState messages 50 ms apart (bag time), with ``positions[k]`` the
    message's positions of wheel_left_joint and wheel_right_joint, header stamps set only when
    ``stamped`` (some drivers leave them zero), and then the bag times or ``stamps[k]`` [ns
    after the first]."""
    names = ["wheel_left_joint", "wheel_right_joint"]
    _wheel_messages_bag(
        path,
        [(k * 50_000_000, names, p) for k, p in enumerate(positions)],
        stamped=stamped,
        stamps=stamps,
    )


def _wheel_messages_bag(path, messages, stamped=True, stamps=None):
    """A rosbag2 of JointState messages ``(bag time [ns after the first], joint names,
    positions)``, each with a velocity per joint, header stamps as :func:`_joint_state_bag`
    says."""
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    t = store.types
    first = 1_700_000_000_000_000_000
    with Writer(path, version=9) as writer:
        conn = writer.add_connection(
            "/joint_states", "sensor_msgs/msg/JointState", typestore=store
        )
        for k, (offset, names, position) in enumerate(messages):
            header = first + (offset if stamps is None else stamps[k])
            sec, nanosec = divmod(header, 1_000_000_000) if stamped else (0, 0)
            msg = t["sensor_msgs/msg/JointState"](
                header=t["std_msgs/msg/Header"](
                    stamp=t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=""
                ),
                name=list(names),
                position=np.array(position, dtype=np.float64),
                velocity=np.ones(len(names)),
                effort=np.array([]),
            )
            ns = first + offset
            writer.write(conn, ns, store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


BAG_JOINTS = ["--left-joint", "wheel_left_joint", "--right-joint", "wheel_right_joint"]


def test_bag_with_a_velocity_only_joint_state_is_one_line(capsys, tmp_path):
    """JointState allows an empty position array (a driver that publishes velocities only):
    that was an IndexError, exit 1."""
    bag = tmp_path / "run"
    _joint_state_bag(bag, [[0.0, 0.0], [0.1, 0.11], [], [0.3, 0.33]])
    out = tmp_path / "run.tum"
    status = main(
        ["odometry", "bag", str(bag), *BAG_JOINTS, "--robot", "paper", "--out", str(out)]
    )
    err = capsys.readouterr().err
    assert status == 2, err
    assert (
        "message 2 on /joint_states names 2 joints but holds 0 positions; the wheels' positions "
        "(angles) are needed" in err
    )
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_bag_without_header_stamps_is_timed_by_the_bag_to_the_nanosecond(tmp_path):
    """Zero header stamps: the bag's receive times, converted as the header's are (whole
    seconds, then the rest), so both bags give the same TUM times (``ns * 1e-9`` was one
    float64 step off)."""
    positions = [[0.1 * k, 0.11 * k] for k in range(5)]
    tables = []
    for stamped in (True, False):
        bag, out = tmp_path / f"run{stamped}", tmp_path / f"run{stamped}.tum"
        _joint_state_bag(bag, positions, stamped=stamped)
        argv = ["odometry", "bag", str(bag), *BAG_JOINTS, "--robot", "paper", "--out", str(out)]
        assert main(argv) == 0
        tables.append([line.split()[0] for line in out.read_text().splitlines()[1:]])
    assert tables[0] == tables[1]
    assert tables[1] == [
        "1700000000.0",
        "1700000000.05",
        "1700000000.1",
        "1700000000.15",
        "1700000000.2",
    ]


def test_a_bag_message_whose_time_goes_back_is_skipped_and_reported(capsys, tmp_path):
    """A time going backwards refused the whole bag while the log reader skips and reports
    the line: now a message earlier than the latest kept, or repeating it, is skipped and
    reported by its number; the positions of the next message kept hold the travel."""
    from robosurvey.odometry.methods import integrate_travel

    positions = [[0.1 * k, 0.11 * k] for k in range(6)]
    ms = 1_000_000
    bag, out = tmp_path / "run", tmp_path / "run.tum"
    _joint_state_bag(bag, positions, stamps=[0, 50 * ms, 25 * ms, 50 * ms, 100 * ms, 150 * ms])
    argv = ["odometry", "bag", str(bag), *BAG_JOINTS, "--robot", "paper", "--out", str(out)]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert (
        "2 messages on /joint_states skipped, their time going backwards or repeated: 2, 3" in err
    )
    rows = [line.split() for line in out.read_text().splitlines()[1:]]
    assert [r[0] for r in rows] == [
        "1700000000.0",
        "1700000000.05",
        "1700000000.1",
        "1700000000.15",
    ]
    kept = np.array([positions[k] for k in (0, 1, 4, 5)]) * PAPER_ROBOT.wheel_diameter / 2
    want = integrate_travel(*np.diff(kept, axis=0).T, PAPER_ROBOT.wheel_separation, method="exact")
    np.testing.assert_allclose(np.array(rows, dtype=float)[:, 1:3], want[:, :2], atol=1e-12)
    bag2 = tmp_path / "back"
    _joint_state_bag(bag2, positions[:3], stamps=[50 * ms, 0, 50 * ms])
    argv[2] = str(bag2)
    assert main([*argv[:-1], str(tmp_path / "back.tum")]) == 2
    err = capsys.readouterr().err
    assert (
        "1 time(s) with both wheels' positions (2 messages skipped, their time going backwards "
        "or repeated); at least 2 are needed" in err
    )


def test_a_bag_whose_wheels_never_overlap_in_time_says_why_no_pose_is_left(capsys, tmp_path):
    # the left wheel's messages end before the right wheel's begin: no time has both angles
    ms = 1_000_000
    left = [(k * 50 * ms, ["wheel_left_joint"], [0.1 * k]) for k in range(3)]
    right = [(k * 50 * ms, ["wheel_right_joint"], [0.1 * k]) for k in range(3, 6)]
    bag, out = tmp_path / "apart", tmp_path / "apart.tum"
    _wheel_messages_bag(bag, left + right)
    argv = ["odometry", "bag", str(bag), *BAG_JOINTS, "--robot", "paper", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert (
        "0 time(s) with both wheels' positions (6 times outside a wheel's messages or in a "
        "gap); at least 2 are needed" in err
    )
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_a_bag_with_one_wheel_per_message_is_paired_by_interpolation(capsys, tmp_path):
    """One JointState message per wheel was refused ("has no joint"): now each wheel's angle
    is interpolated linearly to the other's times. Wheels turning at constant rates (an arc)
    have angles linear in time, so the poses are those of a bag holding both wheels, exact,
    at every time; a gap in one wheel's messages leaves its times out and loses no travel."""
    from robosurvey.odometry.methods import integrate_travel

    ms = 1_000_000
    rate = {"wheel_left_joint": 4.0, "wheel_right_joint": 6.0}  # rad/s: an arc to the left

    def messages(offsets, joint):
        return [(k, [joint], [rate[joint] * k * 1e-9]) for k in offsets]

    left = messages(range(0, 1000 * ms, 50 * ms), "wheel_left_joint")
    right = messages(range(20 * ms, 1000 * ms, 50 * ms), "wheel_right_joint")
    bag, out = tmp_path / "run", tmp_path / "run.tum"
    _wheel_messages_bag(bag, sorted(left + right, key=lambda m: m[0]))
    argv = ["odometry", "bag", str(bag), *BAG_JOINTS, "--robot", "paper", "--out", str(out)]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "at 38 times of 38 one wheel's angle is interpolated" in err
    assert "2 times left out (outside a wheel's messages" in err  # 0 ms and 970 ms

    def truth(times):  # the poses from the wheels' true angles at ``times`` [s after 0]
        angles = np.outer(times, list(rate.values()))
        travel = np.diff(angles, axis=0) * PAPER_ROBOT.wheel_diameter / 2
        return integrate_travel(*travel.T, PAPER_ROBOT.wheel_separation, method="exact")

    rows = np.array([line.split() for line in out.read_text().splitlines()[1:]], dtype=float)
    times = np.sort([k * 1e-9 for k, _, _ in left + right])[1:-1]  # within both wheels' messages
    np.testing.assert_allclose(rows[:, 0] - 1.7e9, times, atol=1e-6)
    np.testing.assert_allclose(rows[:, 1:3], truth(times)[:, :2], atol=1e-12)

    gap = [m for m in right if not 300 * ms < m[0] < 700 * ms]  # right wheel silent 0.4 s
    bag2, out2 = tmp_path / "gap", tmp_path / "gap.tum"
    _wheel_messages_bag(bag2, sorted(left + gap, key=lambda m: m[0]))
    assert main([*argv[:2], str(bag2), *argv[3:-1], str(out2)]) == 0
    rows2 = np.array([line.split() for line in out2.read_text().splitlines()[1:]], dtype=float)
    assert "left out" in capsys.readouterr().err
    assert not np.any((rows2[:, 0] - 1.7e9 > 0.27 + 1e-6) & (rows2[:, 0] - 1.7e9 < 0.72 - 1e-6))
    np.testing.assert_allclose(rows2[-1, 1:4], rows[-1, 1:4], atol=1e-12)  # no travel lost


def test_a_bag_message_with_neither_wheel_is_named(capsys, tmp_path):
    bag = tmp_path / "run"
    _wheel_messages_bag(
        bag,
        [(0, ["wheel_left_joint", "wheel_right_joint"], [0, 0]), (50_000_000, ["arm"], [1.0])],
    )
    argv = ["odometry", "bag", str(bag), *BAG_JOINTS, "--robot", "paper"]
    assert main([*argv, "--out", str(tmp_path / "run.tum")]) == 2
    err = capsys.readouterr().err
    assert "message 1 on /joint_states has neither joint 'wheel_left_joint' nor" in err


def test_bag_out_by_default_is_beside_the_bag_named_after_it(tmp_path, monkeypatch):
    """A rosbag2 given by its folder or by its storage file, and a ROS 1 bag: the new bag is
    ``run_odometry`` beside it (the storage file gave a folder inside the bag, the ROS 1 bag
    ``run.bag_odometry``)."""
    pytest.importorskip("rosbags")
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.typesys import Stores, get_typestore

    monkeypatch.chdir(tmp_path)
    _joint_state_bag(tmp_path / "two", [[0.1 * k, 0.11 * k] for k in range(4)])
    store = get_typestore(Stores.ROS1_NOETIC)
    t = store.types
    with Writer1(tmp_path / "one.bag") as writer:
        conn = writer.add_connection(
            "/joint_states", "sensor_msgs/msg/JointState", typestore=store
        )
        for k in range(4):
            msg = t["sensor_msgs/msg/JointState"](
                header=t["std_msgs/msg/Header"](
                    seq=k, stamp=t["builtin_interfaces/msg/Time"](sec=k, nanosec=0), frame_id=""
                ),
                name=["wheel_left_joint", "wheel_right_joint"],
                position=np.array([0.1 * k, 0.11 * k]),
                velocity=np.array([]),
                effort=np.array([]),
            )
            writer.write(conn, k * 10**9, store.serialize_ros1(msg, "sensor_msgs/msg/JointState"))
    for bag, made in (("two/two.db3", "two_odometry"), ("one.bag", "one_odometry")):
        argv = ["odometry", "bag", bag, *BAG_JOINTS, "--robot", "paper"]
        assert main([*argv, "--write-odometry", "/odom"]) == 0
        assert (tmp_path / made / "metadata.yaml").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "one.bag",
        "one_odometry",
        "two",
        "two_odometry",
    ]
    assert sorted(p.name for p in (tmp_path / "two").iterdir()) == ["metadata.yaml", "two.db3"]
