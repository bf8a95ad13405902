"""Cell paths in and out: CSV (``row,col``) and JSON, with cells and metric coordinates."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.field import Field
from robosurvey.coverage.frames import LONLAT
from robosurvey.coverage.grid import Grid, check_cells, world_from_cells
from robosurvey.errors import InputError, LogFormatError, PathError
from robosurvey.io.atomic import write_text_atomic
from robosurvey.io.text import csv_rows, file_int, is_file_number, read_user_text, shown

__all__ = [
    "PATH_FORMATS",
    "path_text",
    "path_to_csv",
    "path_to_geojson",
    "path_to_json",
    "read_path_csv",
    "turns_text",
    "write_path",
]


def read_path_csv(path: str | Path, grid: Grid) -> NDArray[np.int64]:
    """Read a cell path from CSV with a ``row,col`` header, one visited cell per line.

    Other columns are ignored, so the output of ``robosurvey plan --out path.csv`` reads back.

    Raises
    ------
    LogFormatError
        The file cannot be read, lacks the columns, or a line is not two integers.
    PathError
        The path jumps, leaves the grid or does not start at (0, 0); the message names the line.
    """
    text = read_user_text(path, what="path file")
    rows = csv_rows(text)
    if not rows:
        raise LogFormatError(f"{path}: empty file, expected a header with columns row,col")
    first, header = rows[0]
    names = [h.strip() for h in header]
    if len(names) >= 2 and all(is_file_number(n) for n in names):  # the log reader's rule
        raise LogFormatError(
            f"{path}: line {first}: the path starts with numbers ({shown(','.join(names))}), "
            "not a header; add a first line row,col (the CSV plan --out path.csv writes has it)",
            line=first,
        )
    if "row" not in names or "col" not in names:
        raise LogFormatError(
            f"{path}: line {first}: expected columns row,col (a CSV such as plan --out "
            f"path.csv writes), found {shown(','.join(names))}",
            line=first,
        )
    i_row, i_col = names.index("row"), names.index("col")
    cells, lines = [], []
    for line_no, fields in rows[1:]:
        try:
            cell = (file_int(fields[i_row]), file_int(fields[i_col]))
            if max(abs(cell[0]), abs(cell[1])) > 2**31:
                raise ValueError("too large")
            cells.append(cell)
        except (ValueError, IndexError):
            raise LogFormatError(
                f"{path}: line {line_no}: expected integer row,col, got "
                f"{shown(','.join(fields))!r}",
                line=line_no,
            ) from None
        lines.append(line_no)
    if not cells:
        raise LogFormatError(f"{path}: no cells after the header")
    try:
        return check_cells(np.array(cells), grid, lines=np.array(lines))
    except PathError as err:
        raise PathError(f"{path}: {err}", index=err.index, line=err.line) from None


def _positions(
    cells: NDArray[np.int64], grid: Grid, field: Field | None
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Cell centres in the metric frame, and in the input's frame when it is geo-referenced."""
    if field is None:
        return world_from_cells(cells, grid), None
    if field.grid is not grid and not field.grid.same_as(grid):
        raise InputError("the field's grid is not the grid the path was planned on")
    metric = field.metric_from_cells(cells)
    if not field.frame.is_georeferenced:
        return metric, None
    return metric, field.frame.world_from_metric(metric)


def _points_csv(first: str, cells: NDArray[np.int64], grid: Grid, field: Field | None) -> str:
    """CSV of cells with a counter column ``first``, ``row,col,x_m,y_m`` and, for a
    geo-referenced ``field``, the input frame's two axes; written by polars' CSV writer (as
    :mod:`robosurvey.io.trajectories`), metric coordinates rounded to 1e-9 m and world ones to
    1e-12 (as the JSON formats), so each is written with the fewest digits that read back."""
    import polars as pl  # only here: reading a path, or writing it as JSON, needs no polars

    metric, world = _positions(cells, grid, field)
    metric = metric.round(9)
    columns: dict[str, Any] = {
        first: np.arange(len(cells), dtype=np.int64),
        "row": cells[:, 0],
        "col": cells[:, 1],
        "x_m": metric[:, 0],
        "y_m": metric[:, 1],
    }
    if world is not None and field is not None:
        world = world.round(12)
        u, v = field.frame.world_axes
        columns |= {u: world[:, 0], v: world[:, 1]}
    return pl.DataFrame(columns).write_csv()


