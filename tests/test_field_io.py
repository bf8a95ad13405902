import json
import math
import os
import threading
import time

import numpy as np
import pytest

from robosurvey.cli import main
from robosurvey.coverage.grid import Grid
from robosurvey.coverage.planners import plan
from robosurvey.io.paths import path_to_geojson
from robosurvey.io.trajectories import tum_text


def read_tum(text):
    """TUM by the format's rules: '#' comments, 8 space-separated numbers per line."""
    rows = []
    for line in text.splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        fields = line.split(" ")
        assert len(fields) == 8
        rows.append([float(f) for f in fields])
    return np.array(rows)


def test_tum_holds_planar_poses_as_unit_quaternions():
    times = np.array([10.0, 10.25, 10.5])
    poses = np.array([[0.0, 0.0, 0.0], [0.5, -0.2, 2.5], [1.0, 0.3, -3.0]])
    table = read_tum(tum_text(times, poses))
    np.testing.assert_allclose(table[:, 0], times)
    np.testing.assert_allclose(table[:, 1:3], poses[:, :2])
    np.testing.assert_array_equal(table[:, 3:6], 0.0)
    np.testing.assert_allclose(np.linalg.norm(table[:, 4:8], axis=1), 1.0, atol=1e-12)
    yaw = 2 * np.arctan2(table[:, 6], table[:, 7])
    np.testing.assert_allclose(np.angle(np.exp(1j * (yaw - poses[:, 2]))), 0.0, atol=1e-12)


def test_evo_reads_our_tum(tmp_path):
    file_interface = pytest.importorskip("evo.tools.file_interface")
    path = tmp_path / "t.tum"
    path.write_text(tum_text(np.array([0.0, 1.0]), np.array([[0, 0, 0], [1.0, 2.0, 0.5]])))
    trajectory = file_interface.read_tum_trajectory_file(str(path))
    np.testing.assert_allclose(trajectory.positions_xyz[1], [1.0, 2.0, 0.0])


def test_geojson_path_has_the_line_and_every_cell(tmp_path):
    grid = Grid(rows=5, cols=6, cell_size=0.3)
    cells = plan("probabilistic", grid)
    doc = json.loads(path_to_geojson(cells, grid, planner="probabilistic"))
    assert doc["type"] == "FeatureCollection"
    line, *points = doc["features"]
    assert line["geometry"]["type"] == "LineString"
    assert len(line["geometry"]["coordinates"]) == len(cells)
    assert len(points) == 30
    first = {(p["properties"]["row"], p["properties"]["col"]): p for p in points}
    assert first[(0, 0)]["geometry"]["coordinates"] == [0.15, 0.15]
    revisits = sum(len(p["properties"]["visits"]) - 1 for p in points)
    assert revisits == len(cells) - 30
    status = main(["plan", "--rows", "5", "--cols", "6", "--out", str(tmp_path / "p.geojson")])
    assert status == 0
    written = json.loads((tmp_path / "p.geojson").read_text())["features"][0]["properties"]
    assert written["steps"] == len(cells) - 1


def test_run_writes_tum(tmp_path, capsys):
    log = tmp_path / "log.txt"
    log.write_text("t left right\n0.25 7 7\n0.50 7 8\n0.75 0 7\n")
    out = tmp_path / "traj.tum"
    assert main(["odometry", "run", str(log), "--robot", "paper", "--out", str(out)]) == 0
    table = read_tum(out.read_text())
    assert table.shape == (4, 8)
    assert "3 intervals read" in capsys.readouterr().err


def test_live_odometry_over_a_pseudo_terminal(tmp_path, capsys):
    pytest.importorskip("serial")
    from robosurvey.odometry.methods import integrate
    from robosurvey.robot import PAPER_ROBOT

    master, slave = os.openpty()
    port = os.ttyname(slave)
    lines = [
        "t,left_total,right_total",
        "0,100,200",
        "0.25,107,207",
        "oops",
        "0.5,114,215",
        "0.75,121,222",
        "1.0,121,229",
    ]

    def device():
        time.sleep(0.5)  # pyserial flushes the input when it opens the port
        for line in lines:
            os.write(master, (line + "\r\n").encode())

    writer = threading.Thread(target=device)
    writer.start()
    out = tmp_path / "live.tum"
    argv = [
        "odometry",
        "live",
        "--port",
        port,
        "--robot",
        "paper",
        "--out",
        str(out),
        "--readings",
        "5",
        "--idle",
        "10",
        "--fields",
        "t,left_total,right_total",
    ]
    status = main(argv)
    writer.join()
    os.close(master)
    os.close(slave)
    captured = capsys.readouterr()
    assert status == 0
    printed = np.array([[float(v) for v in line.split()] for line in captured.out.splitlines()])
    table = read_tum(out.read_text())
    assert len(printed) == len(table) == 5
    expected = integrate([7, 7, 7, 0], [7, 8, 7, 7], PAPER_ROBOT, method="paper")
    np.testing.assert_allclose(printed[:, 1:4], expected, atol=1e-6)
    np.testing.assert_allclose(table[:, 1:3], expected[:, :2], atol=1e-8)
    np.testing.assert_allclose(table[:, 0], [0, 0.25, 0.5, 0.75, 1.0])
    assert "line 4: expected 3 columns, got 1" in captured.err


