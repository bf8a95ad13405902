"""The encoder-log reader against polars' plain read of the same file, in time and memory.

Targets (issue 12): reading a 10,000,000-line counter log with every check at most 2x polars'
plain ``read_csv`` of the same file; peak memory at most 3x the file's size.

Run: ``.venv/bin/python benchmarks/logs.py [LINES]``
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from _bench import RUNS, Row, Target, main, peak_rss_mib, timed
from robosurvey.io.logs import read_encoder_log
from robosurvey.robot import robot_from_toml

SPEC_TOML = (
    'width = "20cm"\nwheel_diameter = "84mm"\npulses_per_revolution = 2796.8\n'
    'speed = "100rpm"\ninterval = "50ms"\nencoder = "quadrature"\n'
)
SPEC = robot_from_toml(SPEC_TOML)
LINES = 10_000_000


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


def rows(lines: int = LINES) -> list[Row]:
    import polars as pl

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "counters.csv"
        write_log(path, lines)
        size = path.stat().st_size / 2**20
        label = f"{lines / 1e6:g}M lines, {size:.0f} MiB"
        speed = timed(
            f"log reader, {label}",
            lambda: read_encoder_log(path, counter="u16", spec=SPEC),
            "polars read_csv",
            lambda: pl.read_csv(path),
            targets=(Target(on="ratio", at_most=2.0),),
        )
        code = (
            "from robosurvey.io.logs import read_encoder_log\n"
            "from robosurvey.robot import robot_from_toml\n"
            f"log = read_encoder_log({str(path)!r}, counter='u16', "
            f"spec=robot_from_toml({SPEC_TOML!r}))"
        )
        peaks = tuple(peak_rss_mib(code) for _ in range(RUNS))
        memory = Row(
            name=f"log reader peak memory, {label}",
            unit="MiB",
            figures=peaks,
            reference="the file's size",
            references=(size,) * RUNS,
            targets=(Target(on="ratio", at_most=3.0),),
        )
    return [speed, memory]


if __name__ == "__main__":
    main(lambda: rows(int(sys.argv[1]) if len(sys.argv) > 1 else LINES))
