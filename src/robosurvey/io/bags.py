"""ROS bags: wheel joint states in, odometry out (with the ``rosbags`` library, extra ``ros``).

Reads ``sensor_msgs/msg/JointState`` messages from a rosbag2 directory or a ROS 1 ``.bag``
(``rosbags.highlevel.AnyReader``), takes the two wheel joints' positions (wheel angles,
radians), and writes ``nav_msgs/msg/Odometry`` messages into a new rosbag2.

The pose covariance of an Odometry message is a row-major 6x6 over (x, y, z, rotation about
x, about y, about z); a planar robot's (x, y, theta) covariance fills the x, y and yaw rows
and columns (:func:`ros_pose_covariance`), the rest stays 0 (z, roll and pitch are fixed by
the plane).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import LogFormatError, RobosurveyError

__all__ = ["WheelAngles", "read_wheel_angles", "ros_pose_covariance", "write_odometry_bag"]

_ROS_INDEX = (0, 1, 5)  # x, y, yaw in ROS's (x, y, z, roll, pitch, yaw)


def ros_pose_covariance(compact: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(N, 36)`` row-major ROS pose covariances of ``(N, 6)`` compact (x, y, theta) ones
    (:data:`robosurvey.odometry.uncertainty.COVARIANCE_COLUMNS`)."""
    from robosurvey.odometry.uncertainty import covariance_matrices

    planar = covariance_matrices(compact)
    out = np.zeros((len(planar), 6, 6))
    out[:, np.array(_ROS_INDEX)[:, None], np.array(_ROS_INDEX)] = planar
    return out.reshape(len(planar), 36)


def _rosbags() -> Any:
    try:
        import rosbags  # noqa: F401
        from rosbags import highlevel, rosbag2, typesys
    except ImportError as err:
        raise RobosurveyError(
            "reading ROS bags needs the rosbags library: pip install 'robosurvey[ros]'"
        ) from err
    return highlevel, rosbag2, typesys


@dataclass(frozen=True, slots=True, kw_only=True)
class WheelAngles:
    """Wheel angles from joint states: ``times`` ``(N,)`` [s] and ``left``/``right`` ``(N,)``
    [rad], in message order; ``skipped``: the (0-based) messages left out because their time
    is not later than the latest one kept (the log reader's rule 3)."""

    times: NDArray[np.float64]
    left: NDArray[np.float64]
    right: NDArray[np.float64]
    skipped: tuple[int, ...] = ()


def read_wheel_angles(
    bag: str | Path, topic: str, left_joint: str, right_joint: str
) -> WheelAngles:
    """Read the two wheels' positions from the JointState messages on ``topic``.

    Raises
    ------
    LogFormatError
        The bag cannot be read, has no such topic (the message lists the topics it has), the
        topic is not JointState, a message lacks a joint, or fewer than two messages are
        left.

    A message whose time is earlier than the latest one kept, or repeats it, is skipped and
    listed in ``skipped``, as the log reader skips and reports such a line (rule 3 of
    :mod:`robosurvey.io.logs.rules`): the wheel angles are positions, so the next message
    kept still holds the travel in between.
    """
    highlevel, _, typesys = _rosbags()
    path = Path(bag)
    if not path.exists():
        raise LogFormatError(f"no bag at {str(path)!r}")
    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    try:
        reader = highlevel.AnyReader([path], default_typestore=store)
        reader.open()
    except Exception as err:  # rosbags raises its own types; translate them at the boundary
        raise LogFormatError(f"cannot read bag {str(path)!r}: {err}") from err
    try:
        connections = [c for c in reader.connections if c.topic == topic]
        if not connections:
            found = ", ".join(sorted({c.topic for c in reader.connections})) or "none"
            raise LogFormatError(f"bag {path.name} has no topic {topic!r}; its topics: {found}")
        if any(c.msgtype != "sensor_msgs/msg/JointState" for c in connections):
            raise LogFormatError(
                f"topic {topic!r} carries {connections[0].msgtype}, expected "
                "sensor_msgs/msg/JointState"
            )
        times, left, right = [], [], []
        for index, (connection, stamp, raw) in enumerate(reader.messages(connections=connections)):
            msg = reader.deserialize(raw, connection.msgtype)
            names = list(msg.name)
            for joint in (left_joint, right_joint):
                if joint not in names:
                    raise LogFormatError(
                        f"message {index} on {topic} has no joint {joint!r}; it "
                        f"has {', '.join(names) or 'none'}"
                    )
            if len(msg.position) != len(names):  # JointState lets a publisher leave it empty
                raise LogFormatError(
                    f"message {index} on {topic} names {len(names)} joints but holds "
                    f"{len(msg.position)} positions; the wheels' positions (angles) are needed, "
                    "not only their velocities or efforts"
                )
            header = msg.header.stamp
            t = (
                header.sec + header.nanosec * 1e-9
                if (header.sec or header.nanosec)
                else stamp // 1_000_000_000 + (stamp % 1_000_000_000) * 1e-9
            )
            times.append(t)
            left.append(float(msg.position[names.index(left_joint)]))
            right.append(float(msg.position[names.index(right_joint)]))
    finally:
        reader.close()
    if len(times) < 2:
        raise LogFormatError(
            f"bag {path.name}: topic {topic!r} has {len(times)} message(s); at least 2 are needed"
        )
    angles = WheelAngles(times=np.array(times), left=np.array(left), right=np.array(right))
    _check_finite(angles, path, topic, left_joint, right_joint)
    latest = np.maximum.accumulate(np.concatenate([[-np.inf], angles.times[:-1]]))
    later = angles.times > latest  # than every message before: the latest kept is their max
    if later.all():
        return angles
    kept = int(np.count_nonzero(later))
    if kept < 2:
        raise LogFormatError(
            f"bag {path.name}: topic {topic!r}: only {kept} message(s) left once those whose "
            "time goes backwards or repeats are skipped; at least 2 are needed"
        )
    return WheelAngles(
        times=angles.times[later],
        left=angles.left[later],
        right=angles.right[later],
        skipped=tuple(np.flatnonzero(~later).tolist()),
    )


