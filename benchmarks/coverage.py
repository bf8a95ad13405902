"""Speed and memory of the coverage code; prints JSON.

Targets (issue 2): planning 1000 x 1000 under 0.05 s (lawnmower, floodfill) and 2 s
(probabilistic); the exact CDF of a 256 x 256 path under 2 s; Monte Carlo at least 1,000,000
objects per second on an 8 x 8 path.

Run: ``.venv/bin/python benchmarks/coverage.py``
"""

from __future__ import annotations

import json

from _measure import max_rss_mib, measure  # beside this script, which Python puts on sys.path
from robosurvey.coverage import exact as exact_module
from robosurvey.coverage.exact import detection_cdf
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.montecarlo import simulate_detections
from robosurvey.coverage.planners import PLANNERS, plan


def main() -> None:
    out: dict[str, object] = {}
    target = Target.in_cells(0.5, 0.25, cell_size=0.3)
    big = Grid(rows=1000, cols=1000, cell_size=0.3)
    planning = {}
    for name in PLANNERS:
        seconds, peak, cells = measure(lambda name=name: plan(name, big, target), repeat=3)
        planning[name] = {
            "seconds": round(seconds, 4),
            "cells": len(cells),
            "peak_mib": round(peak, 1),
        }
    out["plan_1000x1000"] = planning

    grid = Grid(rows=256, cols=256, cell_size=0.3)
    exact = {}
    for name in PLANNERS:
        cells = plan(name, grid, target)
        detection_cdf(cells, grid, target)  # warm the pattern cache once, then time
        seconds, peak, _ = measure(lambda cells=cells: detection_cdf(cells, grid, target))
        exact[name] = {"seconds": round(seconds, 4), "peak_mib": round(peak, 1)}
    exact_module._pattern_probability.cache_clear()
    cells = plan("lawnmower", grid, target)
    seconds, _, _ = measure(lambda: detection_cdf(cells, grid, target), repeat=1)
    exact["lawnmower_cold_cache_seconds"] = round(seconds, 4)
    out["exact_cdf_256x256"] = exact

    small = Grid(rows=8, cols=8, cell_size=0.3)
    cells = plan("probabilistic", small, target)
    n = 2_000_000
    seconds, peak, _ = measure(
        lambda: simulate_detections(cells, small, target, trials=n, rng=1), repeat=2
    )
    out["montecarlo_8x8"] = {
        "objects": n,
        "objects_per_second": round(n / seconds),
        "peak_mib": round(peak, 1),
    }
    out["max_rss_mib"] = round(max_rss_mib(), 1)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
