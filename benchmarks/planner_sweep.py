"""The probabilistic planner against both baselines on every grid from 5 x 5 to 64 x 64.

For each object size, prints the number of grids where the probabilistic planner's exact
expected detection step is not lower than both lawn mower's and flood fill's (equal for point
objects), and the grids with the smallest margins. Grids are taken with rows <= cols; every
planner plans a transposed grid as the transpose, so the other half is the same.

Run: ``.venv/bin/python benchmarks/planner_sweep.py [DXxDY ...]`` (sides in cells).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.planners import PLANNERS, plan


def expected_steps(cells: np.ndarray, grid: Grid, target: Target) -> float:
    p = detection_probabilities(cells, grid, target)
    return float(np.dot(np.arange(len(p)), p) / p.sum())


def sweep(dx: float, dy: float, sides: range) -> dict[str, object]:
    target = Target(dx=dx, dy=dy)
    margins = []
    failures = []
    for rows in sides:
        for cols in sides:
            if cols < rows:
                continue
            grid = Grid(rows=rows, cols=cols, cell_size=1.0)
            e = {n: expected_steps(plan(n, grid, target), grid, target) for n in PLANNERS}
            base = min(e["lawnmower"], e["floodfill"])
            margin = (base - e["probabilistic"]) / base
            margins.append((margin, rows, cols))
            beaten = margin > 1e-12 if not target.is_point else margin > -1e-12
            if not beaten:
                failures.append({"rows": rows, "cols": cols, **e})
    margins.sort()
    return {
        "object_cells": [dx, dy],
        "grids": len(margins),
        "not_better": len(failures),
        "failures": failures[:10],
        "smallest_margins": [
            {"rows": r, "cols": c, "margin": round(m, 5)} for m, r, c in margins[:3]
        ],
        "margin_64x64": round(next(m for m, r, c in margins if (r, c) == (64, 64)), 4),
    }


def main() -> None:
    objects = sys.argv[1:] or ["0x0", "0.25x0.25", "0.5x0.25", "0.5x0.5", "1x1"]
    for text in objects:
        dx, dy = (float(v) for v in text.split("x"))
        start = time.perf_counter()
        result = sweep(dx, dy, range(5, 65))
        result["seconds"] = round(time.perf_counter() - start, 1)
        print(json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
