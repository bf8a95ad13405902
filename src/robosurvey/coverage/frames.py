"""Frames of a survey area: the frame its file was written in, and the local metric frame.

The coverage model works in metres (``docs/conventions.md``). An area given in a local
metric frame (WKT, a cell mask) is used as it is. An area given in longitude and latitude
(GeoJSON, which RFC 7946 defines as WGS 84 lon/lat), or in any coordinate reference system
pyproj knows, is projected to a *local transverse Mercator* frame centred on the field: x
east, y north, metres, origin at the field's centroid, scale factor 1 on the central
meridian. Paths are written back through the same projection, in the input's frame.

Why transverse Mercator: it is conformal (angles, and so the grid's squares and the robot's
90-degree turns, stay right angles), PROJ computes it on the ellipsoid to nanometres over
thousands of kilometres (Karney 2011, Engsager and Poder 2007), and centred on the field its
scale error is tiny and bounded: at a distance ``d`` east or west of the central meridian the
scale factor is ``k = 1 + d^2 / (2 rho nu) + O(d^4)`` (Snyder 1987, eq. 8-11), with rho and nu
the ellipsoid's radii of curvature, whose product is smallest at the equator. So every
distance inside a field of radius D (from its centroid) is too long by at most
:func:`scale_error_bound` ``(D) = D^2 / (2 rho_0 nu_0)``: 1.2e-8 for D = 1 km (12 nm per
metre), 7.7e-6 for D = 25 km, the largest field accepted (:data:`MAX_FIELD_RADIUS`). Heights
are ignored: distances are on the ellipsoid, which at a height h above it are short by
``h / R`` (3.1e-4 at 2000 m).

References
----------
Snyder, J. P. (1987). Map Projections: A Working Manual. USGS Professional Paper 1395.
Karney, C. F. F. (2011). Transverse Mercator with an accuracy of a few nanometers.
J. Geodesy 85, 475-485.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robosurvey.errors import InputError

if TYPE_CHECKING:
    from pyproj import CRS, Transformer

__all__ = [
    "LONLAT",
    "MAX_FIELD_RADIUS",
    "Frame",
    "check_crs",
    "lonlat_from",
    "scale_error_bound",
]

LONLAT: Final = "OGC:CRS84"
"""WGS 84 longitude/latitude in that axis order: the frame of RFC 7946 GeoJSON."""

MAX_FIELD_RADIUS: Final = 25_000.0
"""Largest distance [m] from a geo-referenced field's centroid to its boundary that is
accepted (scale error at most 7.7e-6; anything larger is almost surely a frame mistake)."""

_RHO_0: Final = 6_335_439.327  # WGS 84 meridional radius of curvature at the equator [m]
_NU_0: Final = 6_378_137.0  # WGS 84 prime-vertical radius of curvature at the equator [m]


def scale_error_bound(radius: float) -> float:
    """Largest relative error of a distance measured in the local frame of a field of
    ``radius`` metres (from its centroid): ``radius^2 / (2 rho_0 nu_0)``.

    Examples
    --------
    >>> f"{scale_error_bound(1000.0):.2e}", f"{scale_error_bound(25_000.0):.2e}"
    ('1.24e-08', '7.73e-06')
    """
    return radius**2 / (2 * _RHO_0 * _NU_0)


def check_crs(text: str) -> CRS:
    """The pyproj CRS named by ``text`` (``"EPSG:32633"``, ``"urn:ogc:def:crs:OGC:1.3:CRS84"``,
    a PROJ string or WKT), if it is a 2D geographic or projected one.

    Raises
    ------
    InputError
        pyproj does not know it, or it is not a horizontal geographic or projected CRS.
    """
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        crs = CRS.from_user_input(text)
    except CRSError:
        raise InputError(
            f"unknown coordinate reference system {text!r}; give WGS 84 longitude/latitude "
            "(RFC 7946 GeoJSON, no crs member) or a geographic or projected CRS pyproj knows, "
            "such as EPSG:4326 or EPSG:32633"
        ) from None
    if crs.is_compound or not (crs.is_geographic or crs.is_projected) or crs.is_geocentric:
        raise InputError(
            f"coordinate reference system {text!r} ({crs.name}) is not a horizontal "
            "geographic or projected one; give longitude/latitude or a projected CRS"
        )
    return crs


@functools.lru_cache(maxsize=32)
def _transformer(source: str, target: str) -> Transformer:
    from pyproj import Transformer

    return Transformer.from_crs(check_crs(source), check_crs(target), always_xy=True)


def _xy(points: ArrayLike) -> NDArray[np.float64]:
    xy = np.asarray(points, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise InputError(f"points must be an (N, 2) array of (x, y), got shape {xy.shape}")
    return xy


@dataclass(frozen=True, slots=True, kw_only=True)
class Frame:
    """How the area's local metric frame relates to the frame its file was written in.

    Parameters
    ----------
    crs
        The input's coordinate reference system as pyproj reads it (:data:`LONLAT` for RFC
        7946 GeoJSON), or ``None`` when the input was already in a local metric frame, which
        is then the metric frame itself (x, y in metres).
    lon0, lat0
        Centre of the local transverse Mercator projection [degrees] (the field's centroid);
        ignored when ``crs`` is ``None``.

    Examples
    --------
    >>> frame = Frame.centred_on(LONLAT, lon=-8.61, lat=41.15)
    >>> xy = frame.metric_from_world([[-8.61, 41.15], [-8.60, 41.15]])
    >>> xy.round(3).tolist()
    [[0.0, 0.0], [839.442, 0.048]]
    >>> frame.world_from_metric(xy).round(9).tolist()
    [[-8.61, 41.15], [-8.6, 41.15]]
    """

    crs: str | None = None
    lon0: float = 0.0
    lat0: float = 0.0

    def __post_init__(self) -> None:
        if self.crs is not None:
            check_crs(self.crs)
            if not (-180 <= self.lon0 <= 180 and -90 < self.lat0 < 90):
                raise InputError(
                    f"the projection centre must be a longitude in [-180, 180] and a "
                    f"latitude in (-90, 90), got ({self.lon0!r}, {self.lat0!r})"
                )

    @classmethod
    def local(cls) -> Frame:
        """The input is already metric: world coordinates are metric coordinates."""
        return cls()

    @classmethod
    def centred_on(cls, crs: str, *, lon: float, lat: float) -> Frame:
        """A transverse Mercator frame centred at ``lon``, ``lat`` [degrees, WGS 84] for
        input in ``crs``."""
        return cls(crs=crs, lon0=float(lon), lat0=float(lat))

    @property
    def is_georeferenced(self) -> bool:
        """True when the input frame is a geographic or projected CRS, not a local one."""
        return self.crs is not None

    @property
    def projection(self) -> str:
        """The PROJ definition of the local metric frame (``""`` for a local input)."""
        if self.crs is None:
            return ""
        return (
            f"+proj=tmerc +lat_0={self.lat0!r} +lon_0={self.lon0!r} +k_0=1 +x_0=0 +y_0=0 "
            "+datum=WGS84 +units=m +no_defs +type=crs"
        )

    @property
    def world_axes(self) -> tuple[str, str]:
        """Names of the input frame's two axes, for column headers."""
        if self.crs is None:
            return ("x_m", "y_m")
        if check_crs(self.crs).is_geographic:
            return ("lon", "lat")
        return ("easting", "northing")

    def describe(self) -> str:
        """One line saying what the metric frame is."""
        if self.crs is None:
            return "local metric frame of the input (x, y in metres)"
        return (
            f"transverse Mercator centred at lon {self.lon0:.7f}, lat {self.lat0:.7f} "
            f"(WGS 84; x east, y north, metres) from {self.crs}"
        )

    def metric_from_world(self, points: ArrayLike) -> NDArray[np.float64]:
        """``(N, 2)`` input-frame coordinates as ``(N, 2)`` metric ``(x, y)`` [m]."""
        return self.metric_from_crs(points, self.crs)

    def metric_from_crs(self, points: ArrayLike, crs: str | None) -> NDArray[np.float64]:
        """``(N, 2)`` coordinates in ``crs`` (``None``: a local metric frame, which must then
        be this frame's) as ``(N, 2)`` metric ``(x, y)`` [m] (non-finite where the
        projection cannot take them).

        Raises
        ------
        InputError
            Geo-referenced points for a local frame, or local points for a geo-referenced one.
        """
        xy = _xy(points)
        if (crs is None) != (self.crs is None):
            raise InputError(
                "cannot mix a geo-referenced file with one in a local metric frame; give "
                "every file of an area in the same kind of frame"
            )
        if crs is None:
            return xy.copy()
        x, y = _transformer(crs, self.projection).transform(xy[:, 0], xy[:, 1], errcheck=False)
        return np.stack([np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)], 1)

    def world_from_metric(self, points: ArrayLike) -> NDArray[np.float64]:
        """``(N, 2)`` metric ``(x, y)`` [m] as ``(N, 2)`` coordinates of the input frame."""
        xy = _xy(points)
        if self.crs is None:
            return xy.copy()
        x, y = _transformer(self.projection, self.crs).transform(
            xy[:, 0], xy[:, 1], errcheck=False
        )
        return np.stack([np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)], 1)

    def lonlat_from_world(
        self, points: ArrayLike, *, crs: str | None = None
    ) -> NDArray[np.float64]:
        """``(N, 2)`` input-frame coordinates (``crs``, default the frame's own) as WGS 84
        ``(lon, lat)`` [degrees]."""
        source = self.crs if crs is None else crs
        if source is None:
            raise InputError("a local metric frame has no longitude and latitude")
        return lonlat_from(points, source)


def lonlat_from(points: ArrayLike, crs: str) -> NDArray[np.float64]:
    """``(N, 2)`` coordinates in ``crs`` as WGS 84 ``(lon, lat)`` [degrees] (non-finite where
    the CRS cannot take them)."""
    xy = _xy(points)
    if crs == LONLAT:
        return xy.copy()
    x, y = _transformer(crs, LONLAT).transform(xy[:, 0], xy[:, 1], errcheck=False)
    return np.stack([np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)], 1)
