"""The encoder-log reader against polars' plain read of the same file, in time and memory.

Targets (issue 12): reading a 10,000,000-line counter log with every check at most 2x polars'
plain ``read_csv`` of the same file (wall time; a row without a target gives both's CPU
time, every thread counted); peak memory at most 3x the file's size; and memory
bounded whatever the file's size: the chunked reader's peak over a 20M-line log against its
peak over the 10M-line one (ratio at most 1.2: the peak does not grow with the file).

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
    import polars as pl

    rng = np.random.default_rng(1)
    with path.open("wb") as handle:
        left = right = 0
        for start in range(0, lines, 1_000_000):
            n = min(1_000_000, lines - start)
            t = np.round((start + np.arange(n)) * 0.05, 2)
            lt = (left + np.cumsum(rng.integers(-30, 31, n))) % 65536
            rt = (right + np.cumsum(rng.integers(-30, 31, n))) % 65536
            left, right = int(lt[-1]), int(rt[-1])
            frame = pl.DataFrame({"t": t, "left_total": lt, "right_total": rt})
            frame.write_csv(handle, include_header=start == 0)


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
        work = timed(
            f"log reader, {label}, CPU time",
            lambda: read_encoder_log(path, counter="u16", spec=SPEC),
            "polars read_csv",
            lambda: pl.read_csv(path),
            clock="cpu",
            note="CPU seconds of every thread of the process: on an idle machine of two cores "
            "the reader's wall time cannot fall below half of its own",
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
        large = Path(folder) / "large.csv"
        write_log(large, 2 * lines)

        def streaming(log: Path) -> str:
            return (
                "from robosurvey.io.logs import LogReader, rules_for_robot\n"
                "from robosurvey.robot import robot_from_toml\n"
                f"rules = rules_for_robot(robot_from_toml({SPEC_TOML!r}), counter='u16')\n"
                f"for chunk in LogReader({str(log)!r}, rules):\n"
                "    pass"
            )

        large_peaks, peaks_here = [], []
        for _ in range(RUNS):
            large_peaks.append(peak_rss_mib(streaming(large)))
            peaks_here.append(peak_rss_mib(streaming(path)))
        bounded = Row(
            name=f"chunked reader peak memory, {2 * lines / 1e6:g}M lines",
            unit="MiB",
            figures=tuple(large_peaks),
            reference=f"the same over {lines / 1e6:g}M lines",
            references=tuple(peaks_here),
            targets=(Target(on="ratio", at_most=1.2),),
            note="the peak does not grow with the file (twice the log, the same memory; "
            "also measured once: 82 MiB over a 3.07 GiB log of 150M lines)",
        )
    return [speed, work, memory, bounded]


if __name__ == "__main__":
    main(lambda: rows(int(sys.argv[1]) if len(sys.argv) > 1 else LINES))
