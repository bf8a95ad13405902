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


def test_staging_over_a_file_keeps_its_bytes_until_published(tmp_path):
    """The replaced file's cached pages are dropped before the new one is written (the
    advice is checked below): its bytes stay, and are read back whole until the new file is
    published."""
    target = tmp_path / "out.csv"
    old = bytes(range(256)) * 40_000  # 10 MB, in the page cache once written
    target.write_bytes(old)
    staged = stage(target, lambda handle: handle.write(b"new\n"))
    assert target.read_bytes() == old
    staged.publish()
    assert target.read_bytes() == b"new\n"


def _advice_log(monkeypatch):
    """``os.posix_fadvise`` replaced by a recorder of (inode, offset, length, advice); it
    stands in where the platform has none, so the test runs everywhere."""
    import os

    calls = []

    def advise(fd, offset, length, advice):
        calls.append((os.fstat(fd).st_ino, offset, length, advice))

    monkeypatch.setattr(os, "posix_fadvise", advise, raising=False)
    monkeypatch.setattr(os, "POSIX_FADV_DONTNEED", 4, raising=False)
    return calls


def test_replacing_a_file_advises_the_kernel_to_drop_its_pages_and_nothing_else(
    tmp_path, monkeypatch
):
    import os

    calls = _advice_log(monkeypatch)
    target = tmp_path / "out.csv"
    write_text_atomic(target, "old\n")
    assert calls == []  # a new file: nothing to drop
    inode = target.stat().st_ino
    write_text_atomic(target, "new\n")
    assert calls == [(inode, 0, 0, os.POSIX_FADV_DONTNEED)]  # the whole old file, once
    staged = stage(target, lambda handle: handle.write(b"newer\n"))
    assert calls[1:] == [(target.stat().st_ino, 0, 0, os.POSIX_FADV_DONTNEED)]
    staged.publish()
    assert target.read_text() == "newer\n"


def test_releasing_the_cache_of_what_is_no_regular_file_does_nothing(tmp_path, monkeypatch):
    import os
    import sys

    calls = _advice_log(monkeypatch)
    release_cache(tmp_path / "missing")
    release_cache(tmp_path)  # a folder
    if sys.platform != "win32":
        fifo = tmp_path / "fifo"
        os.mkfifo(fifo)
        release_cache(fifo)  # at once, with no writer on the other end
        assert fifo.exists()
    assert calls == []


def test_without_posix_fadvise_or_when_it_fails_files_are_replaced_all_the_same(
    tmp_path, monkeypatch
):
    import os

    target = tmp_path / "out.txt"
    target.write_text("old")
    monkeypatch.delattr(os, "posix_fadvise", raising=False)  # macOS, Windows
    write_text_atomic(target, "new")
    assert target.read_text() == "new"
    opened = []

    def refuse(fd, offset, length, advice):
        opened.append(fd)
        raise OSError(22, "Invalid argument")  # e.g. a file system that does not support it

    monkeypatch.setattr(os, "posix_fadvise", refuse, raising=False)
    monkeypatch.setattr(os, "POSIX_FADV_DONTNEED", 4, raising=False)
    write_text_atomic(target, "newer")
    assert target.read_text() == "newer" and len(opened) == 1
    with pytest.raises(OSError, match="Bad file descriptor"):  # the advice's one is closed
        os.fstat(opened[0])


def test_dropping_the_pages_of_a_file_being_written_elsewhere_loses_none_of_it(tmp_path):
    import os

    target = tmp_path / "log.csv"
    data = bytes(range(256)) * 4096  # 1 MiB, dirty in the page cache: not yet on disk
    fd = os.open(target, os.O_WRONLY | os.O_CREAT)
    try:
        os.write(fd, data)
        release_cache(target)
        os.write(fd, b"more")
        assert target.read_bytes() == data + b"more"
    finally:
        os.close(fd)
