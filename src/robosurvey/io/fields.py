"""Survey areas, obstacles and prior maps from files, assembled into a field.

Formats, chosen by the file's suffix (``docs/fields.md``):

- ``.geojson`` / ``.json``: GeoJSON (RFC 7946) Polygon, MultiPolygon, Feature or
  FeatureCollection of those. Coordinates are WGS 84 longitude/latitude unless the object
  has a ``crs`` member (GeoJSON 2008) naming another CRS pyproj knows
  (``{"type": "name", "properties": {"name": "EPSG:32629"}}``). A prior's features carry a
  numeric ``weight`` property.
- ``.wkt``: one WKT Polygon or MultiPolygon per line, in a local metric frame (metres), or
  all in the CRS an extended-WKT prefix names (``SRID=4326;POLYGON(...)``, PostGIS's EWKT:
  EPSG's code, coordinates in x, y order, so 4326 is longitude/latitude).
- ``.csv`` / ``.npy``: a value per cell, row 0 on the first line: a free-cell mask (1 free,
  0 blocked) or a prior (finite, non-negative).
"""

from __future__ import annotations

import io
import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, Literal

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry

from robosurvey.coverage.field import (
    Field,
    check_polygonal,
    field_from_mask,
    field_from_polygon,
    field_of_grid,
    frame_for,
    prior_from_polygons,
    to_metric,
)
from robosurvey.coverage.frames import LONLAT, Frame, check_crs
from robosurvey.coverage.grid import Grid
from robosurvey.errors import InputError, LogFormatError
from robosurvey.io.text import (
    counted,
    csv_rows,
    file_float,
    is_file_number,
    is_skipped,
    read_user_bytes,
    read_user_text,
    shown,
    text_lines,
)

__all__ = [
    "GEOMETRY_SUFFIXES",
    "GRID_SUFFIXES",
    "Shapes",
    "load_field",
    "read_cell_values",
    "read_prior",
    "read_shapes",
]

GEOMETRY_SUFFIXES: Final = (".geojson", ".json", ".wkt")
GRID_SUFFIXES: Final = (".csv", ".npy")


@dataclass(frozen=True, slots=True, kw_only=True)
class Shapes:
    """Polygons read from one file, in the file's own frame.

    Attributes
    ----------
    source
        The file name, for messages.
    crs
        The file's CRS (:data:`~robosurvey.coverage.frames.LONLAT` for RFC 7946 GeoJSON), or
        ``None`` for a local metric frame (WKT without an SRID).
    parts
        One Polygon or MultiPolygon per feature (GeoJSON) or line (WKT).
    properties
        The features' properties (empty mappings for WKT and bare geometries).
    """

    source: str
    crs: str | None
    parts: tuple[BaseGeometry, ...]
    properties: tuple[dict[str, Any], ...]

    @property
    def geometry(self) -> BaseGeometry:
        """The union of the parts."""
        if len(self.parts) == 1:
            return self.parts[0]
        return shapely.union_all(self.parts)


def _suffix(path: Path, allowed: tuple[str, ...], what: str) -> str:
    suffix = path.suffix.lower()
    if suffix not in allowed:
        raise InputError(
            f"{what} {str(path)!r}: unknown file type {suffix or '(none)'!r}; use "
            + ", ".join(allowed)
        )
    return suffix


def _checked_polygon(geometry: BaseGeometry, where: str) -> BaseGeometry:
    geometry = shapely.force_2d(geometry)
    if geometry.geom_type not in ("Polygon", "MultiPolygon"):
        raise InputError(f"{where} is a {geometry.geom_type}; only Polygon and MultiPolygon")
    if geometry.is_empty:
        raise InputError(f"{where} is empty")
    return check_polygonal(geometry, where)  # valid, finite: before any union of the parts


def _geojson_crs(doc: dict[str, Any], source: str) -> str:
    member = doc.get("crs")
    if member is None:
        return LONLAT
    name = member.get("properties", {}).get("name") if isinstance(member, dict) else None
    if not (isinstance(member, dict) and member.get("type") == "name" and isinstance(name, str)):
        raise InputError(
            f"{source}: the 'crs' member {json.dumps(member)[:80]} cannot be read; leave it out "
            'for WGS 84 lon/lat or write {"type": "name", "properties": {"name": "EPSG:..."}}'
        )
    try:
        check_crs(name)
    except InputError as err:
        raise InputError(f"{source}: {err}") from None
    return name