def test_live_reconnects_after_a_lost_connection(capsys):
    serial = pytest.importorskip("serial")
    from robosurvey.io.logs import CounterStream, rules_for_robot
    from robosurvey.io.serial_port import follow_port
    from robosurvey.odometry.streaming import Odometry
    from robosurvey.robot import PAPER_ROBOT

    class Flaky:
        opened = 0

        def __init__(self, port, baud, timeout):
            Flaky.opened += 1
            first = [b"0,0,0\n", b"0.25,7,7\n"]
            self.lines = first if Flaky.opened == 1 else [b"0.5,14,14\n", b"0.75,21,21\n"]

        def readline(self):
            if not self.lines:
                raise serial.SerialException("device unplugged")
            return self.lines.pop(0)

        def close(self):
            pass

    stream = CounterStream(rules_for_robot(PAPER_ROBOT), fields=("t", "left_total", "right_total"))
    odometry = Odometry(PAPER_ROBOT)
    readings = follow_port(
        "fake", 9600, stream, odometry, max_readings=4, retry_delay=0, opener=Flaky
    )
    assert readings == 4 and Flaky.opened == 2
    assert odometry.pose[0] == pytest.approx(21 * PAPER_ROBOT.resolution)
    assert "reconnecting" in capsys.readouterr().err


def test_live_joins_a_line_read_in_pieces_and_reports_a_cut_last_line(capsys):
    """pyserial's readline returns what came before its timeout, part of a line: the
    pieces were fed as two lines (one refused, one misread). Now a line is taken at its line
    end; the line still without one when the reading stops is reported, not integrated."""
    pytest.importorskip("serial")
    from robosurvey.io.logs import CounterStream, rules_for_robot
    from robosurvey.io.serial_port import follow_port
    from robosurvey.odometry.streaming import Odometry
    from robosurvey.robot import PAPER_ROBOT

    class Slow:
        def __init__(self, port, baud, timeout):
            self.pieces = [b"0,0,0\n", b"0.25,7", b",7\n", b"0.5,14,14\n", b"", b"0.75,2"]

        def readline(self):
            if not self.pieces:
                raise KeyboardInterrupt
            return self.pieces.pop(0)

        def close(self):
            pass

    stream = CounterStream(rules_for_robot(PAPER_ROBOT), fields=("t", "left_total", "right_total"))
    odometry = Odometry(PAPER_ROBOT)
    assert follow_port("fake", 9600, stream, odometry, opener=Slow, echo=lambda _: None) == 3
    assert odometry.pose[0] == pytest.approx(14 * PAPER_ROBOT.resolution)
    assert [(i.line, i.kind) for i in stream.issues] == [(4, "cut")]
    assert "fake: line 4: no line end" in capsys.readouterr().err


def test_live_with_an_unreadable_port_is_one_line(capsys):
    pytest.importorskip("serial")
    status = main(["odometry", "live", "--port", "/dev/no-such-port", "--robot", "paper"])
    err = capsys.readouterr().err
    assert status == 2 and "cannot open serial port '/dev/no-such-port'" in err
    assert len(err.strip().splitlines()) == 1


