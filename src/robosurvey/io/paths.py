"""Cell paths in and out: CSV (``row,col``) and JSON, with cells and metric coordinates."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.coverage.grid import Grid, check_cells, world_from_cells
from robosurvey.errors import InputError, LogFormatError, PathError
from robosurvey.io.atomic import write_text_atomic
from robosurvey.io.text import read_user_text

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
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        raise LogFormatError(f"{path}: empty file, expected a header with columns row,col")
    names = [h.strip() for h in header]
    if "row" not in names or "col" not in names:
        raise LogFormatError(
            f"{path}: line 1: expected columns row,col, found {','.join(names)}", line=1
        )
    i_row, i_col = names.index("row"), names.index("col")
    cells, lines = [], []
    for line_no, fields in enumerate(reader, start=2):
        if not fields or all(not f.strip() for f in fields):
            continue
        try:
            cells.append((int(fields[i_row]), int(fields[i_col])))
        except (ValueError, IndexError):
            raise LogFormatError(
                f"{path}: line {line_no}: expected integer row,col, got {','.join(fields)!r}",
                line=line_no,
            ) from None
        lines.append(line_no)
    if not cells:
        raise LogFormatError(f"{path}: no cells after the header")
    try:
        return check_cells(np.array(cells), grid, lines=np.array(lines))
    except PathError as err:
        raise PathError(f"{path}: {err}", index=err.index, line=err.line) from None


def path_to_csv(cells: NDArray[np.int64], grid: Grid) -> str:
    """CSV text with columns ``step,row,col,x_m,y_m`` (cell centres in the area frame)."""
    xy = world_from_cells(cells, grid)
    out = io.StringIO()
    out.write("step,row,col,x_m,y_m\n")
    for k, ((r, c), (x, y)) in enumerate(zip(cells.tolist(), xy.tolist(), strict=True)):
        out.write(f"{k},{r},{c},{x:.6g},{y:.6g}\n")
    return out.getvalue()


def path_to_json(cells: NDArray[np.int64], grid: Grid, **extra: Any) -> str:
    """JSON text with the grid, the cells ``[[row, col], ...]`` and ``xy_m`` centres."""
    doc = {
        "grid": {"rows": grid.rows, "cols": grid.cols, "cell_size_m": grid.cell_size},
        **extra,
        "cells": cells.tolist(),
        "xy_m": world_from_cells(cells, grid).round(9).tolist(),
    }
    return json.dumps(doc, indent=1) + "\n"


def path_to_geojson(cells: NDArray[np.int64], grid: Grid, **extra: Any) -> str:
    """GeoJSON (RFC 7946) of a path: a LineString through the cell centres and one Point per
    distinct cell with the steps at which it is visited.

    Coordinates are in the area's local metric frame (x along columns, y along rows, metres
    from the corner of cell (0, 0)), not longitude and latitude; the collection's
    ``properties`` say so. GIS tools draw them as a local projected frame.
    """
    xy = world_from_cells(cells, grid).round(9)
    visits: dict[tuple[int, int], list[int]] = {}
    for k, cell in enumerate(map(tuple, cells.tolist())):
        visits.setdefault(cell, []).append(k)
    features = [
        {
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": xy.tolist()},
            "properties": {"kind": "path", "steps": len(cells) - 1, **extra},
        }
    ]
    for (row, col), steps in visits.items():
        centre = [round((col + 0.5) * grid.cell_size, 9), round((row + 0.5) * grid.cell_size, 9)]
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": centre},
                "properties": {
                    "kind": "cell",
                    "row": row,
                    "col": col,
                    "step": steps[0],
                    "visits": steps,
                },
            }
        )
    doc = {
        "type": "FeatureCollection",
        "properties": {
            "frame": "local metric: x along columns, y along rows, metres",
            "rows": grid.rows,
            "cols": grid.cols,
            "cell_size_m": grid.cell_size,
        },
        "features": features,
    }
    return json.dumps(doc) + "\n"


PATH_FORMATS: Final = ("csv", "json", "geojson")
"""The formats :func:`path_text` writes, chosen by the file's suffix."""


def path_text(fmt: str, cells: NDArray[np.int64], grid: Grid, **extra: Any) -> str:
    """A path as text in ``fmt`` (``csv``, ``json`` or ``geojson``); ``extra`` goes into the
    JSON formats' properties."""
    if fmt == "json":
        return path_to_json(cells, grid, **extra)
    if fmt == "geojson":
        return path_to_geojson(cells, grid, **extra)
    if fmt == "csv":
        return path_to_csv(cells, grid)
    raise InputError(f"path format must be one of {', '.join(PATH_FORMATS)}, got {fmt!r}")


def write_path(path: str | Path, cells: NDArray[np.int64], grid: Grid, **extra: Any) -> None:
    """Write a path atomically as CSV, JSON or GeoJSON, by the file's extension."""
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in PATH_FORMATS:
        raise PathError(f"path output must end in .csv, .json or .geojson, got {str(path)!r}")
    write_text_atomic(path, path_text(suffix, cells, grid, **extra))


def turns_text(fmt: str, points: NDArray[np.int64], grid: Grid, **extra: Any) -> str:
    """A path's turn points (``(M + 1, 2)`` cells: start, each cell where the heading changes,
    end) as text in ``fmt``: CSV ``point,row,col,x_m,y_m``; JSON ``{"turns": [[row, col],
    ...], "xy_m": [[x, y], ...], ...}``; GeoJSON, one LineString through them in the area's
    local metric frame (as :func:`path_to_geojson`). ``extra`` goes into the JSON formats'
    properties."""
    xy = world_from_cells(points, grid)
    if fmt == "csv":
        index = np.arange(len(points))
        table = np.column_stack([index, points, xy])
        rows = [f"{int(k)},{int(r)},{int(c)},{x:.6f},{y:.6f}" for k, r, c, x, y in table.tolist()]
        return "point,row,col,x_m,y_m\n" + "\n".join(rows) + "\n"
    if fmt == "json":
        doc = {"turns": points.tolist(), "xy_m": xy.round(9).tolist(), **extra}
        return json.dumps(doc) + "\n"
    if fmt == "geojson":
        line = {
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": xy.round(9).tolist()},
            "properties": {"kind": "turn points", "points": len(points), **extra},
        }
        frame = "local metric: x along columns, y along rows, metres"
        collection = {"type": "FeatureCollection", "properties": {"frame": frame}}
        return json.dumps({**collection, "features": [line]}) + "\n"
    raise InputError(f"path format must be one of {', '.join(PATH_FORMATS)}, got {fmt!r}")
