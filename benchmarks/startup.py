"""How fast the command line starts: whole ``robosurvey`` processes against ``import numpy``.

Users run the commands in loops over a robot's logs and in shell pipelines, so each process's
start counts. The reference is a Python process that only imports numpy, timed in the same
run, interleaved: a command should start in about the time the interpreter and numpy take.
Target (the session's brief): ``robosurvey --help`` at most that (ratio <= 1); it imports no
numpy at all (``robosurvey.choices``; ``tests/test_core_light.py``). The two rows without a
target are small real commands, whose time is mostly their imports: ``odometry run`` needs
numpy and polars (the log reader and the trajectory writer), ``plan`` numpy, shapely (the field
and the block model) and polars (the path's CSV writer), and plans for about 0.15 s.

Every process runs as an installed package does, with its compiled bytecode: this workplace sets
``PYTHONDONTWRITEBYTECODE=1``, under which each process would compile robosurvey's sources
again (0.03-0.3 s, more the more modules a command imports), so the processes here keep their
``.pyc`` files in a folder of their own (``PYTHONPYCACHEPREFIX``), filled by the warm-up run.

Run: ``.venv/bin/python benchmarks/startup.py [RUNS]``; ``benchmarks/_compare_startup.py
COMMIT`` times the same commands of a past commit beside this tree's.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from _bench import Row, Target, cached_bytecode, main, process, timed
from odometry_run import ROBOT, write_log

RUNS = 9
"""Processes of each command and of the reference (more than ``_bench.RUNS``: each is short)."""
INTERVALS = 1_000
REFERENCE = [sys.executable, "-c", "import numpy"]


def commands(here: Path, intervals: int = INTERVALS) -> dict[str, list[str]]:
    """The measured command lines (after ``robosurvey``), their inputs written into ``here``."""
    log, robot = here / "log.csv", here / "robot.toml"
    write_log(log, intervals)
    robot.write_text(ROBOT)
    run = ["odometry", "run", str(log), "--robot", str(robot), "--counter", "u16"]
    return {
        "robosurvey --help": ["--help"],
        f"robosurvey odometry run, {intervals:,}-interval log": [
            *run,
            "--out",
            str(here / "traj.csv"),
        ],
        "robosurvey plan, 8 x 8": ["plan", "--rows", "8", "--cols", "8"],
    }


def rows(runs: int = RUNS) -> list[Row]:
    cli = str(Path(sys.executable).with_name("robosurvey"))
    with tempfile.TemporaryDirectory() as folder:
        env = cached_bytecode(Path(folder) / "pyc")
        out = []
        for name, words in commands(Path(folder)).items():
            targets = (Target(on="ratio", at_most=1.0),) if words == ["--help"] else ()
            row = timed(
                name,
                process([cli, *words], env),
                "python -c 'import numpy' (a process)",
                process(REFERENCE, env),
                runs=runs,
                targets=targets,
            )
            out.append(row)
    return out


if __name__ == "__main__":
    main(lambda: rows(int(sys.argv[1]) if len(sys.argv) > 1 else RUNS))