def path_to_csv(cells: NDArray[np.int64], grid: Grid, *, field: Field | None = None) -> str:
    """CSV text with columns ``step,row,col,x_m,y_m`` (cell centres in the metric frame), and
    the input frame's two axes (``lon,lat`` or ``easting,northing``) for a geo-referenced
    ``field``."""
    return _points_csv("step", cells, grid, field)


def _field_properties(field: Field | None) -> dict[str, Any]:
    if field is None:
        return {}
    p = field.placement
    props: dict[str, Any] = {
        "grid_origin_m": [round(v, 9) for v in p.origin],
        "grid_angle_deg": round(math.degrees(p.angle), 12),
    }
    if field.frame.is_georeferenced:
        props["crs"] = field.frame.crs
        props["metric_frame"] = field.frame.projection
    return props


def path_to_json(
    cells: NDArray[np.int64], grid: Grid, *, field: Field | None = None, **extra: Any
) -> str:
    """JSON text with the grid, the cells ``[[row, col], ...]``, ``xy_m`` centres (metric
    frame) and, for a geo-referenced ``field``, ``world`` centres in the input's frame."""
    return _points_json("cells", cells, grid, field, extra)


def _points_json(
    key: str, points: NDArray[np.int64], grid: Grid, field: Field | None, extra: dict[str, Any]
) -> str:
    """JSON of cells under ``key`` with their ``xy_m`` centres (and ``world`` ones)."""
    metric, world = _positions(points, grid, field)
    doc: dict[str, Any] = {
        "grid": {"rows": grid.rows, "cols": grid.cols, "cell_size_m": grid.cell_size},
        **_field_properties(field),
        **extra,
        key: points.tolist(),
        "xy_m": metric.round(9).tolist(),
    }
    if world is not None and field is not None:
        doc["world_axes"] = list(field.frame.world_axes)
        doc["world"] = world.round(12).tolist()
    return json.dumps(doc, indent=1) + "\n"


def _coordinates(
    points: NDArray[np.int64], grid: Grid, field: Field | None
) -> NDArray[np.float64]:
    """The GeoJSON coordinates of cell centres: in the input's frame for a geo-referenced
    ``field``, else in the local metric frame."""
    metric, world = _positions(points, grid, field)
    return metric.round(9) if world is None else world.round(12)


def _line_string(xy: NDArray[np.float64], field: Field | None) -> dict[str, Any]:
    """A GeoJSON LineString through ``xy``; RFC 7946 (3.1.4) asks two or more positions, so a
    path of one cell has its cell twice (it stays where it starts). In longitude/latitude a
    path across the antimeridian is cut there into a MultiLineString (RFC 7946, 3.1.9)."""
    line = xy.tolist()
    if len(line) == 1:
        line *= 2
    if field is not None and field.frame.crs == LONLAT:
        parts = _cut_at_antimeridian(line)
        if len(parts) > 1:
            return {"type": "MultiLineString", "coordinates": parts}
    return {"type": "LineString", "coordinates": line}


def _cut_at_antimeridian(line: list[list[float]]) -> list[list[list[float]]]:
    """``line`` (lon, lat positions) in parts, cut where a step crosses longitude 180: each
    part ends (and the next starts) at the crossing, its latitude interpolated along the step
    in degrees (a cell's step is metres long: the error is far below a millimetre)."""
    parts = [[line[0]]]
    for (lon0, lat0), (lon1, lat1) in itertools.pairwise(line):
        if abs(lon1 - lon0) > 180:
            edge = math.copysign(180.0, lon0)
            across = lon1 + math.copysign(360.0, lon0)  # lon1 on lon0's side of the edge
            lat = lat0 + (edge - lon0) / (across - lon0) * (lat1 - lat0)
            parts[-1].append([edge, lat])
            parts.append([[-edge, lat]])
        parts[-1].append([lon1, lat1])
    return parts


def _feature_collection(
    features: list[dict[str, Any]], field: Field | None, properties: dict[str, Any]
) -> str:
    """GeoJSON text of ``features``, its ``properties`` naming the frame (and a ``crs``
    member for a frame other than longitude/latitude)."""
    frame = (
        "local metric: x along columns, y along rows, metres"
        if field is None
        else field.frame.describe()
    )
    doc: dict[str, Any] = {
        "type": "FeatureCollection",
        "properties": {"frame": frame, **properties, **_field_properties(field)},
        "features": features,
    }
    if field is not None and field.frame.crs not in (None, LONLAT):
        doc["crs"] = {"type": "name", "properties": {"name": field.frame.crs}}
    return json.dumps(doc) + "\n"