def _planar(geometry: dict[str, Any]) -> dict[str, Any]:
    """``geometry`` with every position cut to its first two numbers: RFC 7946 (3.1.1) lets a
    position have more (an altitude, a measure), and not all positions the same number."""

    def cut(value: Any) -> Any:
        if isinstance(value, list) and value and not isinstance(value[0], list):
            return value[:2]
        return [cut(v) for v in value] if isinstance(value, list) else value

    if "coordinates" not in geometry:
        return geometry
    return {**geometry, "coordinates": cut(geometry["coordinates"])}


def _geojson(text: str, source: str) -> Shapes:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as err:
        raise LogFormatError(
            f"{source}: line {err.lineno} column {err.colno}: not JSON ({err.msg})",
            line=err.lineno,
        ) from None
    if not isinstance(doc, dict) or not isinstance(doc.get("type"), str):
        raise InputError(f"{source}: not a GeoJSON object (no 'type' member)")
    kind = doc["type"]
    if kind == "FeatureCollection":
        features = doc.get("features")
        if not isinstance(features, list) or not features:
            raise InputError(f"{source}: the FeatureCollection has no features")
    elif kind == "Feature":
        features = [doc]
    elif kind in ("Polygon", "MultiPolygon"):
        features = [{"type": "Feature", "geometry": doc, "properties": {}}]
    else:
        raise InputError(
            f"{source}: a GeoJSON {kind} cannot be an area; give a Polygon, MultiPolygon, "
            "Feature or FeatureCollection"
        )
    parts, properties = [], []
    for i, feature in enumerate(features, start=1):
        where = f"{source}: feature {i}" if kind == "FeatureCollection" else source
        if not isinstance(feature, dict) or not isinstance(feature.get("geometry"), dict):
            raise InputError(f"{where} has no geometry")
        try:
            geometry = shapely.geometry.shape(_planar(feature["geometry"]))
        except KeyError as err:
            raise InputError(f"{where}: the geometry has no {err} member") from None
        except (TypeError, ValueError, IndexError, AttributeError) as err:
            raise InputError(f"{where}: not a GeoJSON geometry ({err})") from None
        except shapely.errors.ShapelyError as err:
            raise InputError(f"{where}: not a valid geometry ({err})") from None
        parts.append(_checked_polygon(geometry, where))
        props = feature.get("properties")
        properties.append(props if isinstance(props, dict) else {})
    return Shapes(
        source=source,
        crs=_geojson_crs(doc, source),
        parts=tuple(parts),
        properties=tuple(properties),
    )


_SRID: Final = re.compile(r"\s*srid\s*=\s*([^;]*?)\s*;(.*)", re.IGNORECASE | re.DOTALL)
"""The prefix of an extended WKT (EWKT, PostGIS) geometry: ``SRID=4326;POLYGON(...)``."""


def _srid_crs(srid: str, where: str) -> str:
    """The CRS an EWKT prefix ``SRID=srid`` names: EPSG's code, its coordinates in x, y order
    (PostGIS's), so 4326 is WGS 84 longitude/latitude (:data:`LONLAT`)."""
    if not (srid.isascii() and srid.isdigit()):  # not Unicode's other digits: '²', '٣'...
        raise InputError(f"{where}: SRID={srid} is not an EPSG code; write e.g. SRID=4326;")
    if int(srid) == 4326:
        return LONLAT
    try:
        check_crs(f"EPSG:{int(srid)}")
    except InputError as err:
        raise InputError(f"{where}: SRID={srid}: {err}") from None
    return f"EPSG:{int(srid)}"


