import sys

import numpy as np

from robosurvey.io.logs.columns import fresh_array, populate_behind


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
