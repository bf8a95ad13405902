"""Real survey areas: polygons with holes, obstacles and prior maps, rasterised into a grid.

A :class:`Field` is a :class:`~robosurvey.coverage.grid.Grid` together with what it was made
from (the area and the obstacles as polygons in the local metric frame), where the grid lies
in that frame (:class:`Placement`) and how that frame relates to the input's
(:class:`~robosurvey.coverage.frames.Frame`). Everything here works in metres; see
``docs/fields.md`` for the rules and their reasons.

The rasterisation rule
----------------------
The *free space* is the area minus the obstacles. A cell is free when at least ``min_free``
(default one half) of its square lies in the free space. For an edge that crosses a cell as
a straight line this is the usual centre rule (a square is symmetric about its centre, so a
half-plane holds half of it or more exactly when it holds the centre); where the two differ,
at corners and thin features, the fraction follows the area, so the free cells hold about as
much area as the field, which the detection model (objects only in free cells) wants.
``min_free=1`` keeps only cells wholly inside, for a robot that must never cross the
boundary or touch an obstacle. Obstacles block motion (a blocked cell is never entered) and
hold no objects; they do not block the sensor (the footprint model has no line of sight,
which matters only for a sensor range beyond 1.5 cells, where a footprint can reach past a
blocked cell).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Final, Literal

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry.base import BaseGeometry

from robosurvey.coverage.frames import (
    LONLAT,
    MAX_FIELD_RADIUS,
    Frame,
    lonlat_from,
    scale_error_bound,
)
from robosurvey.coverage.grid import Grid, world_from_cells
from robosurvey.coverage.planners.walks import component_labels
from robosurvey.errors import InputError
from robosurvey.resources import check_memory, check_time

__all__ = [
    "FIELD_BYTES_PER_CELL",
    "Component",
    "Field",
    "Placement",
    "cell_fractions",
    "check_area",
    "check_polygonal",
    "field_from_mask",
    "field_from_polygon",
    "field_of_grid",
    "frame_for",
    "free_components",
    "prior_from_polygons",
    "to_lonlat",
    "to_metric",
]

FIELD_BYTES_PER_CELL: Final = 96.0
"""Peak memory of rasterising an area, per cell of its bounding grid [bytes]: measured 38-51
(fractions, centre tests, a prior of three polygons), doubled. Larger work is refused by the
resource guard (:mod:`robosurvey.resources`) before it starts."""

FIELD_SECONDS_PER_CELL: Final = 2e-6
"""Time of rasterising an area, per cell [s]: measured 0.7-1.2 us on the reference machine."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Placement:
    """Where the grid lies in the metric frame.

    Parameters
    ----------
    origin
        Metric ``(x, y)`` [m] of the outer corner of cell (0, 0).
    angle
        Direction of the grid's x axis (along its columns) in the metric frame [rad, CCW
        from +x]; the grid's y axis (along rows) is 90 degrees further.

    Examples
    --------
    >>> p = Placement(origin=(10.0, 5.0), angle=math.pi / 2)
    >>> p.metric_from_grid([[1.0, 0.0]]).round(12).tolist()
    [[10.0, 6.0]]
    >>> p.grid_from_metric([[10.0, 6.0]]).round(12).tolist()
    [[1.0, 0.0]]
    """

    origin: tuple[float, float] = (0.0, 0.0)
    angle: float = 0.0

    def __post_init__(self) -> None:
        x, y = (float(v) for v in self.origin)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(self.angle)):
            raise InputError(f"placement must be finite, got {self.origin!r}, {self.angle!r}")
        object.__setattr__(self, "origin", (x, y))
        object.__setattr__(self, "angle", float(self.angle))

    def rotation(self) -> NDArray[np.float64]:
        """``(2, 2)`` rotation from the grid frame's axes to the metric frame's (by ``angle``)."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        return np.array([[c, -s], [s, c]])

    def metric_from_grid(self, points: ArrayLike) -> NDArray[np.float64]:
        """``(N, 2)`` grid-frame ``(x, y)`` [m] as ``(N, 2)`` metric ``(x, y)`` [m]."""
        xy = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out: NDArray[np.float64] = xy @ self.rotation().T + np.array(self.origin)
        return out

    def grid_from_metric(self, points: ArrayLike) -> NDArray[np.float64]:
        """``(N, 2)`` metric ``(x, y)`` [m] as ``(N, 2)`` grid-frame ``(x, y)`` [m]."""
        xy = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out: NDArray[np.float64] = (xy - np.array(self.origin)) @ self.rotation()
        return out

    def geometry_to_grid(self, geometry: BaseGeometry) -> BaseGeometry:
        """A metric-frame geometry in the grid frame."""
        return shapely.transform(geometry, self.grid_from_metric)

    def geometry_to_metric(self, geometry: BaseGeometry) -> BaseGeometry:
        """A grid-frame geometry in the metric frame."""
        return shapely.transform(geometry, self.metric_from_grid)


@dataclass(frozen=True, slots=True, kw_only=True)
class Component:
    """A 4-connected set of free cells: its size and its first cell in row-major order."""

    size: int
    cell: tuple[int, int]


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class Field:
    """A survey area rasterised into a grid, with its geometry and frames.

    Attributes
    ----------
    grid
        The cells: free where at least ``min_free`` of the square lies in the free space;
        its ``prior`` is the field's prior map (``None``: uniform over the free cells).
    area
        The area's polygon(s), holes included, in the metric frame [m].
    obstacles
        The obstacles' polygons in the metric frame [m] (an empty geometry when none).
    placement
        Where the grid lies in the metric frame.
    frame
        How the metric frame relates to the input's frame.
    fractions
        ``(rows, cols)`` fraction of each cell's square in the free space (read-only), or
        ``None`` for a plain grid whose free cells are wholly free (:meth:`free_fractions`).
    min_free
        The rasterisation threshold the grid was made with.
    """

    grid: Grid
    area: BaseGeometry
    obstacles: BaseGeometry
    placement: Placement
    frame: Frame
    fractions: NDArray[np.float64] | None = None
    min_free: float = 0.5

    def free_fractions(self) -> NDArray[np.float64]:
        """``(rows, cols)`` fraction of each cell's square in the free space."""
        if self.fractions is not None:
            return self.fractions
        return self.grid.free_mask().astype(np.float64)

    @property
    def free_space(self) -> BaseGeometry:
        """The area minus the obstacles, in the metric frame."""
        if self.obstacles.is_empty:
            return self.area
        return self.area.difference(self.obstacles)

    @property
    def radius(self) -> float:
        """Largest distance [m] from the metric frame's origin to the area's boundary."""
        xy = shapely.get_coordinates(self.area)
        return float(np.hypot(xy[:, 0], xy[:, 1]).max())

    def metric_from_cells(self, cells: ArrayLike) -> NDArray[np.float64]:
        """Centres of ``(K, 2)`` ``(row, col)`` cells as ``(K, 2)`` metric ``(x, y)`` [m]."""
        return self.placement.metric_from_grid(world_from_cells(cells, self.grid))

    def world_from_cells(self, cells: ArrayLike) -> NDArray[np.float64]:
        """Centres of ``(K, 2)`` cells in the input's frame (lon/lat, the input CRS, or the
        input's metres)."""
        return self.frame.world_from_metric(self.metric_from_cells(cells))

    def cell_corners(self) -> NDArray[np.float64]:
        """``(rows + 1, cols + 1, 2)`` metric ``(x, y)`` of the grid's cell corners [m]."""
        s = self.grid.cell_size
        u, v = np.meshgrid(np.arange(self.grid.cols + 1) * s, np.arange(self.grid.rows + 1) * s)
        xy = self.placement.metric_from_grid(np.stack([u.ravel(), v.ravel()], axis=1))
        return xy.reshape(self.grid.rows + 1, self.grid.cols + 1, 2)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: the grid, the areas, the placement, the frame, the prior."""
        g = self.grid
        frame: dict[str, Any] = {"crs": self.frame.crs, "description": self.frame.describe()}
        if self.frame.is_georeferenced:
            frame |= {
                "metric_frame": self.frame.projection,
                "centre_lonlat": [self.frame.lon0, self.frame.lat0],
                "radius_m": self.radius,
                "scale_error_bound": scale_error_bound(self.radius),
            }
        return {
            "rows": g.rows,
            "cols": g.cols,
            "cell_size_m": g.cell_size,
            "free_cells": g.n_free,
            "free_cells_area_m2": g.area,
            "area_m2": float(self.area.area),
            "free_space_m2": float(self.free_space.area),
            "min_free": self.min_free,
            "grid_origin_m": list(self.placement.origin),
            "grid_angle_deg": math.degrees(self.placement.angle),
            "frame": frame,
            "prior": "uniform" if g.is_uniform else "map",
        }

    def with_prior(self, prior: NDArray[np.float64] | None) -> Field:
        """The same field with the grid's prior replaced (``(rows, cols)`` or ``None``)."""
        g = self.grid
        grid = Grid(rows=g.rows, cols=g.cols, cell_size=g.cell_size, free=g.free, prior=prior)
        return dataclasses.replace(self, grid=grid)


