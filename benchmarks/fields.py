"""Speed and memory of real fields: rasterising the shipped L-shaped field, and its frames.

References, measured in the same run: the centre rule alone (``shapely.contains_xy`` on every
cell centre of the same grid, the least any rasteriser does), one float64 per cell (the
memory of the fractions alone), and pyproj's own transformer on the same points. No targets
were set for these; the figures are for the record (docs/fields.md quotes them).

Run: ``.venv/bin/python benchmarks/fields.py [cell metres, default 0.05]``
"""

from __future__ import annotations

import sys

import numpy as np
import shapely
from pyproj import Transformer

from _bench import Row, main, peak_rss_mib, timed
from robosurvey.coverage.field import field_from_polygon
from robosurvey.data import FIELDS_DIR
from robosurvey.io.fields import load_field

CELL = float(sys.argv[1]) if len(sys.argv) > 1 else 0.05


def rows() -> list[Row]:
    files = {
        "area": FIELDS_DIR / "l-field.geojson",
        "obstacles": FIELDS_DIR / "l-field-pond.geojson",
    }
    field = load_field(cell_size=CELL, angle="auto", **files)
    cells = field.grid.rows * field.grid.cols
    free_space = field.placement.geometry_to_grid(field.free_space)
    x, y = np.meshgrid(
        (np.arange(field.grid.cols) + 0.5) * CELL, (np.arange(field.grid.rows) + 0.5) * CELL
    )

    def centre_rule() -> object:
        return shapely.contains_xy(free_space, x, y)

    size = f"{field.grid.rows} x {field.grid.cols} cells of {CELL:g} m"
    out = [
        timed(
            f"rasterise the L-field and pond, {size}",
            lambda: field_from_polygon(
                field.area, cell_size=CELL, obstacles=field.obstacles, angle="auto"
            ),
            "centre rule on the same grid",
            centre_rule,
        ),
        timed(
            f"load the L-field, pond and prior from GeoJSON, {size}",
            lambda: load_field(
                cell_size=CELL, angle="auto", prior=FIELDS_DIR / "l-field-prior.geojson", **files
            ),
            "centre rule on the same grid",
            centre_rule,
        ),
    ]
    code = f"""
from robosurvey.data import FIELDS_DIR
from robosurvey.io.fields import load_field
load_field(cell_size={CELL!r}, angle="auto", area=FIELDS_DIR / "l-field.geojson",
           obstacles=FIELDS_DIR / "l-field-pond.geojson",
           prior=FIELDS_DIR / "l-field-prior.geojson")
"""
    floor = cells * 8 / 2**20
    peaks = tuple(peak_rss_mib(code) for _ in range(3))
    out.append(
        Row(
            name=f"peak memory of loading the field with its prior, {size}",
            unit="MiB",
            figures=peaks,
            reference="one float64 per cell",
            references=(floor,) * len(peaks),
            note=f"per cell: {np.median(peaks) * 2**20 / cells:.0f} bytes",
        )
    )
    rng = np.random.default_rng(1)
    lonlat = np.array([field.frame.lon0, field.frame.lat0]) + rng.uniform(
        -0.001, 0.001, (1_000_000, 2)
    )
    direct = Transformer.from_crs(field.frame.crs, field.frame.projection, always_xy=True)
    out.append(
        timed(
            "lon/lat to the field's metric frame, 1M points",
            lambda: field.frame.metric_from_world(lonlat),
            "pyproj Transformer.transform",
            lambda: direct.transform(lonlat[:, 0], lonlat[:, 1]),
            per=1e6,
            unit="points/s",
        )
    )
    return out


if __name__ == "__main__":
    main(rows)
