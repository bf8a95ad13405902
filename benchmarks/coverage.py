"""Speed of the coverage code: planners, the exact CDF, the Monte Carlo.

Target: Monte Carlo at least 1,000,000 objects per second on an 8 x 8 path (issue 2). The
planners' targets on 1000 x 1000 are in ``planners.py``.

Run: ``.venv/bin/python benchmarks/coverage.py``
"""

from __future__ import annotations

import numpy as np

from _bench import Row, Target, main, timed
from robosurvey.coverage.exact import detection_cdf
from robosurvey.coverage.grid import Grid
from robosurvey.coverage.grid import Target as ObjectSize
from robosurvey.coverage.montecarlo import simulate_detections
from robosurvey.coverage.planners import PLANNERS, plan


def rows() -> list[Row]:
    target = ObjectSize.in_cells(0.5, 0.25, cell_size=0.3)
    out = []  # the planners on 1000 x 1000: benchmarks/planners.py
    grid = Grid(rows=256, cols=256, cell_size=0.3)
    lawn = plan("lawnmower", grid, target)
    for name in PLANNERS:
        cells = plan(name, grid, target)
        out.append(
            timed(
                f"exact CDF, {name} path 256x256",
                lambda cells=cells: detection_cdf(cells, grid, target),
                "plan lawnmower 256x256",
                lambda: plan("lawnmower", grid, target),
            )
        )
    del lawn
    small = Grid(rows=8, cols=8, cell_size=0.3)
    cells = plan("probabilistic", small, target)
    n = 1_000_000
    out.append(
        timed(
            "Monte Carlo 8x8",
            lambda: simulate_detections(cells, small, target, trials=n, rng=1),
            "numpy drawing 2 uniforms per object",
            lambda: np.random.default_rng(1).random((n, 2)),
            per=n,
            unit="objects/s",
            targets=(Target(on="figure", at_least=1_000_000),),
        )
    )
    return out


if __name__ == "__main__":
    main(rows)