def check_polygonal(geometry: BaseGeometry, what: str) -> BaseGeometry:
    """``geometry`` when it is a non-empty, valid (Multi)Polygon with finite coordinates.

    Raises
    ------
    InputError
        Anything else, naming ``what`` (``"the area"``, ``"an obstacle"``) and shapely's
        reason for an invalid one.
    """
    if not isinstance(geometry, BaseGeometry):
        raise InputError(f"{what} must be a shapely geometry, got {type(geometry).__name__}")
    if geometry.is_empty:
        raise InputError(f"{what} is empty")
    if geometry.geom_type not in ("Polygon", "MultiPolygon"):
        raise InputError(f"{what} must be a Polygon or MultiPolygon, got a {geometry.geom_type}")
    if not np.isfinite(shapely.get_coordinates(geometry)).all():
        raise InputError(f"{what} has a coordinate that is not a finite number")
    if not geometry.is_valid:
        raise InputError(
            f"{what} is not a valid polygon ({shapely.is_valid_reason(geometry)}); fix it, "
            "for example with shapely.make_valid or a GIS's 'fix geometries'"
        )
    return geometry


def check_area(area: BaseGeometry, *, cell_size: float, what: str = "the area") -> BaseGeometry:
    """Validate an area polygon in metres: a non-empty, valid Polygon or MultiPolygon with
    finite coordinates, at least one cell large.

    Raises
    ------
    InputError
        Naming what is wrong with it.
    """
    check_polygonal(area, what)
    if area.area < cell_size**2:
        raise InputError(
            f"{what} is {area.area:.4g} m^2, smaller than one cell of {cell_size:g} m x "
            f"{cell_size:g} m; use a smaller --cell"
        )
    return area


