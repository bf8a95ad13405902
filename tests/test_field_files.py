"""Field files in and out: GeoJSON (lon/lat, or a named CRS), WKT, masks, priors; the CLI's
--area/--obstacles/--prior; bad input refused on one line with nothing written."""

import json
import math

import numpy as np
import pytest
from pyproj import Geod, Transformer

from robosurvey.coverage.frames import LONLAT
from robosurvey.data import FIELDS_DIR
from robosurvey.errors import InputError
from robosurvey.io.fields import load_field, read_cell_values, read_shapes

GEOD = Geod(ellps="WGS84")
CENTRE = (-8.62, 41.25)
LOCAL_TM = (
    f"+proj=tmerc +lat_0={CENTRE[1]} +lon_0={CENTRE[0]} +k_0=1 +datum=WGS84 +units=m +type=crs"
)


def lonlat_ring(points):
    """Metric points around CENTRE as a closed lon/lat ring."""
    to_ll = Transformer.from_crs(LOCAL_TM, LONLAT, always_xy=True)
    xy = np.asarray(points, dtype=float)
    lon, lat = to_ll.transform(xy[:, 0], xy[:, 1])
    ring = np.stack([lon, lat], 1).tolist()
    return [*ring, ring[0]]


def geojson_file(path, rings, **doc_members):
    """A FeatureCollection of polygons (metric rings around CENTRE, written in lon/lat);
    ``rings`` items are ``(points, properties)``."""
    features = [
        {
            "type": "Feature",
            "properties": props,
            "geometry": {"type": "Polygon", "coordinates": [lonlat_ring(points)]},
        }
        for points, props in rings
    ]
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features, **doc_members}))
    return path