def _wkt(text: str, source: str) -> Shapes:
    parts = []
    frames: list[tuple[int, str | None, str]] = []  # (line, CRS or None, as said) per polygon
    for line_no, line in enumerate(text_lines(text), start=1):
        if is_skipped(line):
            continue
        where = f"{source}: line {line_no}"
        prefix = _SRID.fullmatch(line)
        body = prefix.group(2) if prefix else line
        crs = _srid_crs(prefix.group(1), where) if prefix else None
        said = f"SRID={prefix.group(1)}" if prefix else "metres (no SRID)"
        if frames and frames[0][1] != crs:
            first, _, had = frames[0]
            raise InputError(
                f"{where} is in {said} but line {first} in {had}; the polygons of one file "
                "are in one frame"
            )
        try:
            geometry = shapely.from_wkt(body.strip())
        except shapely.errors.ShapelyError as err:
            raise LogFormatError(
                f"{where}: not WKT ({str(err).splitlines()[0]})", line=line_no
            ) from None
        if geometry is None:
            raise LogFormatError(f"{where}: not WKT", line=line_no)
        parts.append(_checked_polygon(geometry, where))
        frames.append((line_no, crs, said))
    if not parts:
        raise InputError(f"{source}: no WKT polygon in the file")
    return Shapes(
        source=source, crs=frames[0][1], parts=tuple(parts), properties=({},) * len(parts)
    )


def read_shapes(path: str | Path, *, what: str = "area") -> Shapes:
    """Read the polygons of a GeoJSON or WKT file (module docstring).

    Raises
    ------
    LogFormatError
        The file cannot be read, is not UTF-8 text, or is not JSON/WKT (with the line).
    InputError
        A geometry that is not a Polygon or MultiPolygon, an empty one, a ``crs`` member
        naming a CRS pyproj does not know or that is not geographic or projected.
    """
    path = Path(path)
    suffix = _suffix(path, GEOMETRY_SUFFIXES, what)
    text = read_user_text(path, what=f"{what} file")
    return _wkt(text, str(path)) if suffix == ".wkt" else _geojson(text, str(path))


_ALLOWED: Final = {
    "mask": "1 for a free cell or 0 for a blocked one",
    "prior": "a finite number >= 0",
}
"""What each value of a per-cell file may be, as its messages say."""


def _csv_values(
    text: str, source: str, kind: Literal["mask", "prior"]
) -> tuple[NDArray[np.float64], list[int]]:
    rows: list[list[float]] = []
    lines: list[int] = []
    for line_no, fields in csv_rows(text):
        try:
            rows.append([file_float(f) for f in fields])
        except ValueError:
            k, f = next((k, f) for k, f in enumerate(fields, start=1) if not is_file_number(f))
            problem = (
                "is empty (a comma at the end of the line, or two in a row?)"
                if not f.strip()
                else f"{shown(f.strip())!r} is not a number"
            )
            raise LogFormatError(
                f"{source}: line {line_no}, value {k} {problem}; a {kind} holds one value "
                f"per cell, separated by commas, each {_ALLOWED[kind]}",
                line=line_no,
            ) from None
        if len(rows[-1]) != len(rows[0]):
            raise LogFormatError(
                f"{source}: line {line_no}: {counted(len(rows[-1]), 'value')}, but line "
                f"{lines[0]} has {len(rows[0])}; every row of the grid needs the same number",
                line=line_no,
            )
        lines.append(line_no)
    if not rows:
        raise LogFormatError(f"{source}: no values in the file")
    return np.array(rows, dtype=np.float64), lines