def frame_for(area: BaseGeometry, crs: str | None) -> Frame:
    """The metric frame for an area given in ``crs`` (``None``: already metric): a transverse
    Mercator frame centred on the area's centroid (:mod:`robosurvey.coverage.frames`).

    Raises
    ------
    InputError
        The coordinates are not in the CRS's range (not longitude/latitude where the CRS is
        geographic), or the area is not a valid polygon.
    """
    check_polygonal(area, "the area")
    if crs is None:
        return Frame.local()
    xy = shapely.get_coordinates(area)
    lonlat = xy if crs == LONLAT else lonlat_from(xy, crs)
    bad = ~np.isfinite(lonlat).all(axis=1) | (np.abs(lonlat[:, 0]) > 180)
    bad |= np.abs(lonlat[:, 1]) > 90
    if bad.any():
        x, y = (float(v) for v in xy[np.flatnonzero(bad)[0]])
        raise InputError(
            f"coordinate ({x:g}, {y:g}) is not in the frame {crs}"
            + (
                ": longitude must be in [-180, 180] and latitude in [-90, 90] (RFC 7946 "
                "GeoJSON and SRID=4326 are WGS 84 lon/lat; for metric coordinates name their "
                "CRS (a GeoJSON 'crs' member or a WKT SRID=EPSG; prefix), or give the area as "
                "WKT in metres)"
                if crs == LONLAT
                else ""
            )
        )
    geographic = area if crs == LONLAT else to_lonlat(area, crs)
    west, _, east, _ = geographic.bounds
    if east - west > 180:  # cut at the antimeridian (RFC 7946, 3.1.9): join it
        geographic = shapely.transform(geographic, _east_longitudes)
    lon, lat = (float(v) for v in shapely.get_coordinates(geographic.centroid)[0])
    return Frame.centred_on(crs, lon=(lon + 180.0) % 360.0 - 180.0, lat=lat)


