import pytest

from robosurvey.io.atomic import atomic_open, release_cache, stage, write_text_atomic
from robosurvey.io.results import dumps, json_ready


def test_an_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "results.json"
    write_text_atomic(target, "old")

    def interrupted() -> None:
        with atomic_open(target) as handle:
            handle.write("half of the new")
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        interrupted()
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


def test_json_writes_null_for_undefined_numbers():
    assert (
        dumps({"a": float("nan"), "b": [float("inf"), 1.5]})
        == '{\n "a": null,\n "b": [null, 1.5]\n}\n'
    )


def test_json_layout_reads_back_as_the_value():
    import json

    value = {
        "grid": {"rows": 8, "empty": {}, "none": []},
        "objects": [{"xy": [0.1, float("nan")], "inner": {"k": [[1, 2], []]}}, [3], 4, "s"],
        "deep": {"more": {"list": [{"a": 1}]}},
    }
    text = dumps(value)
    assert json.loads(text) == json_ready(value)
    lines = text.splitlines()
    assert ' "grid": {' in lines and '  "rows": 8,' in lines  # objects: a member a line
    assert '  {"xy": [0.1, null], "inner": {"k": [[1, 2], []]}},' in lines  # an item a line
    assert '    {"a": 1}' in lines and lines[-1] == "}"


def test_csv_trajectory_carries_the_covariance_columns():
    import numpy as np

    from robosurvey.io.trajectories import trajectory_text

    times, poses = np.array([0.0, 0.5]), np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.01]])
    covs = np.array([[0.0] * 6, [1e-6, 2e-7, 3e-6, 4e-6, 5e-5, 6e-4]])
    text = trajectory_text("csv", times, poses, method="exact", covariances=covs)
    header, _, last = text.splitlines()
    assert header.split(",")[5:] == ["cov_xx", "cov_xy", "cov_xt", "cov_yy", "cov_yt", "cov_tt"]
    assert [float(v) for v in last.split(",")[5:]] == covs[1].tolist()
    with pytest.raises(ValueError, match="TUM trajectory has no covariance"):
        trajectory_text("tum", times, poses, method="exact", covariances=covs)
    with pytest.raises(ValueError, match=r"covariances must be \(2, 6\)"):
        trajectory_text("csv", times, poses, method="exact", covariances=covs[:1])


def test_staging_over_a_file_drops_only_its_cache_until_published(tmp_path):
    """The replaced file's cached pages are dropped before the new one is written: its bytes
    stay, and are read back whole until the new file is published."""
    target = tmp_path / "out.csv"
    old = bytes(range(256)) * 40_000  # 10 MB, in the page cache once written
    target.write_bytes(old)
    staged = stage(target, lambda handle: handle.write(b"new\n"))
    assert target.read_bytes() == old
    staged.publish()
    assert target.read_bytes() == b"new\n"


def test_releasing_the_cache_of_what_is_no_regular_file_does_nothing(tmp_path):
    import os
    import sys

    assert release_cache(tmp_path / "missing") is None
    assert release_cache(tmp_path) is None  # a folder
    if sys.platform != "win32":
        fifo = tmp_path / "fifo"
        os.mkfifo(fifo)
        assert release_cache(fifo) is None  # at once, with no writer on the other end
        assert fifo.exists()
