"""The probabilistic planner against both baselines on every grid from 5 x 5 to 64 x 64.

For each object size (in cells), prints the number of grids where the probabilistic
planner's exact expected detection step is not lower than both lawn mower's and flood fill's
(for point objects, where they tie, lower than), and the smallest margin.

Run: ``.venv/bin/python benchmarks/planner_sweep.py [DXxDY ...]``
"""

from __future__ import annotations

import json
import sys
import time

from robosurvey.coverage.grid import Target
from robosurvey.coverage.survey import sweep_grids


def main() -> None:
    objects = sys.argv[1:] or ["0x0", "0.25x0.25", "0.5x0.25", "0.5x0.5", "1x1"]
    for text in objects:
        dx, dy = (float(v) for v in text.split("x"))
        start = time.perf_counter()
        result = sweep_grids(Target(dx=dx, dy=dy), range(5, 65))
        doc = result.to_dict()
        doc["margin_64x64"] = round(result.margins[(64, 64)], 4)
        doc["seconds"] = round(time.perf_counter() - start, 1)
        print(json.dumps(doc), flush=True)


if __name__ == "__main__":
    main()