def read_cell_values(
    path: str | Path, *, kind: Literal["mask", "prior"]
) -> NDArray[np.float64] | NDArray[np.bool_]:
    """Read a value per cell from CSV (row 0 on the first non-blank line, ``#`` comments) or
    ``.npy``: a ``(rows, cols)`` bool mask (values 0 or 1) or float prior (finite, >= 0).

    Raises
    ------
    LogFormatError
        Unreadable or binary text, a value that is not a number, ragged rows; the message
        names the line.
    InputError
        A value a mask or prior does not allow, with the cell (and line) where it is.
    """
    path = Path(path)
    source = str(path)
    if _suffix(path, GRID_SUFFIXES, kind) == ".npy":
        data = read_user_bytes(path, what=f"{kind} file")
        try:
            array = np.load(io.BytesIO(data), allow_pickle=False)
        except (OSError, ValueError, EOFError) as err:
            raise LogFormatError(f"cannot read {source!r} as a .npy array: {err}") from None
        if not isinstance(array, np.ndarray) or array.ndim != 2 or array.size == 0:
            shape = getattr(array, "shape", None)
            raise InputError(f"{source}: a {kind} must be a 2-D array (rows, cols), got {shape}")
        if array.dtype != bool and not (
            np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)
        ):
            raise InputError(f"{source}: a {kind} must hold numbers, got dtype {array.dtype}")
        values = array.astype(np.float64)
        lines = None
    else:
        text = read_user_text(path, what=f"{kind} file")
        values, line_list = _csv_values(text, source, kind)
        lines = line_list

    def at(r: int, c: int) -> str:
        where = f"line {lines[r]}, value {c + 1}" if lines is not None else "index"
        return f"{where} (cell ({r}, {c}))"

    if kind == "mask":
        bad = ~np.isin(values, (0.0, 1.0))
        if bad.any():
            r, c = (int(v) for v in np.argwhere(bad)[0])
            raise InputError(
                f"{source}: {at(r, c)}: {values[r, c]:g} is not allowed in a mask; use "
                f"{_ALLOWED['mask']}"
            )
        mask: NDArray[np.bool_] = values == 1.0
        return mask
    bad = ~np.isfinite(values) | (values < 0)
    if bad.any():
        r, c = (int(v) for v in np.argwhere(bad)[0])
        raise InputError(
            f"{source}: {at(r, c)}: {values[r, c]:g} is not allowed in a prior; every value "
            f"must be {_ALLOWED['prior']}"
        )
    if not np.any(values > 0):  # not the sum: finite values near 1e308 overflow it
        raise InputError(f"{source}: the prior sums to zero; give a positive value somewhere")
    return values


def _weights(shapes: Shapes) -> list[float]:
    weights = []
    for i, props in enumerate(shapes.properties, start=1):
        w = props.get("weight")
        if isinstance(w, bool) or not isinstance(w, int | float) or not math.isfinite(w) or w < 0:
            raise InputError(
                f"{shapes.source}: feature {i}: the 'weight' property must be a finite number "
                f">= 0, got {json.dumps(w)}"
            )
        weights.append(float(w))
    return weights


def read_prior(path: str | Path, field: Field) -> NDArray[np.float64]:
    """A ``(rows, cols)`` prior for ``field`` from a per-cell file (CSV/``.npy``, the grid's
    shape) or weighted GeoJSON polygons in the area's frame
    (:func:`~robosurvey.coverage.field.prior_from_polygons`).

    Raises
    ------
    InputError
        Any of :func:`read_cell_values`'s or :func:`read_shapes`' errors, a per-cell prior of
        the wrong shape, a weight that is missing, negative or not finite, polygons in
        another kind of frame than the area, a prior with no weight on a free cell.
    """
    path = Path(path)
    suffix = _suffix(path, (*GRID_SUFFIXES, ".geojson", ".json"), "prior")
    g = field.grid
    if suffix in GRID_SUFFIXES:
        values = np.asarray(read_cell_values(path, kind="prior"), dtype=np.float64)
        if values.shape != g.shape:
            raise InputError(
                f"{path}: the prior has {counted(values.shape[0], 'row')} x "
                f"{counted(values.shape[1], 'column')}, but the field's grid has {g.rows} x "
                f"{g.cols}; give one value per cell"
            )
        if not np.any((values > 0) & g.free_mask()):
            raise InputError(f"{path}: the prior is zero on every free cell")
        return values
    shapes = read_shapes(path, what="prior")
    weights = _weights(shapes)
    try:
        parts = [to_metric(p, field.frame, shapes.crs) for p in shapes.parts]
        return prior_from_polygons(field, list(zip(parts, weights, strict=True)))
    except InputError as err:
        raise InputError(f"{path}: {err}") from None


def _check_not_degrees(
    outline: BaseGeometry, crs: str | None, cell_size: float, where: str
) -> None:
    """A metric (WKT) area smaller than one cell whose coordinates all fit longitude and
    latitude was most likely given in degrees: say so, rather than only 'use a smaller cell'."""
    lon0, lat0, lon1, lat1 = outline.bounds
    small = crs is None and 0 < outline.area < min(cell_size**2, 1.0) and outline.is_valid
    if small and -180 <= lon0 <= lon1 <= 180 and -90 <= lat0 <= lat1 <= 90:
        raise InputError(
            f"{where}: the area is {outline.area:.3g} m^2, smaller than one cell: WKT is "
            f"read in metres; if ({lon0:g}, {lat0:g}) is longitude and latitude, give the area "
            "as GeoJSON or its WKT lines an SRID=4326; prefix, else use a smaller --cell"
        )


