"""Speed and memory of the encoder-log reader; prints JSON.

Target (issue 6): a 10-million-line counter log at least 2 million lines per second.

Run: ``.venv/bin/python benchmarks/logs.py [LINES]``
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _measure import max_rss_mib
from robosurvey.io.logs import read_encoder_log
from robosurvey.robot import robot_from_toml

SPEC = robot_from_toml(
    'width = "20cm"\nwheel_diameter = "84mm"\npulses_per_revolution = 2796.8\n'
    'speed = "100rpm"\ninterval = "50ms"\nencoder = "quadrature"\n'
)


def write_log(path: Path, lines: int) -> None:
    """A u16 counter log of a robot at 20 Hz, in chunks (``t,left_total,right_total``)."""
    rng = np.random.default_rng(1)
    with path.open("w") as handle:
        handle.write("t,left_total,right_total\n")
        left = right = 0
        for start in range(0, lines, 1_000_000):
            n = min(1_000_000, lines - start)
            t = (start + np.arange(n)) * 0.05
            dl, dr = rng.integers(-30, 31, n), rng.integers(-30, 31, n)
            lt = (left + np.cumsum(dl)) % 65536
            rt = (right + np.cumsum(dr)) % 65536
            left, right = int(lt[-1]), int(rt[-1])
            np.savetxt(
                handle, np.column_stack([t, lt, rt]), fmt=["%.2f", "%d", "%d"], delimiter=","
            )


def main() -> None:
    lines = int(sys.argv[1]) if len(sys.argv) > 1 else 10_000_000
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "counters.csv"
        write_log(path, lines)
        size = path.stat().st_size
        rss_before = max_rss_mib()
        best = float("inf")
        for _ in range(2):
            start = time.perf_counter()
            log = read_encoder_log(path, counter="u16", spec=SPEC)
            best = min(best, time.perf_counter() - start)
        print(
            json.dumps(
                {
                    "lines": lines,
                    "file_mib": round(size / 2**20),
                    "seconds": round(best, 2),
                    "lines_per_second": round(lines / best),
                    "intervals": len(log.left),
                    "issues": len(log.issues),
                    "max_rss_mib_before_reading": round(rss_before),
                    "max_rss_mib": round(max_rss_mib()),
                },
                indent=1,
            )
        )


if __name__ == "__main__":
    main()
