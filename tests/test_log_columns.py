import os
import sys
import tempfile

import numpy as np
import pytest

from robosurvey.io.pages import file_pages_ahead, fresh_array, populate_behind


def test_pages_populated_behind_the_writer_keep_every_value_written():
    n = 3 << 20  # 24 MiB an array: three steps of the populating thread each
    arrays = [fresh_array(np.int64, n), fresh_array(np.float64, n)]
    arrays[0][: n // 2] = np.arange(n // 2)  # written before the thread starts
    thread = populate_behind(arrays)
    arrays[0][n // 2 :] = np.arange(n // 2, n)  # and while it runs
    arrays[1][:] = 0.5
    if sys.platform.startswith("linux"):
        assert thread is not None
    if thread is not None:
        thread.join()
    np.testing.assert_array_equal(arrays[0], np.arange(n))
    assert np.all(arrays[1] == 0.5)


@pytest.mark.parametrize("size", [0, 3 << 20, 9 << 20, 40 << 20])
def test_file_pages_ahead_leave_exactly_the_bytes_written(tmp_path, size):
    """Whether the room asked for is none, too small, about right or far too large, the file
    holds the bytes written, in order, and nothing after them (a header written before)."""
    rng = np.random.default_rng(size)
    parts = [rng.bytes(int(n)) for n in rng.integers(1, 1 << 20, 12)]  # about 6 MiB
    fd, name = tempfile.mkstemp(dir=tmp_path)  # read-write underneath, as stage() opens it
    with os.fdopen(fd, "wb") as handle:
        handle.write(b"# header\n")
        with file_pages_ahead(handle, size) as thread:
            for part in parts:
                handle.write(part)
        if sys.platform.startswith("linux") and size >= 1 << 20:
            assert thread is not None
    assert (tmp_path / name).read_bytes() == b"# header\n" + b"".join(parts)


def test_file_pages_ahead_leave_a_file_with_bytes_after_the_handle_alone(tmp_path):
    path = tmp_path / "f"
    path.write_bytes(b"x" * (2 << 20))
    with path.open("r+b") as handle:
        with file_pages_ahead(handle, 4 << 20) as thread:
            handle.write(b"abc")
        assert thread is None
    assert path.read_bytes() == b"abc" + b"x" * ((2 << 20) - 3)
