"""The probabilistic planner against both baselines on every grid from 5 x 5 to 64 x 64.

For an object size (in cells), counts the grids where the probabilistic planner's exact
expected detection step is not lower than both lawn mower's and flood fill's (for point
objects, where they tie, lower than). ``make bench`` sweeps one size (0.5 x 0.5 cells, about
20 s); give others on the command line.

Run: ``.venv/bin/python benchmarks/planner_sweep.py [DXxDY ...]``
"""

from __future__ import annotations

import sys

from _bench import Row, Target, main
from robosurvey.coverage.grid import Target as ObjectSize
from robosurvey.coverage.survey import sweep_grids


def rows(objects: tuple[str, ...] = ("0.5x0.5",)) -> list[Row]:
    out = []
    for text in objects:
        dx, dy = (float(v) for v in text.split("x"))
        result = sweep_grids(ObjectSize(dx=dx, dy=dy), range(5, 65))
        doc = result.to_dict()
        out.append(
            Row(
                name=f"grids where probabilistic is not better, object {text}",
                unit="grids",
                figures=(float(doc["not_better"]),),
                reference="grids swept",
                references=(float(doc["grids"]),),
                targets=(Target(on="figure", at_most=0),),
                note=f"smallest margin {doc['smallest_margin']:.4f} at {doc['smallest_at']}, "
                f"64x64 margin {result.margins[(64, 64)]:.4f}",
            )
        )
    return out


if __name__ == "__main__":
    main(lambda: rows(tuple(sys.argv[1:]) or ("0x0", "0.25x0.25", "0.5x0.25", "0.5x0.5", "1x1")))