def _east_longitudes(lonlat: NDArray[np.float64]) -> NDArray[np.float64]:
    """Longitudes in [0, 360), so a field cut at the antimeridian is one piece again."""
    out = lonlat.copy()
    out[:, 0] %= 360.0
    return out


def to_lonlat(geometry: BaseGeometry, crs: str) -> BaseGeometry:
    """``geometry`` given in ``crs`` as WGS 84 longitude/latitude [degrees]."""
    return shapely.transform(geometry, lambda xy: lonlat_from(xy, crs))


def to_metric(geometry: BaseGeometry, frame: Frame, crs: str | None) -> BaseGeometry:
    """``geometry`` given in ``crs`` (``None``: a local metric frame) in ``frame``'s metric
    frame.

    Raises
    ------
    InputError
        A geo-referenced geometry for a local frame or the other way round, or coordinates
        the projection cannot take.
    """
    out = shapely.transform(geometry, lambda xy: frame.metric_from_crs(xy, crs))
    if not np.isfinite(shapely.get_coordinates(out)).all():
        raise InputError(f"coordinates outside the range of the frame {crs}")
    if crs is not None and not out.is_valid and geometry.is_valid:
        # A vertex on another ring (a hole touching the shell) moves off it by a rounding
        # error: the repair (shells united, holes cut) undoes the projection, not the field.
        out = shapely.make_valid(out, method="structure")
    return out


def _boxes(cells: NDArray[np.int64], cell_size: float) -> NDArray[np.object_]:
    x0, y0 = cells[:, 1] * cell_size, cells[:, 0] * cell_size
    boxes: NDArray[np.object_] = shapely.box(x0, y0, x0 + cell_size, y0 + cell_size)
    return boxes


