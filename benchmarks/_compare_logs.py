"""The log reader of a past commit, the reader of this tree and polars' plain ``read_csv``,
timed interleaved in one process (wall and CPU time, every thread counted).

Not part of ``make bench`` (its name starts with ``_``): a tool for judging a change to the
reader on a shared machine, where two runs minutes apart see different machines. The past
commit's package is copied out of git and renamed (``robosurvey_<commit>``) so both readers
load side by side.

Run: ``.venv/bin/python benchmarks/_compare_logs.py COMMIT [RUNS] [LINES]``
"""

from __future__ import annotations

import importlib
import io
import os
import re
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from logs import SPEC_TOML, write_log

ROOT = Path(__file__).resolve().parents[1]


def archived(commit: str, folder: Path) -> Path:
    """The package of ``commit`` copied out of git into ``folder``: its ``src`` folder."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit, "src/robosurvey"],
        check=True,
        capture_output=True,
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    return folder / "src"


def past_reader(commit: str, folder: Path) -> Callable[..., Any]:
    """``read_encoder_log`` and ``robot_from_toml`` of ``commit``, imported under a new name."""
    name = f"robosurvey_{commit[:12]}"
    package = archived(commit, folder) / "robosurvey"
    for source in package.rglob("*.py"):
        text = source.read_text()
        text = re.sub(r"\brobosurvey\b(?=[. ])", name, text)
        source.write_text(text)
    package.rename(folder / name)
    sys.path.insert(0, str(folder))
    logs = importlib.import_module(f"{name}.io.logs")
    robot = importlib.import_module(f"{name}.robot")
    spec = robot.robot_from_toml(SPEC_TOML)
    return lambda path: logs.read_encoder_log(path, counter="u16", spec=spec)


def main(commit: str, runs: int, lines: int) -> None:
    import polars as pl

    from robosurvey.io.logs import read_encoder_log
    from robosurvey.robot import robot_from_toml

    spec = robot_from_toml(SPEC_TOML)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "counters.csv"
        write_log(path, lines)
        cases: dict[str, Callable[[], Any]] = {}
        past = past_reader(commit, Path(folder))
        cases[commit[:12]] = lambda: past(path)
        cases["this tree"] = lambda: read_encoder_log(path, counter="u16", spec=spec)
        cases["polars"] = lambda: pl.read_csv(path)
        print(f"load before: {os.getloadavg()}")
        for case in cases.values():
            case()
        wall: dict[str, list[float]] = {k: [] for k in cases}
        cpu: dict[str, list[float]] = {k: [] for k in cases}
        for _ in range(runs):
            for key, case in cases.items():
                c, t = time.process_time(), time.perf_counter()
                case()
                wall[key].append(time.perf_counter() - t)
                cpu[key].append(time.process_time() - c)
        print(f"load after: {os.getloadavg()}; {runs} runs each, best / median")
        for key in cases:
            ratio = [a / b for a, b in zip(wall[key], wall["polars"], strict=True)]
            work = [a / b for a, b in zip(cpu[key], cpu["polars"], strict=True)]
            print(
                f"{key:12s} wall {min(wall[key]):.3f} / {statistics.median(wall[key]):.3f} s, "
                f"CPU {min(cpu[key]):.3f} / {statistics.median(cpu[key]):.3f} s; to polars: "
                f"wall {min(ratio):.2f} / {statistics.median(ratio):.2f}, "
                f"CPU {min(work):.2f} / {statistics.median(work):.2f}"
            )


def command_line(
    run: Callable[[str, int, int], None], doc: str | None, runs: int, size: int
) -> None:
    """``run(COMMIT, RUNS, SIZE)`` from the command line's arguments (the usage, ``doc``,
    without any); ``runs`` and ``size`` where they are left out."""
    arguments = sys.argv[1:]
    if not arguments:
        sys.exit(doc)
    run(
        arguments[0],
        int(arguments[1]) if len(arguments) > 1 else runs,
        int(arguments[2]) if len(arguments) > 2 else size,
    )


if __name__ == "__main__":
    command_line(main, __doc__, 11, 10_000_000)
