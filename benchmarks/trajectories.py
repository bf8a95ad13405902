"""The trajectory writers (CSV and TUM) against polars writing the bare float columns.

Target (issue 12): at least 5,000,000 lines per second for both formats, through polars'
writer (not Python string formatting). The reference writes the same rows' four float
columns (t, x, y, theta) with polars directly, so the ratio is what the formats add; one more
row holds TUM against polars writing TUM's own five float columns bare (the engine's floor
for the format). Two more
rows, without a target, count the CPU time of all of polars' threads: the machine's load
slows the wall clock, not this.

Run: ``.venv/bin/python benchmarks/trajectories.py [POSES]``
"""

from __future__ import annotations

import io
import sys

import numpy as np

from _bench import Row, Target, main, timed
from robosurvey.io.trajectories import trajectory_writer

POSES = 2_000_001
CPU_NOTE = (
    "lines per second of CPU time, every thread of the process counted: the wall-clock rate "
    "on an idle machine is at most this times the cores polars uses"
)


def rows(n: int = POSES) -> list[Row]:
    import polars as pl

    rng = np.random.default_rng(3)
    times = np.arange(n) * 0.05
    poses = np.cumsum(rng.normal(scale=0.01, size=(3, n)), axis=1).T

    def bare() -> None:
        frame = pl.DataFrame({"t": times, "x": poses[:, 0], "y": poses[:, 1], "z": poses[:, 2]})
        frame.write_csv(io.BytesIO())

    def five() -> None:  # TUM's own five float columns, bare
        half = 0.5 * poses[:, 2]
        frame = pl.DataFrame(
            {
                "t": times,
                "x": poses[:, 0],
                "y": poses[:, 1],
                "qz": np.sin(half),
                "qw": np.cos(half),
            }
        )
        frame.write_csv(io.BytesIO(), separator=" ", include_header=False)

    tum = trajectory_writer("tum", times, poses, method="midpoint")
    out = [
        timed(
            f"trajectory writer TUM, {n / 1e6:.3g}M poses, against its own columns",
            lambda: tum(io.BytesIO()),
            "polars writing t, x, y, qz, qw (quaternion computed)",
            five,
            per=n,
            unit="lines/s",
            note="the engine's floor for TUM: what the format costs polars, bare",
        )
    ]
    # then the same per second of CPU: the load slows the wall clock, not the work
    for clock in ("wall", "cpu"):
        for fmt in ("csv", "tum"):
            write = trajectory_writer(fmt, times, poses, method="midpoint")
            out.append(
                timed(
                    f"trajectory writer {fmt.upper()}, {n / 1e6:.3g}M poses"
                    + (", per CPU second" if clock == "cpu" else ""),
                    lambda write=write: write(io.BytesIO()),
                    "polars writing t, x, y, theta",
                    bare,
                    per=n,
                    unit="lines/s",
                    clock=clock,
                    targets=(Target(on="figure", at_least=5_000_000),) if clock == "wall" else (),
                    note=CPU_NOTE if clock == "cpu" else "",
                )
            )
    return out


if __name__ == "__main__":
    main(lambda: rows(int(sys.argv[1]) if len(sys.argv) > 1 else POSES))