def test_ros2_bag_in_and_odometry_out(tmp_path, capsys):
    rosbags = pytest.importorskip("rosbags")
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    from robosurvey.odometry.methods import integrate_travel
    from robosurvey.odometry.simulator import arc, pivot, simulate, straight
    from robosurvey.robot import PAPER_ROBOT

    del rosbags
    sim = simulate(
        [straight(PAPER_ROBOT, 1.0), pivot(PAPER_ROBOT, 1.2), arc(PAPER_ROBOT, 0.5, -2)],
        PAPER_ROBOT,
    )
    angles = np.vstack([[0, 0], np.cumsum(sim.rotation, axis=0)])  # wheel angles [rad]
    store = get_typestore(Stores.ROS2_HUMBLE)
    t = store.types
    bag = tmp_path / "run"
    with Writer(bag, version=9) as writer:
        conn = writer.add_connection(
            "/joint_states", "sensor_msgs/msg/JointState", typestore=store
        )
        other = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=store)
        writer.write(
            other,
            1,
            store.serialize_cdr(t["std_msgs/msg/String"](data="hi"), "std_msgs/msg/String"),
        )
        for k, (stamp_s, (left, right)) in enumerate(zip(sim.times, angles, strict=True)):
            stamp = t["builtin_interfaces/msg/Time"](
                sec=int(stamp_s), nanosec=round((stamp_s % 1) * 1e9)
            )
            msg = t["sensor_msgs/msg/JointState"](
                header=t["std_msgs/msg/Header"](stamp=stamp, frame_id=""),
                name=["caster", "wheel_left_joint", "wheel_right_joint"],
                position=np.array([0.0, left, right]),
                velocity=np.zeros(3),
                effort=np.zeros(3),
            )
            writer.write(conn, 10 + k, store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))
    out = tmp_path / "traj.tum"
    status = main(
        [
            "odometry",
            "bag",
            str(bag),
            "--left-joint",
            "wheel_left_joint",
            "--right-joint",
            "wheel_right_joint",
            "--robot",
            "paper",
            "--out",
            str(out),
            "--write-odometry",
            "/odom",
        ]
    )
    assert status == 0
    table = read_tum(out.read_text())
    radius = PAPER_ROBOT.wheel_diameter / 2
    expected = integrate_travel(
        sim.rotation[:, 0] * radius,
        sim.rotation[:, 1] * radius,
        PAPER_ROBOT.wheel_separation,
        method="exact",
    )
    np.testing.assert_allclose(table[:, 1:3], expected[:, :2], atol=1e-8)
    with AnyReader([tmp_path / "run_odometry"], default_typestore=store) as reader:
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()]
    assert len(msgs) == len(sim.times)
    last = msgs[-1].pose.pose
    assert last.position.x == pytest.approx(expected[-1, 0], abs=1e-9)
    assert 2 * math.atan2(last.orientation.z, last.orientation.w) == pytest.approx(
        math.remainder(expected[-1, 2], 2 * math.pi), abs=1e-9
    )
    assert not np.any(np.asarray(msgs[-1].pose.covariance))  # none asked for
    # with the covariance: the CSV's columns and the messages' row-major 6x6 (x, y, yaw)
    joints = ["--left-joint", "wheel_left_joint", "--right-joint", "wheel_right_joint"]
    argv = ["odometry", "bag", str(bag), *joints, "--robot", "paper", "--wheel-noise", "1e-5m"]
    out_csv, bag_out = tmp_path / "traj.csv", tmp_path / "with_cov"
    argv += ["--out", str(out_csv), "--write-odometry", "/odom", "--bag-out", str(bag_out)]
    assert main(argv) == 0
    from robosurvey.odometry.uncertainty import covariance_matrices, pose_covariances

    covs = pose_covariances(
        expected,
        sim.rotation[:, 0] * radius,
        sim.rotation[:, 1] * radius,
        PAPER_ROBOT.wheel_separation,
        1e-5,
    )
    table = np.loadtxt(out_csv, delimiter=",", skiprows=1, usecols=(5, 6, 7, 8, 9, 10))
    np.testing.assert_allclose(table, covs, rtol=1e-8)
    with AnyReader([bag_out], default_typestore=store) as reader:
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()]
    ros = np.asarray(msgs[-1].pose.covariance).reshape(6, 6)
    planar = covariance_matrices(covs[-1])
    np.testing.assert_allclose(ros[np.ix_([0, 1, 5], [0, 1, 5])], planar, rtol=1e-12)
    assert not np.any(ros[2:5]) and not np.any(ros[:, 2:5]) and planar[2, 2] > 0
    capsys.readouterr()
    status = main(
        [
            "odometry",
            "bag",
            str(bag),
            "--joint-states",
            "/joints",
            "--left-joint",
            "a",
            "--right-joint",
            "b",
            "--robot",
            "paper",
        ]
    )
    err = capsys.readouterr().err
    assert status == 2 and "has no topic '/joints'; its topics: /chatter, /joint_states" in err
