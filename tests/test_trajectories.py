"""Trajectory writers: every float read back bit for bit, extra columns, chunks = whole."""

import io

import numpy as np
import polars as pl
import pytest

from robosurvey.errors import InputError
from robosurvey.io.trajectories import (
    TUM_HEADER,
    TrajectoryStream,
    trajectory_text,
    tum_line,
    write_trajectory,
)


def trajectory(n=1000, seed=0):
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.random(n)) + 1.7e9
    poses = np.cumsum(rng.normal(size=(n, 3)), axis=0) * np.array([1e-3, 1e3, 1.0])
    poses[:5] = [[0.0, -0.0, 1e-300], [np.pi, 1e-17, -1e16], [1.5, 2.5, 0.1], [0, 0, 0], [7, 7, 7]]
    return times, poses


def test_csv_reads_back_bit_for_bit_with_extra_columns(tmp_path):
    times, poses = trajectory()
    cov = {"cov_xx": poses[:, 0] ** 2, "cov_xy": poses[:, 0] * poses[:, 1]}
    path = tmp_path / "t.csv"
    write_trajectory(path, times, poses, method="midpoint", columns=cov)
    frame = pl.read_csv(path)
    assert frame.columns == ["t", "x", "y", "theta", "method", "cov_xx", "cov_xy"]
    np.testing.assert_array_equal(frame["t"].to_numpy(), times)
    np.testing.assert_array_equal(frame.select("x", "y", "theta").to_numpy(), poses)
    np.testing.assert_array_equal(frame["cov_xy"].to_numpy(), cov["cov_xy"])
    assert set(frame["method"]) == {"midpoint"}
    # Python's own float parser agrees (no engine-specific notation)
    first = path.read_text().splitlines()[2].split(",")
    assert [float(v) for v in first[:4]] == [times[1], *poses[1]]


def test_tum_holds_the_quaternion_and_reads_back_bit_for_bit():
    times, poses = trajectory(50)
    text = trajectory_text("tum", times, poses, method="exact")
    lines = text.splitlines()
    assert lines[0] == TUM_HEADER and len(lines) == 51
    table = np.array([[float(v) for v in line.split()] for line in lines[1:]])
    np.testing.assert_array_equal(table[:, 0], times)
    np.testing.assert_array_equal(table[:, 1:3], poses[:, :2])
    np.testing.assert_array_equal(table[:, 3:6], 0)
    np.testing.assert_array_equal(table[:, 6], np.sin(poses[:, 2] / 2))
    np.testing.assert_array_equal(table[:, 7], np.cos(poses[:, 2] / 2))
    # one line at a time (a live recording) writes the same numbers
    live = [tum_line(t, *pose) for t, pose in zip(times.tolist(), poses.tolist(), strict=True)]
    again = np.array([[float(v) for v in line.split()] for line in live])
    np.testing.assert_array_equal(again, table)


@pytest.mark.parametrize("fmt", ["csv", "tum"])
def test_chunks_write_what_one_call_writes(fmt):
    times, poses = trajectory(777)
    whole = trajectory_text(fmt, times, poses, method="paper")
    buffer = io.BytesIO()
    stream = TrajectoryStream(buffer, fmt, method="paper")
    for lo, hi in [(0, 1), (1, 300), (300, 300), (300, 777)]:
        stream.write(times[lo:hi], poses[lo:hi])
    assert buffer.getvalue().decode() == whole
    assert stream.lines == 777


def test_bad_columns_are_refused():
    times, poses = trajectory(5)
    times, poses = times[:3], poses[:3]
    with pytest.raises(InputError, match="TUM trajectory has no room for the columns cov_xx"):
        trajectory_text("tum", times, poses, method="m", columns={"cov_xx": times})
    with pytest.raises(InputError, match="identifiers other than t, x, y, theta, method"):
        trajectory_text("csv", times, poses, method="m", columns={"theta": times})
    with pytest.raises(InputError, match="must be \\(3,\\)"):
        trajectory_text("csv", times, poses, method="m", columns={"cov_xx": times[:2]})
    with pytest.raises(InputError, match=r"must end in \.tum, \.txt or \.csv"):
        write_trajectory("t.json", times, poses, method="m")


def digest_case(n=20_000, seed=5):
    """Poses whose headings span tiny, huge, signed-zero and many-turn values."""
    rng = np.random.default_rng(seed)
    times = np.arange(n) * 0.05
    poses = np.cumsum(rng.normal(scale=0.3, size=(n, 3)), axis=0)
    poses[:, 2] *= np.geomspace(1e-12, 1e6, n)
    poses[:6, 2] = [0.0, -0.0, 1e-300, -np.pi, 2**60, -5e-324]
    return times, poses


@pytest.mark.parametrize(
    ("fmt", "digest"),
    [
        ("tum", "35df827aa824f56f84cca150cd91cd7936f121577714bd74815dc2eb7f51ee54"),
        ("csv", "490f8ba75506718b2f128ef268d0e088cedffbfdedfaea6057f6215d2e8a55c2"),
    ],
)
def test_written_bytes_are_those_pinned(fmt, digest):
    """The bytes of a trajectory as the writer of commit 0373756 wrote them (SHA-256): a
    faster writer must write the same file."""
    import hashlib

    times, poses = digest_case()
    text = trajectory_text(fmt, times, poses, method="midpoint")
    assert hashlib.sha256(text.encode()).hexdigest() == digest
