"""Real fields on the command line: ``--area``, ``--obstacles``, ``--prior`` for ``survey`` and
``plan``, and ``robosurvey field`` to see how an area is rasterised."""

from __future__ import annotations

import argparse
import io
import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosurvey.cli.common import (
    OneLineParser,
    add_cell_arguments,
    cell_size,
    checked,
    emit,
    positive_int,
)
from robosurvey.cli.outputs import FIGURE, JSON, OutputKind, add_input, add_output
from robosurvey.errors import InputError
from robosurvey.units import parse_angle, parse_number

if TYPE_CHECKING:
    from robosurvey.coverage.field import Field
    from robosurvey.coverage.grid import Grid

__all__ = [
    "add_area_arguments",
    "add_field_arguments",
    "add_parsers",
    "field_from_args",
    "field_summary",
]


def _angle(text: str) -> float | str:
    """``auto``, or an angle: degrees when bare (``30``), else in its unit (``30deg``,
    ``0.52rad``; ``90deg`` was refused as "expected degrees")."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        return parse_angle(text, default_unit="deg")
    except InputError as err:
        raise InputError(f"{err}; give degrees (30, 30deg), radians (0.52rad) or auto") from None


CELLS = OutputKind(name="cell table", formats={".csv": "csv"}, default_format="csv", stdout=True)
"""``field --cells``: one CSV line per cell."""

grid_angle = checked(
    "grid angle",
    _angle,
    lambda v: v == "auto" or abs(v) <= 2 * math.pi,
    "must be within one turn (-360 to 360 degrees)",
)
fraction = checked("fraction", parse_number, lambda v: 0 < v <= 1, "must be in (0, 1]")


def add_field_arguments(parser: argparse.ArgumentParser) -> None:
    """The options that describe a real field (``docs/fields.md``)."""
    group = parser.add_argument_group("field (docs/fields.md)")
    add_input(
        group,
        "--area",
        type=Path,
        default=None,
        metavar="FILE",
        help="the area: a polygon (.geojson in lon/lat or with a crs member, .wkt in metres "
        "or with an SRID=EPSG; prefix) "
        "or a free-cell mask (.csv or .npy, 1 free, row 0 first); replaces --rows/--cols",
    )
    add_input(
        group,
        "--obstacles",
        type=Path,
        default=None,
        metavar="FILE",
        help="polygons the robot must not enter (.geojson or .wkt), each file in its own "
        "frame, read as --area's (lon/lat, a crs member, an SRID=EPSG; prefix, or metres) and "
        "projected into the area's (both geo-referenced, or both in metres)",
    )
    add_input(
        group,
        "--prior",
        type=Path,
        default=None,
        metavar="FILE",
        help="where the object is likely: a value per cell (.csv or .npy) or polygons with "
        "a numeric 'weight' property (.geojson); default uniform",
    )
    group.add_argument(
        "--grid-angle",
        type=grid_angle,
        default=0.0,
        metavar="DEG|auto",
        help="direction of the grid's columns in the area's metric frame, degrees "
        "counter-clockwise from x (east), -360 to 360 (30, 30deg or 0.52rad); auto: along "
        "the area's longer side (default 0)",
    )
    group.add_argument(
        "--min-free",
        type=fraction,
        default=0.5,
        metavar="FRACTION",
        help="a cell is free when at least this fraction of it is in the area and off the "
        "obstacles (default 0.5; 1 keeps only cells wholly inside)",
    )


def add_area_arguments(parser: argparse.ArgumentParser) -> None:
    """Everything that says what is surveyed, as ``survey``, ``plan`` and ``mission`` take it:
    ``--rows``/``--cols`` (an open rectangle) or the field options, the cell, the object and
    the sensor range; read back with :func:`field_from_args`."""
    parser.add_argument(
        "--rows",
        type=positive_int,
        default=None,
        help="cells along y (default 8; not with --area)",
    )
    parser.add_argument(
        "--cols",
        type=positive_int,
        default=None,
        help="cells along x (default 8; not with --area)",
    )
    add_cell_arguments(parser)
    add_field_arguments(parser)


def uses_field(args: argparse.Namespace) -> bool:
    """True when any of the field options was given."""
    return any(getattr(args, name) is not None for name in ("area", "obstacles", "prior"))


def field_from_args(
    args: argparse.Namespace, check: Callable[[Grid], None] | None = None
) -> Field:
    """The field the options describe (``--rows``/``--cols``, default 8 x 8, without
    ``--area``); ``check`` (the command's estimate, :mod:`robosurvey.budgets`) is called
    with the grid before any rasterising, and again with the field's grid, so that work too
    big is refused before it starts."""
    from robosurvey.io.fields import load_field

    rows, cols = args.rows, args.cols
    if args.area is None:
        rows, cols = (8 if rows is None else rows), (8 if cols is None else cols)
    field = load_field(
        cell_size=args.cell,
        area=args.area,
        rows=rows,
        cols=cols,
        obstacles=args.obstacles,
        prior=args.prior,
        angle=args.grid_angle,
        min_free=args.min_free,
        check=check,
    )
    if check is not None:
        check(field.grid)
    return field


def field_summary(field: Field, source: str | None = None) -> str:
    """Lines describing a field: grid, areas, frame, placement, prior."""
    import numpy as np

    from robosurvey.coverage.frames import scale_error_bound

    g = field.grid
    lines = [
        f"{'field ' + source + ': ' if source else ''}{g.rows} x {g.cols} cells of "
        f"{g.cell_size:g} m, {g.n_free} free ({g.area:.6g} m^2; the area is "
        f"{field.area.area:.6g} m^2"
        + (
            f", {field.free_space.area:.6g} m^2 off the obstacles"
            if not field.obstacles.is_empty
            else ""
        )
        + f"; a cell is free when {field.min_free:.0%} of it is)",
        f"metric frame: {field.frame.describe()}",
    ]
    if field.frame.is_georeferenced:
        lines.append(
            f"field radius {field.radius:.4g} m: distances in the metric frame are within "
            f"{scale_error_bound(field.radius):.1e} of the ellipsoid's"
        )
    x, y = field.placement.origin
    lines.append(
        f"grid: cell (0, 0)'s outer corner at ({x:.3f}, {y:.3f}) m, columns at "
        f"{math.degrees(field.placement.angle):.3f} deg"
    )
    if not g.is_uniform:
        w = g.cell_weights()
        r, c = np.unravel_index(int(np.argmax(w)), w.shape)
        lines.append(
            f"prior: from {w[g.free_mask()].min():.3g} to {w.max():.3g} per cell (largest at "
            f"({r}, {c}))"
        )
    return "\n".join(lines)


def cells_csv(field: Field) -> str:
    """One line per cell: ``row,col,free,fraction,prior,x_m,y_m`` and the input frame's axes
    for a geo-referenced field (centres), row-major."""
    import numpy as np

    g = field.grid
    cells = np.argwhere(np.ones(g.shape, dtype=bool))
    metric = field.metric_from_cells(cells)
    world = field.frame.world_from_metric(metric) if field.frame.is_georeferenced else None
    weights = g.cell_weights()
    head = "row,col,free,fraction,prior,x_m,y_m"
    if world is not None:
        head += ",{},{}".format(*field.frame.world_axes)
    out = io.StringIO()
    out.write(head + "\n")
    free, frac = g.free_mask(), field.free_fractions()
    for i, (r, c) in enumerate(cells.tolist()):
        line = (
            f"{r},{c},{int(free[r, c])},{frac[r, c]:.6g},{float(weights[r, c])!r},"
            f"{metric[i, 0]:.10g},{metric[i, 1]:.10g}"
        )
        if world is not None:
            line += f",{world[i, 0]:.12g},{world[i, 1]:.12g}"
        out.write(line + "\n")
    return out.getvalue()


def add_parsers(subparsers: argparse._SubParsersAction[OneLineParser]) -> None:
    """Register ``field``."""
    parser = subparsers.add_parser(
        "field",
        help="rasterise an area (with obstacles and a prior) into cells and describe it",
        description="Show how an area file becomes the grid the planners use: its cells, "
        "free area, frames, placement and prior; draw it, or write every cell (to build a "
        "per-cell prior or mask).",
    )
    parser.add_argument(
        "--rows", type=positive_int, default=None, help="cells along y without --area (8)"
    )
    parser.add_argument(
        "--cols", type=positive_int, default=None, help="cells along x without --area (8)"
    )
    parser.add_argument(
        "--cell",
        type=cell_size,
        default=0.3,
        metavar="SIZE",
        help="cell side, e.g. 5m or 30cm (metres; default 0.3)",
    )
    add_field_arguments(parser)
    add_output(parser, "--json", kind=JSON, metavar="FILE|-", help="write the summary as JSON")
    add_output(parser, "--plot", kind=FIGURE, metavar="FILE.png", help="draw the field")
    add_output(
        parser,
        "--cells",
        kind=CELLS,
        metavar="FILE.csv",
        help="write one line per cell: row,col,free,fraction,prior and its centre",
    )
    parser.set_defaults(handler=run_field)


def run_field(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey field``."""
    from robosurvey.budgets import check_field

    wanted = {"cells": args.outputs.wanted("cells"), "plot": args.outputs.wanted("plot")}
    field = field_from_args(args, lambda grid: check_field(grid, **wanted))
    source = str(args.area) if args.area is not None else None

    def figure() -> Any:
        from robosurvey.plot.fields import field_figure

        return field_figure(field, title=source)

    if args.outputs.wanted("cells"):
        args.outputs.put("cells", cells_csv(field))
    return emit(args, field.to_dict(), field_summary(field, source), figure)