def cell_fractions(
    geometry: BaseGeometry, *, rows: int, cols: int, cell_size: float
) -> NDArray[np.float64]:
    """``(rows, cols)`` fraction of each cell's square ``[c S, (c+1) S] x [r S, (r+1) S]``
    that lies in ``geometry`` (grid frame, metres).

    Exact (shapely/GEOS intersection areas) for the cells the boundary touches (candidates
    from the boundary sampled every S / 2, widened by one cell, then tested); every other
    cell is wholly inside or outside, decided by its centre.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> cell_fractions(box(0, 0, 1.5, 1), rows=1, cols=2, cell_size=1.0).tolist()
    [[1.0, 0.5]]
    """
    s = cell_size
    out = np.zeros((rows, cols), dtype=np.float64)
    if geometry.is_empty:
        return out
    shapely.prepare(geometry)
    minx, miny, maxx, maxy = geometry.bounds
    r0, r1 = max(0, math.floor(miny / s)), min(rows, math.ceil(maxy / s))
    c0, c1 = max(0, math.floor(minx / s)), min(cols, math.ceil(maxx / s))
    if r1 <= r0 or c1 <= c0:
        return out
    x, y = np.meshgrid((np.arange(c0, c1) + 0.5) * s, (np.arange(r0, r1) + 0.5) * s)
    out[r0:r1, c0:c1][shapely.contains_xy(geometry, x, y)] = 1.0
    boundary = geometry.boundary
    samples = shapely.get_coordinates(shapely.segmentize(boundary, s / 2))
    touched = np.zeros((rows + 2, cols + 2), dtype=bool)
    rc = np.floor(samples[:, ::-1] / s).astype(np.int64) + 1
    keep = (rc[:, 0] >= 0) & (rc[:, 0] < rows + 2) & (rc[:, 1] >= 0) & (rc[:, 1] < cols + 2)
    touched[rc[keep, 0], rc[keep, 1]] = True
    wide = touched.copy()
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            wide[1:-1, 1:-1] |= touched[1 + dr : rows + 1 + dr, 1 + dc : cols + 1 + dc]
    cells = np.argwhere(wide[1:-1, 1:-1])
    boxes = _boxes(cells, s)
    shapely.prepare(boundary)
    crossed = shapely.intersects(boundary, boxes)  # a cheap test first, areas where needed
    cells, boxes = cells[crossed], boxes[crossed]
    if len(cells):
        areas = shapely.area(shapely.intersection(boxes, geometry))
        out[cells[:, 0], cells[:, 1]] = np.clip(areas / s**2, 0.0, 1.0)
    shapely.destroy_prepared(geometry)
    return out


