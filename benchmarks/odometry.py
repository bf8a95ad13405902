"""Speed and memory of the odometry code; prints JSON.

Targets (issue 3): batch integration of 10,000,000 intervals at least 20 million intervals
per second for ``midpoint`` and ``exact``; streaming at least 300,000 updates per second.

Run: ``.venv/bin/python benchmarks/odometry.py``
"""

from __future__ import annotations

import json
import math
import time

import numpy as np

from _measure import max_rss_mib, measure  # beside this script, which Python puts on sys.path
from robosurvey.odometry.methods import METHODS, integrate
from robosurvey.odometry.simulator import RobotErrors, pivot, simulate, straight
from robosurvey.odometry.streaming import Odometry
from robosurvey.robot import PAPER_ROBOT


def main() -> None:
    n = 10_000_000
    rng = np.random.default_rng(1)
    left, right = rng.integers(0, 9, n), rng.integers(0, 9, n)
    out: dict[str, object] = {"intervals": n}
    batch = {}
    for name in METHODS:
        seconds, peak, _ = measure(
            lambda name=name: integrate(left, right, PAPER_ROBOT, method=name)
        )
        batch[name] = {"intervals_per_second": round(n / seconds), "peak_mib": round(peak)}
    out["batch"] = batch

    m = 300_000
    ll, rr = left[:m].tolist(), right[:m].tolist()
    streaming = {}
    for name in METHODS:
        odo = Odometry(PAPER_ROBOT, method=name)
        start = time.perf_counter()
        for a, b in zip(ll, rr, strict=True):
            odo.update(a, b)
        streaming[name] = round(m / (time.perf_counter() - start))
    out["streaming_updates_per_second"] = streaming

    loops = 4000  # squares of 4 m with pivot turns: about 1.1 million intervals
    program = [
        seg
        for _ in range(loops)
        for seg in (straight(PAPER_ROBOT, 4.0), pivot(PAPER_ROBOT, -math.pi / 2))
    ]
    errors = RobotErrors(ed=1.001, eb=0.995, slip=0.01, bump_rate=0.01, bump_heading=0.01)
    seconds, peak, sim = measure(
        lambda: simulate(program, PAPER_ROBOT, errors=errors, rng=1), repeat=2
    )
    out["simulator"] = {
        "intervals": len(sim.counts),
        "segments": len(program),
        "intervals_per_second": round(len(sim.counts) / seconds),
        "peak_mib": round(peak),
    }
    out["max_rss_mib"] = round(max_rss_mib())
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