def _check_finite(
    angles: WheelAngles, path: Path, topic: str, left_joint: str, right_joint: str
) -> None:
    for name, values in (
        ("time", angles.times),
        (left_joint, angles.left),
        (right_joint, angles.right),
    ):
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            what = "its time" if name == "time" else f"the position of joint {name!r}"
            raise LogFormatError(
                f"bag {path.name}: message {int(bad[0])} on {topic}: {what} is "
                f"{values[bad[0]]} ({len(bad)} such messages); wheel angles must be finite"
            )


def write_odometry_bag(
    out: str | Path,
    topic: str,
    times: NDArray[np.float64],
    poses: NDArray[np.float64],
    *,
    frame: str = "odom",
    child_frame: str = "base_link",
    covariances: NDArray[np.float64] | None = None,
) -> None:
    """Write ``nav_msgs/msg/Odometry`` messages (pose and planar velocity) into a new rosbag2,
    with ``(N, 6)`` compact pose ``covariances`` in their pose covariance (default zeros).

    Raises
    ------
    LogFormatError
        ``out`` exists already (rosbag2 writers never overwrite).
    """
    _, rosbag2, typesys = _rosbags()
    out = Path(out)
    if out.exists():
        raise LogFormatError(f"{str(out)!r} exists; choose a new directory for the output bag")
    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    t = store.types
    pose_cov = (
        np.zeros((len(times), 36)) if covariances is None else ros_pose_covariance(covariances)
    )
    velocity = np.zeros((len(times), 3))
    if len(times) > 1:
        dt = np.maximum(np.diff(times), 1e-9)
        step = np.diff(poses, axis=0)
        heading = poses[1:, 2]
        forward = step[:, 0] * np.cos(heading) + step[:, 1] * np.sin(heading)
        velocity[1:, 0] = forward / dt
        velocity[1:, 2] = step[:, 2] / dt
    with rosbag2.Writer(out, version=9) as writer:
        connection = writer.add_connection(topic, "nav_msgs/msg/Odometry", typestore=store)
        for k, (time, (x, y, theta)) in enumerate(
            zip(times.tolist(), poses.tolist(), strict=True)
        ):
            sec = int(np.floor(time))
            stamp = t["builtin_interfaces/msg/Time"](
                sec=sec, nanosec=round((time - sec) * 1e9) % 1_000_000_000
            )
            msg = t["nav_msgs/msg/Odometry"](
                header=t["std_msgs/msg/Header"](stamp=stamp, frame_id=frame),
                child_frame_id=child_frame,
                pose=t["geometry_msgs/msg/PoseWithCovariance"](
                    pose=t["geometry_msgs/msg/Pose"](
                        position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                        orientation=t["geometry_msgs/msg/Quaternion"](
                            x=0.0, y=0.0, z=float(np.sin(theta / 2)), w=float(np.cos(theta / 2))
                        ),
                    ),
                    covariance=pose_cov[k],
                ),
                twist=t["geometry_msgs/msg/TwistWithCovariance"](
                    twist=t["geometry_msgs/msg/Twist"](
                        linear=t["geometry_msgs/msg/Vector3"](
                            x=float(velocity[k, 0]), y=0.0, z=0.0
                        ),
                        angular=t["geometry_msgs/msg/Vector3"](
                            x=0.0, y=0.0, z=float(velocity[k, 2])
                        ),
                    ),
                    covariance=np.zeros(36),
                ),
            )
            writer.write(
                connection,
                round(time * 1e9),
                store.serialize_cdr(msg, "nav_msgs/msg/Odometry"),
            )