def load_field(
    *,
    cell_size: float,
    area: str | Path | None = None,
    rows: int | None = None,
    cols: int | None = None,
    obstacles: str | Path | None = None,
    prior: str | Path | None = None,
    angle: float | Literal["auto"] = 0.0,
    min_free: float = 0.5,
    check: Callable[[Grid], None] | None = None,
) -> Field:
    """Assemble a field from files: the area (a polygon file, a mask file, or, without one,
    the open ``rows x cols`` rectangle in a local metric frame), obstacles (each file in its
    own frame, read as the area's is: longitude/latitude, a GeoJSON ``crs`` member, an EWKT
    ``SRID=n;`` prefix or metres; projected into the area's metric frame, so a geo-referenced
    obstacle file needs a geo-referenced area and one in metres a local one) and a prior.

    ``check``: for a polygon (an area file, or obstacles on the open rectangle), called with
    the open grid of the raster's extent before rasterising
    (:func:`~robosurvey.coverage.field.field_from_polygon`).

    Raises
    ------
    InputError
        Any reader's or rasteriser's error, prefixed with the file it concerns.
    """
    if area is not None and (rows is not None or cols is not None):
        raise InputError("give either --area or --rows/--cols: an area file sets the grid")
    blocked = None
    obstacle_shapes = None
    if obstacles is not None:
        # each part is checked where it is read (valid, finite, polygonal), so their union is
        obstacle_shapes = read_shapes(obstacles, what="obstacles")
    if area is None and obstacle_shapes is None:
        if rows is None or cols is None:
            raise InputError("give an area file, or the rows and cols of an open rectangle")
        field = field_of_grid(Grid(rows=rows, cols=cols, cell_size=cell_size))
    elif area is not None and Path(area).suffix.lower() in GRID_SUFFIXES:
        if angle != 0.0:
            raise InputError(f"{area}: a mask is its own grid; --grid-angle is for polygons")
        mask = read_cell_values(area, kind="mask")
        if obstacle_shapes is not None:
            try:
                blocked = to_metric(obstacle_shapes.geometry, Frame.local(), obstacle_shapes.crs)
            except InputError as err:
                raise InputError(f"{obstacles}: {err}") from None
        try:
            field = field_from_mask(
                mask, cell_size=cell_size, obstacles=blocked, min_free=min_free
            )
        except InputError as err:
            raise InputError(f"{area}: {err}") from None
    else:
        if area is None:
            if rows is None or cols is None:
                raise InputError("give an area file, or the rows and cols of an open rectangle")
            r, c = rows, cols
            outline: BaseGeometry = shapely.box(0, 0, c * cell_size, r * cell_size)
            crs, where = None, f"the {r} x {c} area"
        else:
            _suffix(Path(area), (*GEOMETRY_SUFFIXES, *GRID_SUFFIXES), "area")  # a mask too
            shapes = read_shapes(area, what="area")
            outline, crs, where = shapes.geometry, shapes.crs, str(area)
            _check_not_degrees(outline, crs, cell_size, where)
        try:
            frame = frame_for(outline, crs)
            metric = to_metric(outline, frame, crs)
        except InputError as err:
            raise InputError(f"{where}: {err}") from None
        if obstacle_shapes is not None:
            try:
                blocked = to_metric(obstacle_shapes.geometry, frame, obstacle_shapes.crs)
            except InputError as err:
                raise InputError(f"{obstacles}: {err}") from None
        try:
            field = field_from_polygon(
                metric,
                cell_size=cell_size,
                obstacles=blocked,
                frame=frame,
                angle=angle,
                min_free=min_free,
                check=check,
            )
        except InputError as err:
            raise InputError(f"{where}: {err}") from None
    if prior is not None:
        field = field.with_prior(read_prior(prior, field))
    return field
