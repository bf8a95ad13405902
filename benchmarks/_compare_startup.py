"""The start of the commands of ``benchmarks/startup.py`` at a past commit, in this tree and
of ``python -c 'import numpy'``, as whole processes, interleaved.

Not part of ``make bench`` (its name starts with ``_``): a tool for judging a change to the
command line's imports on a shared machine, where two runs minutes apart see different
machines. The past commit's package is copied out of git and put first on the path of its
processes (the same console script runs both); every process keeps its compiled bytecode, as
in ``startup.py``.

Run: ``.venv/bin/python benchmarks/_compare_startup.py COMMIT [RUNS] [INTERVALS]``
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from _bench import cached_bytecode, process
from _compare_logs import archived, command_line
from startup import REFERENCE, commands


def main(commit: str, runs: int, intervals: int) -> None:
    cli = str(Path(sys.executable).with_name("robosurvey"))
    with tempfile.TemporaryDirectory() as folder:
        here = Path(folder)
        source = archived(commit, here / "past")
        now = cached_bytecode(here / "pyc")
        past = cached_bytecode(here / "pyc", PYTHONPATH=str(source))
        print(f"load before: {os.getloadavg()}")
        for name, words in commands(here, intervals).items():
            cases = {
                commit[:12]: process([cli, *words], past),
                "this tree": process([cli, *words], now),
                "import numpy": process(REFERENCE, now),
            }
            wall: dict[str, list[float]] = {key: [] for key in cases}
            for run in cases.values():  # warm-up: caches, .pyc files
                run()
            for _ in range(runs):
                for key, run in cases.items():
                    start = time.perf_counter()
                    run()
                    wall[key].append(time.perf_counter() - start)
            print(f"{name}:")
            for key, times in wall.items():
                ratio = [a / b for a, b in zip(times, wall["import numpy"], strict=True)]
                print(
                    f"  {key:12s} {min(times):.3f} / {statistics.median(times):.3f} s; to import "
                    f"numpy {min(ratio):.2f} / {statistics.median(ratio):.2f}"
                )
        print(f"load after: {os.getloadavg()}; {runs} runs each, best / median")


if __name__ == "__main__":
    command_line(main, __doc__, 9, 1_000)
