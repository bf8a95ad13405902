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
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import LogFormatError, RobosurveyError
from robosurvey.io.logs.rules import seconds_from_ns
from robosurvey.io.text import counted

__all__ = [
    "GAP_STEPS",
    "WheelAngles",
    "pair_wheels",
    "read_wheel_angles",
    "ros_pose_covariance",
    "write_odometry_bag",
]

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
    [rad], in time order; ``skipped``: the (0-based) messages left out because their time is
    not later than the latest one kept of the same wheel (the log reader's rule 3);
    ``interpolated``: how many of the ``N`` times had one wheel's position interpolated
    (wheels in messages of their own, see :func:`pair_wheels`); ``dropped``: times left out
    (outside a wheel's messages, or where they are too far apart)."""

    times: NDArray[np.float64]
    left: NDArray[np.float64]
    right: NDArray[np.float64]
    skipped: tuple[int, ...] = ()
    interpolated: int = 0
    dropped: int = 0


GAP_STEPS: Final = 5.0
"""A wheel's position is interpolated between two of its messages at most this many of its
median steps apart (the log reader's default gap is five median steps too)."""


@dataclass(slots=True)
class _Wheel:
    """One wheel joint's samples, in message order: message index, time [ns], angle [rad]."""

    joint: str
    messages: list[int]
    times: list[int]
    angles: list[float]


def read_wheel_angles(
    bag: str | Path, topic: str, left_joint: str, right_joint: str
) -> WheelAngles:
    """Read the two wheels' positions from the JointState messages on ``topic``.

    A message may hold both wheels (as ros2_control's ``joint_state_broadcaster`` publishes
    them) or one (a driver that publishes each wheel in a message of its own): see
    :func:`pair_wheels`. A message whose time is earlier than the latest one kept of the
    same wheel, or repeats it, is skipped and listed in ``skipped``, as the log reader skips
    and reports such a line (rule 3 of :mod:`robosurvey.io.logs.rules`): the wheel angles
    are positions, so the next message kept still holds the travel in between.

    Raises
    ------
    LogFormatError
        The bag cannot be read, has no such topic (the message lists the topics it has), the
        topic is not JointState, a message holds neither wheel, no message holds one of
        them, or fewer than two times are left.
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
    wheels = (_Wheel(left_joint, [], [], []), _Wheel(right_joint, [], [], []))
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
        for index, (connection, stamp, raw) in enumerate(reader.messages(connections=connections)):
            msg = reader.deserialize(raw, connection.msgtype)
            names = list(msg.name)
            if left_joint not in names and right_joint not in names:
                raise LogFormatError(
                    f"message {index} on {topic} has neither joint {left_joint!r} nor "
                    f"{right_joint!r}; it has {', '.join(names) or 'none'}"
                )
            if len(msg.position) != len(names):  # JointState lets a publisher leave it empty
                raise LogFormatError(
                    f"message {index} on {topic} names {len(names)} joints but holds "
                    f"{len(msg.position)} positions; the wheels' positions (angles) are needed, "
                    "not only their velocities or efforts"
                )
            header = msg.header.stamp
            t = (
                header.sec * 1_000_000_000 + header.nanosec
                if (header.sec or header.nanosec)
                else stamp
            )
            for wheel in wheels:
                if wheel.joint in names:
                    wheel.messages.append(index)
                    wheel.times.append(t)
                    wheel.angles.append(float(msg.position[names.index(wheel.joint)]))
    finally:
        reader.close()
    return _angles(wheels, path.name, topic)


def _angles(wheels: tuple[_Wheel, _Wheel], bag: str, topic: str) -> WheelAngles:
    """The wheels' samples checked (finite, time order) and paired."""
    kept, skipped = [], set()
    for wheel in wheels:
        if not wheel.times:
            raise LogFormatError(f"bag {bag}: no message on {topic} holds joint {wheel.joint!r}")
        index = np.array(wheel.messages)
        times = np.array(wheel.times, dtype=np.int64)  # nanoseconds: compared exactly
        angles = np.array(wheel.angles)
        bad = np.flatnonzero(~np.isfinite(angles))
        if len(bad):
            raise LogFormatError(
                f"bag {bag}: message {int(index[bad[0]])} on {topic}: the position of joint "
                f"{wheel.joint!r} is {angles[bad[0]]} ({len(bad)} such messages); wheel angles "
                "must be finite"
            )
        latest = np.maximum.accumulate(times)  # the latest kept is the most of those before
        later = np.concatenate([[True], times[1:] > latest[:-1]])
        skipped.update(index[~later].tolist())
        kept.append((index[later], times[later], angles[later]))
    (left_index, left_t, left), (right_index, right_t, right) = kept
    if np.array_equal(left_index, right_index):  # both wheels in every message
        stamps, interpolated, dropped = left_t, 0, 0
    else:  # in nanoseconds from the first: exact in float64 for 104 days
        first = min(left_t[0], right_t[0])
        relative, left, right, interpolated, dropped = pair_wheels(
            (left_t - first).astype(np.float64), left, (right_t - first).astype(np.float64), right
        )
        stamps = relative.astype(np.int64) + first
    seconds = seconds_from_ns(stamps)
    if len(seconds) < 2:
        left_out = []  # why the other times are not there
        if skipped:
            left_out.append(
                f"{counted(len(skipped), 'message')} skipped, their time going backwards or "
                "repeated"
            )
        if dropped:
            left_out.append(f"{counted(dropped, 'time')} outside a wheel's messages or in a gap")
        raise LogFormatError(
            f"bag {bag}: topic {topic!r}: {len(seconds)} time(s) with both wheels' positions"
            + (f" ({'; '.join(left_out)})" if left_out else "")
            + "; at least 2 are needed"
        )
    return WheelAngles(
        times=seconds,
        left=left,
        right=right,
        skipped=tuple(sorted(skipped)),
        interpolated=interpolated,
        dropped=dropped,
    )


def pair_wheels(
    left_t: NDArray[np.float64],
    left: NDArray[np.float64],
    right_t: NDArray[np.float64],
    right: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int, int]:
    """Both wheels' angles at the times of either wheel's messages: ``(times, left, right,
    interpolated, dropped)``.

    Each wheel's angle at a time it has no message for is interpolated linearly between its
    messages just before and just after (a wheel's angle is continuous, and within one
    message period its speed changes little). ROS's ``message_filters`` ``ApproximateTime``
    pairs the messages nearest in time instead, which leaves the two angles of a pose up to
    half a period apart (a wheel turning 10 rad/s at 20 Hz: 0.25 rad), and
    ``joint_state_publisher``, which keeps each joint's latest value, up to a period. Times
    outside either wheel's first and last message are left out (no extrapolation), and so
    are times at which a wheel's two messages around are more than :data:`GAP_STEPS` of its
    median steps apart (a dropout: its motion in between is unknown); ``dropped`` counts
    them. Leaving a time out loses no travel: the angles are positions, so the next time
    kept holds it.

    >>> t = np.array([0.0, 0.25, 0.5])  # the right wheel's messages 0.125 s after the left's
    >>> times, left, right, n, dropped = pair_wheels(
    ...     t, np.array([0.0, 1.0, 2.0]), t + 0.125, np.array([0.5, 1.5, 2.5])
    ... )
    >>> times.tolist(), left.tolist(), right.tolist(), n, dropped
    ([0.125, 0.25, 0.375, 0.5], [0.5, 1.0, 1.5, 2.0], [0.5, 1.0, 1.5, 2.0], 4, 2)
    """
    times = np.union1d(left_t, right_t)
    keep = (times >= max(left_t[0], right_t[0])) & (times <= min(left_t[-1], right_t[-1]))
    out = []
    interpolated = np.zeros(len(times), dtype=bool)
    for t, angle in ((left_t, left), (right_t, right)):
        after = np.clip(np.searchsorted(t, times), 1, max(len(t) - 1, 1))
        exact = np.isin(times, t)
        interpolated |= ~exact
        if len(t) > 1:
            span = t[after] - t[after - 1]
            keep &= exact | (span <= GAP_STEPS * float(np.median(np.diff(t))))
        out.append(np.interp(times, t, angle))
    return (
        times[keep],
        out[0][keep],
        out[1][keep],
        int(np.count_nonzero(interpolated & keep)),
        int(np.count_nonzero(~keep)),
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