def _runs(mask: NDArray[np.bool_]) -> tuple[NDArray[np.int64], ...]:
    """Horizontal runs of True: ``(row, start, stop)`` arrays, row-major order."""
    rows, cols = mask.shape
    padded = np.zeros((rows, cols + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    d = np.diff(padded, axis=1)
    row, start = np.nonzero(d == 1)
    _, stop = np.nonzero(d == -1)
    return row.astype(np.int64), start.astype(np.int64), stop.astype(np.int64)


def free_components(mask: ArrayLike) -> tuple[Component, ...]:
    """The 4-connected components of the True cells of a ``(rows, cols)`` mask, largest first
    (ties by their first cell).

    Runs of free cells along each row are joined to the runs they overlap in the next row
    (:func:`~robosurvey.coverage.planners.walks.component_labels`), so the work grows with
    the number of runs, not of cells.

    Examples
    --------
    >>> [(c.size, c.cell) for c in free_components([[1, 1, 0], [0, 0, 0], [1, 0, 1]])]
    [(2, (0, 0)), (1, (2, 0)), (1, (2, 2))]
    """
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise InputError(f"a mask must be 2-D (rows, cols), got shape {m.shape}")
    runs, label = component_labels(m)
    sizes = np.bincount(label, weights=runs[:, 2] - runs[:, 1] + 1, minlength=len(runs))
    found = [
        Component(size=int(sizes[r]), cell=(int(runs[r, 0]), int(runs[r, 1])))
        for r in np.unique(label).tolist()
    ]
    return tuple(sorted(found, key=lambda c: (-c.size, c.cell)))


def check_connected(mask: NDArray[np.bool_], *, cell_size: float) -> None:
    """Raise :class:`InputError` unless the free cells form one 4-connected component.

    The message names every component (up to five) by its size and a cell in it.
    """
    parts = free_components(mask)
    if len(parts) <= 1:
        return
    listed = "; ".join(f"{p.size} cells including {p.cell}" for p in parts[:5])
    more = f"; and {len(parts) - 5} more" if len(parts) > 5 else ""
    raise InputError(
        f"the free cells at {cell_size:g} m are not 4-connected, so no path can cover them: "
        f"{len(parts)} components: {listed}{more}; survey each part as its own area, or join "
        "them (a smaller --cell, a lower --min-free, or an area without the gap)"
    )


def _check_min_free(min_free: float) -> float:
    if isinstance(min_free, bool) or not (0 < float(min_free) <= 1):
        raise InputError(f"min_free must be a fraction in (0, 1], got {min_free!r}")
    return float(min_free)


def _check_cells(rows: int, cols: int, cell_size: float, extent: tuple[float, float]) -> None:
    what = (
        f"rasterising the area ({extent[0]:.6g} m x {extent[1]:.6g} m) into {rows} x {cols} "
        f"cells of {cell_size:g} m"
    )
    check_memory(float(rows) * cols * FIELD_BYTES_PER_CELL, what)
    check_time(float(rows) * cols * FIELD_SECONDS_PER_CELL, what)


def _auto_angle(area: BaseGeometry) -> float:
    """Direction of the longer side of the area's minimum rotated rectangle, in (-pi/2, pi/2]."""
    ring = shapely.get_coordinates(shapely.oriented_envelope(area))
    if len(ring) < 4:
        return 0.0
    sides = np.diff(ring[:3], axis=0)
    longer = sides[int(np.argmax(np.hypot(sides[:, 0], sides[:, 1])))]
    angle = math.atan2(longer[1], longer[0])
    if angle <= -math.pi / 2:
        angle += math.pi
    elif angle > math.pi / 2:
        angle -= math.pi
    return angle


def field_from_polygon(
    area: BaseGeometry,
    *,
    cell_size: float,
    obstacles: BaseGeometry | None = None,
    frame: Frame | None = None,
    angle: float | Literal["auto"] = 0.0,
    min_free: float = 0.5,
    check: Callable[[Grid], None] | None = None,
) -> Field:
    """Rasterise an area polygon (metric frame, metres) with optional obstacles into a field.

    Parameters
    ----------
    area
        Polygon or MultiPolygon, holes allowed, in the metric frame [m].
    cell_size
        Side S of a cell [m].
    obstacles
        Polygon or MultiPolygon [m] the robot must not enter; outside the area it has no
        effect.
    frame
        The input's frame (default: the metric frame is the input's).
    angle
        Direction of the grid's columns in the metric frame [rad], or ``"auto"`` for the
        longer side of the area's minimum rotated rectangle (strips along the field).
    min_free
        A cell is free when at least this fraction of it lies in the area minus the
        obstacles (module docstring).
    check
        Called with the open grid of the raster's extent (at least as large as the field's
        grid) before rasterising: the caller's estimate of its own work
        (:mod:`robosurvey.budgets`), so that work too big is refused before the raster,
        which on a large grid takes longer than the refusal.

    The grid's cell (0, 0) has its outer corner at the smallest grid-frame x and y of the
    free cells: rows and columns with no free cell are trimmed.

    Raises
    ------
    InputError
        An invalid, empty or too small polygon, a field beyond the projection's range, a
        no free cell, or free cells not 4-connected.
    ResourceError
        The grid would need more memory than is available (:data:`FIELD_BYTES_PER_CELL`).

    Examples
    --------
    >>> from shapely.geometry import Polygon
    >>> ell = Polygon([(0, 0), (3, 0), (3, 1), (1, 1), (1, 2), (0, 2)])
    >>> field = field_from_polygon(ell, cell_size=1.0)
    >>> field.grid.free_mask().astype(int).tolist()
    [[1, 1, 1], [1, 0, 0]]
    """
    frame = Frame.local() if frame is None else frame
    grid_check = Grid(rows=1, cols=1, cell_size=cell_size)  # validates the cell size
    s = grid_check.cell_size
    min_free = _check_min_free(min_free)
    check_area(area, cell_size=s)
    if obstacles is not None and not obstacles.is_empty:
        check_polygonal(obstacles, "an obstacle")
    else:
        obstacles = shapely.Polygon()
    if frame.is_georeferenced:
        radius = float(np.hypot(*shapely.get_coordinates(area).T).max())
        if radius > MAX_FIELD_RADIUS:
            raise InputError(
                f"the area reaches {radius / 1000:.4g} km from its centre; a geo-referenced "
                f"field may reach at most {MAX_FIELD_RADIUS / 1000:g} km (are its coordinates "
                "really in the frame it claims? RFC 7946 GeoJSON is lon/lat in degrees)"
            )
    theta = _auto_angle(area) if angle == "auto" else float(angle)
    if not math.isfinite(theta):
        raise InputError(f"the grid angle must be finite, got {angle!r}")
    free_space = area if obstacles.is_empty else area.difference(obstacles)
    turned = Placement(angle=theta).geometry_to_grid(free_space)
    minx, miny, maxx, maxy = turned.bounds if not turned.is_empty else (0, 0, s, s)
    cols = max(1, math.ceil((maxx - minx) / s - 1e-9))
    rows = max(1, math.ceil((maxy - miny) / s - 1e-9))
    _check_cells(rows, cols, s, (maxx - minx, maxy - miny))
    if check is not None:  # the caller's own estimate, on the raster's extent (no larger)
        check(Grid(rows=rows, cols=cols, cell_size=s))
    shifted = shapely.transform(turned, lambda xy: xy - np.array([minx, miny]))
    fractions = cell_fractions(shifted, rows=rows, cols=cols, cell_size=s)
    free = fractions >= min_free - 1e-9
    if free_space.is_empty or free_space.area <= 1e-9 * area.area:
        raise InputError(
            "the area minus the obstacles is empty: the obstacles cover the whole area, so no "
            "free space is left to survey"
        )
    if not free.any():
        raise InputError(
            f"no cell of {s:g} m has {min_free:.0%} of it in the area"
            + (" minus the obstacles" if not obstacles.is_empty else "")
            + "; use a smaller --cell or a lower --min-free"
        )
    used_r, used_c = np.flatnonzero(free.any(axis=1)), np.flatnonzero(free.any(axis=0))
    r0, r1, c0, c1 = used_r[0], used_r[-1] + 1, used_c[0], used_c[-1] + 1
    free, fractions = free[r0:r1, c0:c1], fractions[r0:r1, c0:c1]
    check_connected(free, cell_size=s)
    origin = Placement(angle=theta).metric_from_grid([[minx + c0 * s, miny + r0 * s]])[0]
    fractions.setflags(write=False)
    return Field(
        grid=Grid(rows=int(r1 - r0), cols=int(c1 - c0), cell_size=s, free=free),
        area=area,
        obstacles=obstacles,
        placement=Placement(origin=(float(origin[0]), float(origin[1])), angle=theta),
        frame=frame,
        fractions=fractions,
        min_free=min_free,
    )


def _mask_polygon(mask: NDArray[np.bool_], cell_size: float) -> BaseGeometry:
    """The free cells of a mask as one (Multi)Polygon, merged from row runs."""
    row, start, stop = _runs(mask)
    s = cell_size
    boxes = shapely.box(start * s, row * s, stop * s, (row + 1) * s)
    return shapely.coverage_union_all(boxes)


def field_from_mask(
    mask: ArrayLike,
    *,
    cell_size: float,
    obstacles: BaseGeometry | None = None,
    min_free: float = 0.5,
) -> Field:
    """A field from a ``(rows, cols)`` free-cell mask (True or 1 where free; row 0 first).

    The grid keeps the mask's shape and its metric frame has cell (0, 0)'s outer corner at
    the origin (``docs/conventions.md``). ``obstacles`` [m, that frame] block a free cell
    when less than ``min_free`` of it stays outside them.

    Raises
    ------
    InputError
        A mask that is not 2-D of 0/1, has no free cell, or whose free cells are not
        4-connected; invalid obstacles.
    """
    array = np.asarray(mask)
    if array.ndim != 2 or array.size == 0:
        raise InputError(f"a mask must be a non-empty 2-D array (rows, cols), got {array.shape}")
    if array.dtype != bool and (
        not np.issubdtype(array.dtype, np.number) or not np.isin(array, (0, 1)).all()
    ):
        raise InputError("a mask's values must be 0 (blocked) or 1 (free)")
    free = array.astype(bool)
    grid = Grid(rows=free.shape[0], cols=free.shape[1], cell_size=cell_size, free=free)
    s = grid.cell_size
    min_free = _check_min_free(min_free)
    fractions = free.astype(np.float64)
    if obstacles is not None and not obstacles.is_empty:
        check_polygonal(obstacles, "an obstacle")
        fractions -= cell_fractions(obstacles, rows=grid.rows, cols=grid.cols, cell_size=s)
        fractions = np.where(free, np.clip(fractions, 0.0, 1.0), 0.0)
        free = fractions >= min_free - 1e-9
        if not free.any():
            raise InputError("the obstacles leave no free cell of the mask")
    else:
        obstacles = shapely.Polygon()
    check_connected(free, cell_size=s)
    fractions.setflags(write=False)
    return Field(
        grid=Grid(rows=grid.rows, cols=grid.cols, cell_size=s, free=free),
        area=_mask_polygon(grid.free_mask(), s),
        obstacles=obstacles,
        placement=Placement(),
        frame=Frame.local(),
        fractions=fractions,
        min_free=min_free,
    )


def field_of_grid(grid: Grid) -> Field:
    """A plain grid as a field: its free cells are the area, in a local metric frame with
    cell (0, 0)'s outer corner at the origin (no connectivity check). An open grid allocates
    nothing per cell."""
    s = grid.cell_size
    area = (
        shapely.box(0.0, 0.0, grid.cols * s, grid.rows * s)
        if grid.is_open
        else _mask_polygon(grid.free_mask(), s)
    )
    return Field(
        grid=grid,
        area=area,
        obstacles=shapely.Polygon(),
        placement=Placement(),
        frame=Frame.local(),
    )


def prior_from_polygons(
    field: Field, polygons: Sequence[tuple[BaseGeometry, float]]
) -> NDArray[np.float64]:
    """A ``(rows, cols)`` prior from weighted polygons (metric frame): object density
    ``sum_i w_i [x in P_i]`` per square metre, so overlapping polygons add and outside every
    polygon the density is zero. A cell's value is the mass in its part of the free space,
    ``sum_i w_i |P_i & F & cell| / S^2`` (F the area minus the obstacles). Weights so large
    that the prior's sum could overflow are divided by the largest (a prior is relative).

    Raises
    ------
    InputError
        A weight that is not a number, negative or not finite, a polygon that is not valid,
        or polygons that put no mass on any free cell; the message names the polygon (its
        place in ``polygons``, from 1) and the value.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> field = field_from_polygon(box(0, 0, 2, 1), cell_size=1.0)
    >>> prior_from_polygons(field, [(box(0, 0, 2, 1), 1.0), (box(0, 0, 0.5, 1), 2.0)]).tolist()
    [[2.0, 1.0]]
    """
    g = field.grid
    total = np.zeros(g.shape, dtype=np.float64)
    free_space = field.placement.geometry_to_grid(field.free_space)
    ws: list[float] = []
    for i, (_, weight) in enumerate(polygons, start=1):
        try:
            w = float(weight)
        except (TypeError, ValueError):
            raise InputError(
                f"prior polygon {i}: the weight must be a number, got {weight!r}"
            ) from None
        if not (math.isfinite(w) and w >= 0):
            raise InputError(
                f"prior polygon {i}: the weight must be finite and non-negative, got {weight!r}"
            )
        ws.append(w)
    # Weights are relative: scaled by the largest when the prior's sum could overflow.
    scale = max(ws) if ws and not math.isfinite(sum(ws) * g.rows * g.cols) else 1.0
    for i, ((polygon, _), w) in enumerate(zip(polygons, ws, strict=True), start=1):
        part = check_polygonal(field.placement.geometry_to_grid(polygon), f"prior polygon {i}")
        if w > 0:
            total += (w / scale) * cell_fractions(
                part.intersection(free_space), rows=g.rows, cols=g.cols, cell_size=g.cell_size
            )
    if not (total * g.free_mask()).sum() > 0:
        raise InputError(
            "the prior polygons put no weight on any free cell (the prior sums to zero); "
            "give at least one polygon with a positive weight over the area"
        )
    return total