def path_to_geojson(
    cells: NDArray[np.int64], grid: Grid, *, field: Field | None = None, **extra: Any
) -> str:
    """GeoJSON of a path: a LineString through the cell centres and one Point per distinct
    cell with the steps at which it is visited.

    For a geo-referenced ``field`` the coordinates are in the input's frame: WGS 84
    longitude/latitude (RFC 7946) for GeoJSON read without a ``crs`` member, else that CRS,
    named again in a ``crs`` member. Otherwise they are in the area's local metric frame
    (metres; for a plain grid x along columns, y along rows from the corner of cell (0, 0)),
    which the collection's ``properties`` say; GIS tools draw them as a local projected frame.
    """
    xy = _coordinates(cells, grid, field)
    visits: dict[tuple[int, int], list[int]] = {}
    for k, cell in enumerate(map(tuple, cells.tolist())):
        visits.setdefault(cell, []).append(k)
    features = [
        {
            "type": "Feature",
            "geometry": _line_string(xy, field),
            "properties": {"kind": "path", "steps": len(cells) - 1, **extra},
        }
    ]
    for (row, col), steps in visits.items():
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": xy[steps[0]].tolist()},
                "properties": {
                    "kind": "cell",
                    "row": row,
                    "col": col,
                    "step": steps[0],
                    "visits": steps,
                },
            }
        )
    grid_properties = {"rows": grid.rows, "cols": grid.cols, "cell_size_m": grid.cell_size}
    return _feature_collection(features, field, grid_properties)


PATH_FORMATS: Final = ("csv", "json", "geojson")
"""The formats :func:`path_text` writes, chosen by the file's suffix."""


def path_text(
    fmt: str, cells: NDArray[np.int64], grid: Grid, *, field: Field | None = None, **extra: Any
) -> str:
    """A path as text in ``fmt`` (``csv``, ``json`` or ``geojson``), in the ``field``'s frames
    when given; ``extra`` goes into the JSON formats' properties."""
    if fmt == "json":
        return path_to_json(cells, grid, field=field, **extra)
    if fmt == "geojson":
        return path_to_geojson(cells, grid, field=field, **extra)
    if fmt == "csv":
        return path_to_csv(cells, grid, field=field)
    raise InputError(f"path format must be one of {', '.join(PATH_FORMATS)}, got {fmt!r}")


def write_path(
    path: str | Path,
    cells: NDArray[np.int64],
    grid: Grid,
    *,
    field: Field | None = None,
    **extra: Any,
) -> None:
    """Write a path atomically as CSV, JSON or GeoJSON, by the file's extension (in the
    ``field``'s frames when given)."""
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in PATH_FORMATS:
        raise PathError(f"path output must end in .csv, .json or .geojson, got {str(path)!r}")
    write_text_atomic(path, path_text(suffix, cells, grid, field=field, **extra))


def turns_text(
    fmt: str,
    points: NDArray[np.int64],
    grid: Grid,
    *,
    field: Field | None = None,
    **extra: Any,
) -> str:
    """A path's turn points (``(M + 1, 2)`` cells: start, each cell where the heading changes,
    end) as text in ``fmt``, in the ``field``'s frames when given (as :func:`path_text`): CSV
    ``point,row,col,x_m,y_m`` (plus the input frame's axes); JSON with ``turns`` ``[[row,
    col], ...]`` and their ``xy_m`` (and ``world``); GeoJSON, one LineString through them.
    Consecutive points share a row or a column, so straight lines join them in every frame."""
    if fmt == "csv":
        return _points_csv("point", points, grid, field)
    if fmt == "json":
        return _points_json("turns", points, grid, field, extra)
    if fmt == "geojson":
        line = {
            "type": "Feature",
            "geometry": _line_string(_coordinates(points, grid, field), field),
            "properties": {"kind": "turn points", "points": len(points), **extra},
        }
        return _feature_collection([line], field, {})
    raise InputError(f"path format must be one of {', '.join(PATH_FORMATS)}, got {fmt!r}")