def rect(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


# --- readers ---------------------------------------------------------------------------------


def test_geojson_forms_all_read_as_the_same_polygon(tmp_path):
    ring = lonlat_ring(rect(0, 0, 30, 20))
    polygon = {"type": "Polygon", "coordinates": [ring]}
    forms = {
        "polygon": polygon,
        "multipolygon": {"type": "MultiPolygon", "coordinates": [[ring]]},
        "feature": {"type": "Feature", "geometry": polygon, "properties": {}},
        "collection": {
            "type": "FeatureCollection",
            "features": [{"type": "Feature", "geometry": polygon, "properties": {}}],
        },
    }
    areas = []
    for name, doc in forms.items():
        (tmp_path / f"{name}.geojson").write_text(json.dumps(doc))
        shapes = read_shapes(tmp_path / f"{name}.geojson")
        assert shapes.crs == LONLAT
        areas.append(shapes.geometry)
    assert all(a.equals(areas[0]) for a in areas)


def test_geojson_holes_heights_and_touching_parcels(tmp_path):
    outer, hole = lonlat_ring(rect(0, 0, 30, 20)), lonlat_ring(rect(10, 5, 20, 15))[::-1]
    with_height = [[*p, 123.0] for p in outer]
    (tmp_path / "h.geojson").write_text(
        json.dumps({"type": "Polygon", "coordinates": [with_height, hole]})
    )
    field = load_field(cell_size=5.0, area=tmp_path / "h.geojson")
    assert field.area.area == pytest.approx(600 - 100, rel=1e-6)
    assert field.grid.shape == (4, 6) and field.grid.n_free == 24 - 4
    # two parcels that share an edge are one area
    geojson_file(tmp_path / "two.geojson", [(rect(0, 0, 10, 10), {}), (rect(10, 0, 20, 10), {})])
    assert load_field(cell_size=5.0, area=tmp_path / "two.geojson").grid.shape == (2, 4)


def test_wkt_lines_are_parts_in_a_local_frame(tmp_path):
    (tmp_path / "o.wkt").write_text(
        "# two obstacles\nPOLYGON ((1 1, 2 1, 2 2, 1 2, 1 1))\n\n"
        "MULTIPOLYGON (((5 5, 6 5, 6 6, 5 5)))\n"
    )
    shapes = read_shapes(tmp_path / "o.wkt")
    assert shapes.crs is None and len(shapes.parts) == 2
    assert shapes.geometry.area == pytest.approx(1.5)


def ewkt_polygon(ring, srid):
    """An EWKT line: ``SRID=srid;POLYGON ((x y, ...))``."""
    return f"SRID={srid};POLYGON (({', '.join(f'{x!r} {y!r}' for x, y in ring)}))"


@pytest.mark.parametrize("srid", [4326, 32629])
def test_ewkt_with_an_srid_reads_as_geojson_in_that_crs(tmp_path, srid):
    # the SRID names the file's frame as a GeoJSON's crs member does (4326: lon/lat, x first)
    ring = lonlat_ring(rect(-15, -10, 15, 10))
    doc: dict = {"type": "Polygon", "coordinates": [ring]}
    if srid != 4326:
        to_crs = Transformer.from_crs(LONLAT, f"EPSG:{srid}", always_xy=True)
        ring = np.stack(to_crs.transform(*np.array(ring).T), 1).tolist()
        doc = {**doc, "coordinates": [ring]}
        doc["crs"] = {"type": "name", "properties": {"name": f"EPSG:{srid}"}}
    (tmp_path / "a.geojson").write_text(json.dumps(doc))
    (tmp_path / "a.wkt").write_text(f"# the same area\n{ewkt_polygon(ring, srid)}\n")
    (tmp_path / "o.wkt").write_text(ewkt_polygon(ring[:3] + ring[:1], srid).lower() + "\n")
    shapes = read_shapes(tmp_path / "a.wkt")
    assert shapes.crs == (LONLAT if srid == 4326 else f"EPSG:{srid}")
    fields = [
        load_field(cell_size=2.0, area=tmp_path / a, obstacles=tmp_path / "o.wkt")
        for a in ("a.geojson", "a.wkt")
    ]
    assert fields[0].grid.same_as(fields[1].grid) and 0 < fields[1].grid.n_free < 150
    assert fields[1].frame.is_georeferenced
    assert fields[1].frame.projection == fields[0].frame.projection


def test_a_lonlat_field_rasterises_like_its_metric_polygon(tmp_path):
    area = geojson_file(tmp_path / "a.geojson", [(rect(-15, -10, 15, 10), {})])
    field = load_field(cell_size=1.0, area=area)
    # 30 m x 20 m through two projections differs from the rectangle by micrometres
    assert field.grid.shape == (20, 30) and field.grid.is_open
    assert field.area.area == pytest.approx(600.0, rel=1e-8)
    assert field.frame.is_georeferenced and field.frame.world_axes == ("lon", "lat")


def test_the_shipped_l_field_with_its_pond_and_prior(shipped_l_field):
    field = shipped_l_field("auto")
    g = field.grid
    # 80 m x 60 m L, a 40 m x 30 m notch, turned 20 degrees; at 5 m: 16 x 12 cells, the
    # notch 8 x 6 of them, the pond (16 x 10 m ellipse) blocks 4
    assert g.shape == (12, 16) and g.n_free == 16 * 12 - 8 * 6 - 4
    assert math.degrees(field.placement.angle) == pytest.approx(20, abs=1e-3)
    assert field.area.area == pytest.approx(3600, rel=1e-4)
    # the prior: 4 within 10 m of the south edge, 2 to 20 m, 1 elsewhere (cells wholly inside);
    # the file's band edges are drawn in another transverse Mercator and rounded to 1e-8 deg,
    # so they sit up to 1 mm off the grid's lines: 1e-3 of a 5 m cell's mass
    np.testing.assert_allclose(g.prior[0:2, :], 4.0, atol=1e-3)
    np.testing.assert_allclose(g.prior[2:4, :], 2.0, atol=1e-3)
    np.testing.assert_allclose(g.prior[4:6, 10:], 1.0, atol=1e-3)
    weights = g.cell_weights()
    assert weights.sum() == pytest.approx(1.0)
    assert weights[0, 0] / weights[5, 12] == pytest.approx(4.0, rel=1e-3)


def test_a_mask_and_a_per_cell_prior_from_csv_and_npy(tmp_path):
    (tmp_path / "m.csv").write_text("1,1,1\n1,0,1\n# comment\n1,1,1\n")
    mask = read_cell_values(tmp_path / "m.csv", kind="mask")
    np.testing.assert_array_equal(mask, [[1, 1, 1], [1, 0, 1], [1, 1, 1]])
    np.save(tmp_path / "m.npy", mask)
    prior = np.arange(9, dtype=float).reshape(3, 3)
    np.save(tmp_path / "p.npy", prior)
    field = load_field(cell_size=0.5, area=tmp_path / "m.npy", prior=tmp_path / "p.npy")
    assert field.grid.n_free == 8 and field.grid.shape == (3, 3)
    weights = field.grid.cell_weights()
    expected = prior * mask / (prior * mask).sum()  # the blocked cell's value is dropped
    np.testing.assert_allclose(weights, expected, atol=1e-15)


# --- the command line ------------------------------------------------------------------------


def test_plan_writes_a_lonlat_field_path_in_lonlat_that_reads_back(cli, tmp_path):
    area = geojson_file(tmp_path / "a.geojson", [(rect(-15, -10, 15, 10), {})])
    out = tmp_path / "p.geojson"
    status, _, err = cli(
        "plan", "--area", str(area), "--cell", "5m", "--planner", "lawnmower", "--out", str(out)
    )
    assert status == 0, err
    doc = json.loads(out.read_text())
    assert "crs" not in doc  # RFC 7946: WGS 84 lon/lat
    line, *points = doc["features"]
    lonlat = np.array(line["geometry"]["coordinates"])
    assert len(lonlat) == 24 and len(points) == 24
    # back to the local metric frame: the cell centres of a 4 x 6 grid from (-15, -10)
    field = load_field(cell_size=5.0, area=area)
    xy = field.frame.metric_from_world(lonlat)
    cells = np.array([[p["properties"]["row"], p["properties"]["col"]] for p in points])
    np.testing.assert_allclose(xy[0], [-12.5, -7.5], atol=1e-3)
    np.testing.assert_allclose(
        field.frame.metric_from_world([p["geometry"]["coordinates"] for p in points]),
        field.metric_from_cells(cells),
        atol=1e-6,
    )
    # and against a geodesic: neighbouring centres are 5 m apart on the ellipsoid
    _, _, d = GEOD.inv(*lonlat[:-1].T, *lonlat[1:].T)
    np.testing.assert_allclose(d, 5.0, atol=1e-6)
    csv = tmp_path / "p.csv"
    assert cli("plan", "--area", str(area), "--cell", "5m", "--out", str(csv))[0] == 0
    header, first = csv.read_text().splitlines()[:2]
    assert header == "step,row,col,x_m,y_m,lon,lat"
    lon, lat = (float(v) for v in first.split(",")[5:])
    _, _, gap = GEOD.inv(lon, lat, *lonlat[0])
    assert gap < 1e-3


def test_a_field_in_a_named_crs_is_written_back_in_it(cli, tmp_path):
    to_utm = Transformer.from_crs(LONLAT, "EPSG:32629", always_xy=True)
    ring = np.array(lonlat_ring(rect(-10, -10, 10, 10)))
    utm = np.stack(to_utm.transform(*ring.T), 1).tolist()
    crs = {"type": "name", "properties": {"name": "EPSG:32629"}}
    (tmp_path / "u.geojson").write_text(
        json.dumps({"type": "Polygon", "coordinates": [utm], "crs": crs})
    )
    out = tmp_path / "p.geojson"
    status, _, err = cli(
        "plan", "--area", str(tmp_path / "u.geojson"), "--cell", "5m", "--out", str(out)
    )
    assert status == 0, err
    doc = json.loads(out.read_text())
    assert doc["crs"] == crs
    first = doc["features"][0]["geometry"]["coordinates"][0]
    lon, lat = Transformer.from_crs("EPSG:32629", LONLAT, always_xy=True).transform(*first)
    expected = Transformer.from_crs(LOCAL_TM, LONLAT, always_xy=True).transform(-7.5, -7.5)
    assert GEOD.inv(lon, lat, *expected)[2] < 1e-3


def test_metric_input_stays_metric(cli, tmp_path):
    (tmp_path / "a.wkt").write_text("POLYGON ((100 200, 103 200, 103 202, 100 202, 100 200))\n")
    out = tmp_path / "p.geojson"
    assert (
        cli("plan", "--area", str(tmp_path / "a.wkt"), "--cell", "1m", "--out", str(out))[0] == 0
    )
    doc = json.loads(out.read_text())
    assert doc["properties"]["frame"].startswith("local metric frame of the input")
    assert doc["features"][0]["geometry"]["coordinates"][0] == [100.5, 200.5]


def test_field_command_describes_and_draws_the_shipped_field(cli, tmp_path, assert_figure):
    status, out, err = cli(
        "field",
        "--area",
        str(FIELDS_DIR / "l-field.geojson"),
        "--obstacles",
        str(FIELDS_DIR / "l-field-pond.geojson"),
        "--prior",
        str(FIELDS_DIR / "l-field-prior.geojson"),
        "--cell",
        "5m",
        "--grid-angle",
        "auto",
        "--plot",
        str(tmp_path / "f.png"),
        "--cells",
        str(tmp_path / "cells.csv"),
        "--json",
        str(tmp_path / "f.json"),
    )
    assert status == 0, err
    assert "12 x 16 cells of 5 m, 140 free" in out
    assert_figure(tmp_path / "f.png")
    doc = json.loads((tmp_path / "f.json").read_text())
    assert doc["free_cells"] == 140 and doc["prior"] == "map"
    assert doc["frame"]["scale_error_bound"] < 1e-10
    lines = (tmp_path / "cells.csv").read_text().splitlines()
    assert lines[0] == "row,col,free,fraction,prior,x_m,y_m,lon,lat" and len(lines) == 1 + 192
    prior = np.array([float(line.split(",")[4]) for line in lines[1:]])
    assert prior.sum() == pytest.approx(1.0)


def test_survey_judges_a_path_on_a_field_with_a_pond(cli, tmp_path, assert_figure):
    from robosurvey.coverage.grid import Target
    from robosurvey.coverage.survey import evaluate_path

    (tmp_path / "a.wkt").write_text("POLYGON ((0 0, 3 0, 3 2, 0 2, 0 0))\n")
    (tmp_path / "o.wkt").write_text("POLYGON ((1 1, 2 1, 2 2, 1 2, 1 1))\n")
    (tmp_path / "p.csv").write_text("row,col\n1,0\n0,0\n0,1\n0,2\n1,2\n")
    status, out, err = cli(
        "survey",
        "--area",
        str(tmp_path / "a.wkt"),
        "--obstacles",
        str(tmp_path / "o.wkt"),
        "--cell",
        "1m",
        "--path",
        str(tmp_path / "p.csv"),
        "--trials",
        "0",
        "--json",
        str(tmp_path / "s.json"),
        "--plot",
        str(tmp_path / "s.png"),
    )
    assert status == 0, err
    assert "2 x 3 cells of 1 m, 5 free" in out
    doc = json.loads((tmp_path / "s.json").read_text())
    field = load_field(cell_size=1.0, area=tmp_path / "a.wkt", obstacles=tmp_path / "o.wkt")
    reference = evaluate_path(
        np.array([(1, 0), (0, 0), (0, 1), (0, 2), (1, 2)]),
        field.grid,
        Target.in_cells(0.5, 0.25, cell_size=1.0),
    )
    assert doc["planners"][0]["expected_detection_steps"] == pytest.approx(
        reference.expected_steps, rel=1e-12
    )
    assert doc["field"]["free_cells"] == 5
    assert_figure(tmp_path / "s.png")


def test_plan_draws_the_field_shaded_by_its_prior(cli, tmp_path, assert_figure):
    area = geojson_file(tmp_path / "a.geojson", [(rect(-15, -10, 15, 10), {})])
    prior = geojson_file(
        tmp_path / "w.geojson",
        [(rect(-15, -10, 15, 10), {"weight": 1}), (rect(-15, -10, 0, 10), {"weight": 2})],
    )
    status, _, err = cli(
        "plan",
        "--area",
        str(area),
        "--prior",
        str(prior),
        "--cell",
        "5m",
        "--planner",
        "floodfill",
        "--out",
        str(tmp_path / "p.csv"),
        "--plot",
        str(tmp_path / "p.png"),
    )
    assert status == 0, err
    assert_figure(tmp_path / "p.png")


# --- bad input: one line on stderr, exit 2, nothing written ----------------------------------

UTM_SQUARE = [[500000, 4600000], [500100, 4600000], [500100, 4600100], [500000, 4600000]]
METRE_SQUARE = [[0, 0], [50, 0], [50, 30], [0, 30], [0, 0]]
BOWTIE = [[-8.62, 41.25], [-8.619, 41.251], [-8.619, 41.25], [-8.62, 41.251], [-8.62, 41.25]]
TINY = lonlat_ring(rect(0, 0, 0.5, 0.5))
FIELD = lonlat_ring(rect(-15, -10, 15, 10))


def polygon(ring, **members):
    return json.dumps({"type": "Polygon", "coordinates": [ring], **members})


def weighted(weight):
    return json.dumps(
        {
            "type": "Feature",
            "properties": {} if weight is None else {"weight": weight},
            "geometry": {"type": "Polygon", "coordinates": [FIELD]},
        }
    )


AREA = polygon(FIELD)
BAD = [
    # (case, files {name: text or bytes}, options, the message's words)
    ("invalid polygon", {"a.geojson": polygon(BOWTIE)}, [], "not a valid polygon"),
    ("empty polygon", {"a.geojson": '{"type": "Polygon", "coordinates": []}'}, [], "is empty"),
    ("smaller than one cell", {"a.geojson": polygon(TINY)}, [], "smaller than one cell"),
    ("point", {"a.geojson": '{"type": "Point", "coordinates": [0, 0]}'}, [], "cannot be an area"),
    (
        "unknown crs",
        {"a.geojson": polygon(FIELD, crs={"type": "name", "properties": {"name": "EPSG:999999"}})},
        [],
        "unknown coordinate reference system 'EPSG:999999'",
    ),
    (
        "crs link",
        {"a.geojson": polygon(FIELD, crs={"type": "link", "properties": {}})},
        [],
        "'crs' member",
    ),
    (
        "geocentric crs",
        {"a.geojson": polygon(FIELD, crs={"type": "name", "properties": {"name": "EPSG:4978"}})},
        [],
        "not a horizontal",
    ),
    (
        "projected numbers as lon/lat",
        {"a.geojson": polygon(UTM_SQUARE)},
        [],
        "longitude must be in [-180, 180]",
    ),
    ("metres as lon/lat", {"a.geojson": polygon(METRE_SQUARE)}, [], "km from its centre"),
    (
        "not JSON",
        {"a.geojson": '{"type": "Polygon",\n "coordinates": [}'},
        [],
        "line 2 column 18: not JSON",
    ),
    ("binary area", {"a.geojson": bytes(range(256))}, [], "is it a binary file?"),
    ("latin-1 area", {"a.wkt": b"POLYGON \xff"}, [], "byte 0xff is not UTF-8"),
    ("unknown suffix", {"a.shp": "x"}, [], "unknown file type '.shp'"),
    ("missing area", {}, [], "cannot read"),
    ("bad wkt", {"a.wkt": "POLYGON ((0 0, 1 1"}, [], "line 1: not WKT"),
    (
        "disconnected",
        {"a.wkt": "MULTIPOLYGON (((0 0, 2 0, 2 2, 0 2, 0 0)), ((3 0, 5 0, 5 2, 3 2, 3 0)))"},
        ["--cell", "1m"],
        "2 components: 4 cells including (0, 0); 4 cells including (0, 3)",
    ),
    (
        "mixed frames",
        {"a.geojson": AREA, "o.wkt": "POLYGON ((0 0, 1 0, 1 1, 0 0))"},
        ["--obstacles", "o.wkt"],
        "cannot mix a geo-referenced file",
    ),
    ("area and rows", {"a.geojson": AREA}, ["--rows", "4"], "either --area or --rows"),
    (
        "mask value",
        {"a.csv": "1,1\n1,2\n"},
        [],
        "line 2, value 2 (cell (1, 1)): 2 is not allowed in a mask",
    ),
    ("ragged mask", {"a.csv": "1,1\n1\n"}, [], "line 2: 1 value, but line 1 has 2"),
    (
        "mask with a trailing comma",
        {"a.csv": "1,1\n1,1,\n"},
        [],
        "line 2, value 3 is empty (a comma at the end of the line, or two in a row?); a mask "
        "holds one value per cell, separated by commas, each 1 for a free cell or 0 for a "
        "blocked one",
    ),
    (
        "mask word",
        {"a.csv": "# mine\n1, free\n"},
        [],
        "line 2, value 2 'free' is not a number; a mask holds",
    ),
    (  # float() reads '1_0' as 10, which the mask rule would then name
        "mask with an underscore",
        {"a.csv": "1,1\n1,1_0\n"},
        [],
        "line 2, value 2 '1_0' is not a number; a mask holds",
    ),
    ("binary mask", {"a.csv": b"\x00\x01\x02"}, [], "holds a NUL byte"),
    ("pickle npy", {"a.npy": b"\x93NUMPY garbage"}, [], "as a .npy array"),
    ("empty mask", {"a.csv": "0,0\n0,0\n"}, [], "no free cell"),
    ("mask and angle", {"a.csv": "1,1\n"}, ["--grid-angle", "30"], "a mask is its own grid"),
    (
        "no coordinates",
        {"a.geojson": '{"type": "Polygon"}'},
        [],
        "the geometry has no 'coordinates' member",
    ),
    (
        "prior zero",
        {"a.csv": "1,1\n1,1\n", "p.csv": "0,0\n0,0\n"},
        ["--prior", "p.csv"],
        "the prior sums to zero",
    ),
    (
        "prior negative",
        {"a.csv": "1,1\n1,1\n", "p.csv": "1,1\n1,-1\n"},
        ["--prior", "p.csv"],
        "line 2, value 2 (cell (1, 1)): -1 is not allowed in a prior",
    ),
    (
        "prior nan",
        {"a.csv": "1,1\n1,1\n", "p.csv": "1,nan\n1,1\n"},
        ["--prior", "p.csv"],
        "nan is not allowed in a prior",
    ),
    (
        "prior inf",
        {"a.csv": "1,1\n1,1\n", "p.csv": "1,1\ninf,1\n"},
        ["--prior", "p.csv"],
        "inf is not allowed in a prior",
    ),
    (
        "prior size",
        {"a.csv": "1,1\n1,1\n", "p.csv": "1,1,1\n"},
        ["--prior", "p.csv"],
        "the prior has 1 row x 3 columns, but the field's grid has 2 x 2",
    ),
    (
        "prior on blocked cells only",
        {"a.csv": "1,0\n", "p.csv": "0,1\n"},
        ["--prior", "p.csv"],
        "zero on every free cell",
    ),
    (
        "prior weight missing",
        {"a.geojson": AREA, "w.geojson": weighted(None)},
        ["--prior", "w.geojson"],
        "the 'weight' property must be a finite number >= 0, got null",
    ),
    (
        "prior weight negative",
        {"a.geojson": AREA, "w.geojson": weighted(-2)},
        ["--prior", "w.geojson"],
        "got -2",
    ),
    (
        "prior weight text",
        {"a.geojson": AREA, "w.geojson": weighted("high")},
        ["--prior", "w.geojson"],
        'got "high"',
    ),
    (
        "prior outside",
        {
            "a.geojson": AREA,
            "w.geojson": json.dumps(
                {
                    "type": "Feature",
                    "properties": {"weight": 1},
                    "geometry": {
                        "type": "Polygon",
                        "coordinates": [lonlat_ring(rect(50, 50, 60, 60))],
                    },
                }
            ),
        },
        ["--prior", "w.geojson"],
        "no weight on any free cell",
    ),
    (
        "ewkt frames mixed",
        {"a.wkt": "SRID=4326;POLYGON ((0 0, 1 0, 1 1, 0 0))\nPOLYGON ((0 0, 9 0, 9 9, 0 0))\n"},
        [],
        "line 2 is in metres (no SRID) but line 1 in SRID=4326; the polygons of one file",
    ),
    (
        "ewkt srid unknown",
        {"a.wkt": "SRID=99999;POLYGON ((0 0, 1 0, 1 1, 0 0))\n"},
        [],
        "line 1: SRID=99999: unknown coordinate reference system 'EPSG:99999'",
    ),
    (
        "ewkt srid not a code",
        {"a.wkt": "SRID=wgs84;POLYGON ((0 0, 1 0, 1 1, 0 0))\n"},
        [],
        "SRID=wgs84 is not an EPSG code",
    ),
    (
        # str.isdigit takes these, int() reads the first as 32629 and fails on the second
        "ewkt srid in other digits",
        {"a.wkt": "SRID=\N{ARABIC-INDIC DIGIT THREE}2629;POLYGON ((0 0, 1 0, 1 1, 0 0))\n"},
        [],
        "is not an EPSG code",
    ),
    (
        "ewkt srid superscript",
        {"a.wkt": "SRID=4326\N{SUPERSCRIPT TWO};POLYGON ((0 0, 1 0, 1 1, 0 0))\n"},
        [],
        "is not an EPSG code",
    ),
    (
        # the advice for lon/lat out of range names WKT's way to say the frame, too
        "ewkt lonlat out of range",
        {
            "a.wkt": "SRID=4326;POLYGON ((500000 5500000, 500090 5500000, 500090 5500090, "
            "500000 5500000))\n"
        },
        [],
        "(a GeoJSON 'crs' member or a WKT SRID=EPSG; prefix)",
    ),
    (
        "ewkt obstacles on a metric area",
        {
            "a.wkt": "POLYGON ((0 0, 90 0, 90 90, 0 90, 0 0))\n",
            "o.wkt": "SRID=4326;POLYGON ((0 0, 1 0, 1 1, 0 0))\n",
        },
        ["--obstacles", "o.wkt"],
        "cannot mix a geo-referenced file with one in a local metric frame",
    ),
    (
        # each polygon checked before the file's are united (GEOS raised on the union)
        "invalid second line",
        {
            "a.wkt": "POLYGON ((0 0, 90 0, 90 90, 0 90, 0 0))\n"
            "POLYGON ((0 0, 9 9, 9 0, 0 9, 0 0))\n"
        },
        [],
        "a.wkt: line 2 is not a valid polygon (Self-intersection",
    ),
    (
        "invalid second feature",
        {
            "a.geojson": json.dumps(
                {
                    "type": "FeatureCollection",
                    "features": [
                        json.loads(weighted(1)),
                        json.loads(weighted(1)),
                        {"type": "Feature", "geometry": json.loads(polygon(BOWTIE))},
                    ],
                }
            )
        },
        [],
        "a.geojson: feature 3 is not a valid polygon",
    ),
    (
        # named the area's file, in the metric frame's coordinates
        "invalid obstacle",
        {
            "a.wkt": "POLYGON ((0 0, 90 0, 90 90, 0 90, 0 0))\n",
            "o.wkt": "POLYGON ((10 10, 20 10, 20 20, 10 20, 10 10))\n"
            "POLYGON ((30 30, 40 40, 40 30, 30 40, 30 30))\n",
        },
        ["--obstacles", "o.wkt"],
        "o.wkt: line 2 is not a valid polygon (Self-intersection[35 35])",
    ),
    ("grid angle", {"a.geojson": AREA}, ["--grid-angle", "north"], "invalid grid angle"),
    ("min free", {"a.geojson": AREA}, ["--min-free", "0"], "must be in (0, 1]"),
    (
        "too many cells",
        {"a.geojson": AREA},
        ["--cell", "0.1mm"],
        "into 200000 x 300001 cells of 0.0001 m needs about 5.24 TiB of memory",
    ),
]


@pytest.mark.parametrize("command", ["plan", "survey", "field", "mission"])
@pytest.mark.parametrize(("case", "files", "options", "words"), BAD, ids=[b[0] for b in BAD])
def test_bad_field_input_is_one_line_and_exit_2_and_writes_nothing(
    cli, tmp_path, monkeypatch, command, case, files, options, words
):
    monkeypatch.chdir(tmp_path)
    for name, content in files.items():
        if isinstance(content, bytes):
            (tmp_path / name).write_bytes(content)
        else:
            (tmp_path / name).write_text(content)
    area = next((n for n in files if n.startswith("a.")), "a.geojson")
    outputs = {
        "plan": ["--out", "out.geojson", "--plot", "out.png"],
        "survey": ["--json", "out.json", "--plot", "out.png", "--trials", "0"],
        "field": ["--json", "out.json", "--plot", "out.png", "--cells", "out.csv"],
        "mission": ["--json", "out.json", "--plot", "out.png", "--objects", "1", "--quiet"],
    }[command]
    argv = [command, "--area", area, "--cell", "5m", *outputs, *options]
    if "--cell" in options:
        argv = [command, "--area", area, *outputs, *options]
    status, out, err = cli(*argv)
    assert status == 2, (out, err)
    assert err.count("\n") == 1 and err.startswith("robosurvey"), err
    assert words in err, err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(files), "something was written"


def test_the_readers_raise_value_errors_for_the_api(tmp_path):
    (tmp_path / "a.wkt").write_text("POLYGON ((0 0, 2 2, 2 0, 0 2, 0 0))\n")
    with pytest.raises(ValueError, match="not a valid polygon"):
        load_field(cell_size=1.0, area=tmp_path / "a.wkt")
    with pytest.raises(InputError, match="give an area file, or the rows and cols"):
        load_field(cell_size=1.0)


@pytest.mark.parametrize("with_prior", [True, False])
def test_survey_says_why_a_prior_has_no_efficiency(cli, with_prior):
    prior = ["--prior", str(FIELDS_DIR / "l-field-prior.geojson")] if with_prior else []
    status, out, err = cli(
        "survey", "--area", str(FIELDS_DIR / "l-field.geojson"), "--cell", "5m", *prior
    )
    assert status == 0, err
    efficiency = [line.split()[7] for line in out.splitlines() if line.startswith("lawnmower")]
    assert ("efficiency: none under a prior" in out) is with_prior
    if with_prior:
        assert efficiency == ["-"]
    else:
        assert len(efficiency) == 1 and 0.5 < float(efficiency[0]) < 1.2


@pytest.mark.parametrize("command", ["field", "survey", "plan"])
def test_every_command_reads_cell_the_same_way(cli, command):
    """`field --cell 100km` passed the option's check (any length) and was refused by the
    grid as 'cell size must be between 1e-05 m and 10000 m, got 100000.0', not naming --cell."""
    status, out, err = cli(command, "--cell", "100km")
    assert status == 2 and out == "", err
    assert "argument --cell: invalid cell size '100km': must be between 0.01mm and 10km" in err


@pytest.mark.parametrize(
    "command",
    [
        "survey --trials 0 --quiet",
        "plan --out p.csv",
        "mission --objects 1 --quiet",
        "field --cells c.csv",
    ],
)
def test_work_too_big_for_a_field_is_refused_before_the_raster(
    command, monkeypatch, capsys, tmp_path
):
    """--area at 1 cm: each command rasterised 7006 x 9569 cells (20-70 s) before its own
    estimate refused the work; the estimate now runs on the raster's extent first."""
    import robosurvey.coverage.field as field_module
    from robosurvey.cli import main

    def no_raster(*args, **kwargs):
        raise AssertionError("rasterised before the estimate")

    monkeypatch.chdir(tmp_path)
    argv = [*command.split(), "--area", str(FIELDS_DIR / "l-field.geojson"), "--cell", "1cm"]
    with monkeypatch.context() as patched:
        patched.setattr(field_module, "cell_fractions", no_raster)
        assert main(argv) == 2
    err = capsys.readouterr().err
    assert "7007 x 9570 cells" in err and "GiB of memory" in err, err
    assert list(tmp_path.iterdir()) == []
    # the same field at 5 m is rasterised, and the estimate passes
    assert main([*argv[:-1], "5m"]) == 0


def test_the_grid_angle_takes_its_unit(capsys):
    """--grid-angle 90deg was refused with "expected degrees"; a bare number is degrees, a
    unit is read as the units module reads every angle."""
    from robosurvey.cli import main

    area = str(FIELDS_DIR / "l-field.geojson")
    angles = []
    for text in ("90", "90deg", f"{math.pi / 2!r}rad"):
        assert (
            main(["field", "--area", area, "--cell", "5m", "--grid-angle", text, "--json", "-"])
            == 0
        )
        angles.append(json.loads(capsys.readouterr().out)["grid_angle_deg"])
    assert angles == [90.0, 90.0, 90.0]
