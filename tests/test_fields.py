"""Fields: rasterisation of hand-checkable polygons, connectivity, frames, priors."""

import math
from collections import deque

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Geod
from shapely.geometry import Polygon, box

from robosurvey.coverage.field import (
    cell_fractions,
    field_from_mask,
    field_from_polygon,
    frame_for,
    free_components,
    prior_from_polygons,
    to_metric,
)
from robosurvey.coverage.frames import LONLAT, MAX_FIELD_RADIUS, Frame, scale_error_bound
from robosurvey.errors import InputError

GEOD = Geod(ellps="WGS84")


def square_with_hole(outer, hole):
    return Polygon(box(*outer).exterior.coords, [box(*hole).exterior.coords])


# --- rasterisation ---------------------------------------------------------------------------


def test_a_3x2_m_rectangle_at_1_m_is_2_rows_of_3_free_cells_from_its_corner():
    field = field_from_polygon(box(0, 0, 3, 2), cell_size=1.0)
    assert field.grid.shape == (2, 3) and field.grid.is_open
    assert field.placement.origin == (0.0, 0.0) and field.placement.angle == 0.0
    np.testing.assert_array_equal(field.fractions, 1.0)
    np.testing.assert_allclose(
        field.metric_from_cells([(0, 0), (1, 2)]), [[0.5, 0.5], [2.5, 1.5]], atol=1e-12
    )
    moved = field_from_polygon(box(10.25, -4, 13.25, -2), cell_size=1.0)
    assert moved.grid.shape == (2, 3) and moved.placement.origin == (10.25, -4.0)
    np.testing.assert_allclose(moved.metric_from_cells([(1, 2)]), [[12.75, -2.5]], atol=1e-12)


def test_a_partial_last_column_is_free_by_its_fraction_and_trimmed_when_not():
    # 3.4 m x 2 m at 1 m: the fourth column holds 40 % of each of its cells
    field = field_from_polygon(box(0, 0, 3.4, 2), cell_size=1.0)
    assert field.grid.shape == (2, 3) and field.grid.n_free == 6
    loose = field_from_polygon(box(0, 0, 3.4, 2), cell_size=1.0, min_free=0.4)
    assert loose.grid.shape == (2, 4) and loose.grid.n_free == 8
    np.testing.assert_allclose(loose.fractions[:, 3], 0.4, atol=1e-12)
    strict = field_from_polygon(box(0, 0, 3.4, 2), cell_size=1.0, min_free=1.0)
    assert strict.grid.n_free == 6


def test_an_l_shape_at_half_a_metre():
    ell = Polygon([(0, 0), (3, 0), (3, 1), (1, 1), (1, 2), (0, 2)])
    field = field_from_polygon(ell, cell_size=0.5)
    expected = np.zeros((4, 6), dtype=bool)
    expected[:2, :] = True
    expected[2:, :2] = True
    np.testing.assert_array_equal(field.grid.free_mask(), expected)
    assert field.grid.n_free * 0.25 == pytest.approx(ell.area)


def test_a_square_with_a_square_hole():
    field = field_from_polygon(square_with_hole((0, 0, 5, 5), (2, 2, 3, 3)), cell_size=1.0)
    assert field.grid.shape == (5, 5) and field.grid.n_free == 24
    assert not field.grid.is_free((2, 2))
    # the hole offset by half a cell covers a quarter of four cells: they stay free at 1/2 ...
    offset = square_with_hole((0, 0, 5, 5), (1.5, 1.5, 2.5, 2.5))
    field = field_from_polygon(offset, cell_size=1.0)
    assert field.grid.n_free == 25
    np.testing.assert_allclose(field.fractions[1:3, 1:3], 0.75, atol=1e-12)
    # ... and are blocked when 80 % must be free
    assert field_from_polygon(offset, cell_size=1.0, min_free=0.8).grid.n_free == 21


def test_obstacles_block_a_cell_by_the_same_rule():
    area = box(0, 0, 4, 4)
    field = field_from_polygon(area, cell_size=1.0, obstacles=box(1, 1, 2, 2))
    assert field.grid.n_free == 15 and not field.grid.is_free((1, 1))
    small = field_from_polygon(area, cell_size=1.0, obstacles=box(1.2, 1.2, 1.8, 1.8))
    assert small.grid.n_free == 16
    assert small.fractions[1, 1] == pytest.approx(0.64)
    assert small.free_space.area == pytest.approx(16 - 0.36)
    # an obstacle outside the area changes nothing
    assert field_from_polygon(area, cell_size=1.0, obstacles=box(10, 10, 11, 11)).grid.is_open


def test_a_mask_keeps_its_shape_and_obstacles_block_its_cells():
    mask = np.ones((3, 4), dtype=bool)
    mask[0, 3] = False
    field = field_from_mask(mask, cell_size=0.5, obstacles=box(0.5, 0.5, 1.0, 1.0))
    assert field.grid.shape == (3, 4)
    expected = mask.copy()
    expected[1, 1] = False
    np.testing.assert_array_equal(field.grid.free_mask(), expected)
    assert field.area.area == pytest.approx(11 * 0.25)
    assert field.placement.origin == (0.0, 0.0)


def test_the_grid_turns_with_the_field():
    turned = shapely.affinity.rotate(box(0, 0, 10, 3), 30, origin=(0, 0))
    field = field_from_polygon(turned, cell_size=1.0, angle="auto")
    assert field.grid.shape == (3, 10) and field.grid.is_open
    assert math.degrees(field.placement.angle) == pytest.approx(30)
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    np.testing.assert_allclose(
        field.metric_from_cells([(0, 0), (2, 9)]),
        [[0.5 * c - 0.5 * s, 0.5 * s + 0.5 * c], [9.5 * c - 2.5 * s, 9.5 * s + 2.5 * c]],
        atol=1e-9,
    )
    # on the axes-aligned grid the same field is jagged: fewer cells hold half a cell
    assert field_from_polygon(turned, cell_size=1.0).grid.n_free < 30


@settings(max_examples=40, deadline=None)
@given(
    angle=st.floats(0, 2 * math.pi),
    offset=st.floats(-2.0, 2.0),
)
def test_for_a_straight_edge_the_half_fraction_rule_is_the_centre_rule(angle, offset):
    s = 1.0
    normal = np.array([math.cos(angle), math.sin(angle)])
    centre = np.array([3.0, 3.0])
    # the half-plane normal . (p - centre) <= offset, as a large polygon clipped to 6 x 6 m
    far = 100.0
    along = np.array([-normal[1], normal[0]])
    base = centre + offset * normal
    half = Polygon(
        [
            base + far * along,
            base - far * along,
            base - far * along - far * normal,
            base + far * along - far * normal,
        ]
    ).intersection(box(0, 0, 6, 6))
    fractions = cell_fractions(half, rows=6, cols=6, cell_size=s)
    r, c = np.mgrid[0:6, 0:6]
    centres = np.stack([(c + 0.5) * s, (r + 0.5) * s], axis=-1)
    inside = (centres - centre) @ normal <= offset
    decided = np.abs((centres - centre) @ normal - offset) > 1e-9  # centre not on the edge
    np.testing.assert_array_equal((fractions >= 0.5)[decided], inside[decided])
    assert fractions.sum() * s**2 == pytest.approx(half.area, abs=1e-9)


@settings(max_examples=30, deadline=None)
@given(
    radii=st.lists(st.floats(0.5, 4.0), min_size=5, max_size=14),
    cell=st.sampled_from([0.3, 0.5, 1.0]),
)
def test_cell_fractions_add_up_to_the_polygon_area(radii, cell):
    t = np.linspace(0, 2 * math.pi, len(radii), endpoint=False)
    star = Polygon(
        np.stack([4.5 + np.array(radii) * np.cos(t), 4.5 + np.array(radii) * np.sin(t)], 1)
    )
    n = math.ceil(9 / cell)
    fractions = cell_fractions(star, rows=n, cols=n, cell_size=cell)
    assert fractions.sum() * cell**2 == pytest.approx(star.area, rel=1e-9)
    assert fractions.min() >= 0 and fractions.max() <= 1


# --- connectivity ----------------------------------------------------------------------------


def bfs_components(mask):
    """Reference: 4-connected component sizes by breadth-first search."""
    seen = np.zeros_like(mask, dtype=bool)
    sizes = []
    for start in zip(*np.nonzero(mask), strict=True):
        if seen[start]:
            continue
        seen[start] = True
        queue, size = deque([start]), 0
        while queue:
            r, c = queue.popleft()
            size += 1
            for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
                inside = 0 <= rr < mask.shape[0] and 0 <= cc < mask.shape[1]
                if inside and mask[rr, cc] and not seen[rr, cc]:
                    seen[rr, cc] = True
                    queue.append((rr, cc))
        sizes.append(size)
    return sorted(sizes, reverse=True)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.tuples(st.integers(1, 12), st.integers(1, 12)),
    p=st.floats(0.2, 0.9),
)
def test_components_agree_with_breadth_first_search(seed, shape, p):
    mask = np.random.default_rng(seed).random(shape) < p
    parts = free_components(mask)
    assert [c.size for c in parts] == bfs_components(mask)
    for c in parts:
        assert mask[c.cell]


def test_a_u_shape_is_one_component_and_diagonal_cells_are_not():
    u = np.array([[1, 0, 1], [1, 0, 1], [1, 1, 1]], dtype=bool)
    assert [(c.size, c.cell) for c in free_components(u)] == [(7, (0, 0))]
    diagonal = np.array([[1, 0], [0, 1]], dtype=bool)
    assert [(c.size, c.cell) for c in free_components(diagonal)] == [(1, (0, 0)), (1, (1, 1))]


def test_an_area_in_two_parts_is_refused_naming_the_parts():
    two = shapely.MultiPolygon([box(0, 0, 2, 2), box(3, 0, 6, 2)])
    with pytest.raises(
        InputError,
        match=r"2 components: 6 cells including \(0, 3\); 4 cells "
        r"including \(0, 0\)",
    ):
        field_from_polygon(two, cell_size=1.0)
    # a pond that cuts the field in two
    with pytest.raises(InputError, match="not 4-connected"):
        field_from_polygon(box(0, 0, 5, 3), cell_size=1.0, obstacles=box(2, -1, 3, 4))


# --- refusals --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("area", "message"),
    [
        (Polygon(), "is empty"),
        (Polygon([(0, 0), (2, 2), (2, 0), (0, 2)]), "not a valid polygon .Self-intersection"),
        (box(0, 0, 0.9, 0.9), "smaller than one cell"),
        (shapely.LineString([(0, 0), (5, 5)]), "must be a Polygon or MultiPolygon"),
        (box(0, 0, 0.4, 40), "no cell of 1 m has 50% of it in the area"),
    ],
)
def test_bad_areas_are_refused_with_what_is_wrong(area, message):
    with pytest.raises(InputError, match=message):
        field_from_polygon(area, cell_size=1.0)


def test_obstacles_covering_the_field_leave_no_free_cell():
    with pytest.raises(InputError, match="minus the obstacles"):
        field_from_polygon(box(0, 0, 3, 3), cell_size=1.0, obstacles=box(-1, -1, 4, 4))


def test_a_field_too_big_for_the_memory_is_refused_before_rasterising():
    from robosurvey.errors import ResourceError

    with pytest.raises(
        ResourceError,
        match=r"rasterising the area \(1e\+06 m x 1e\+06 m\) into "
        r"1000000 x 1000000 cells of 1 m needs about 87.3 TiB of memory",
    ):
        field_from_polygon(box(0, 0, 1e6, 1e6), cell_size=1.0)


# --- frames ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("lon", "lat"), [(-8.62, 41.25), (0.0, 0.0), (151.2, -33.9), (25.0, 70.0)]
)
def test_lonlat_to_metric_and_back_is_below_a_millimetre(lon, lat):
    frame = Frame.centred_on(LONLAT, lon=lon, lat=lat)
    rng = np.random.default_rng(7)
    offsets = rng.uniform(-0.01, 0.01, size=(200, 2))  # about a kilometre around the centre
    lonlat = np.array([lon, lat]) + offsets
    back = frame.world_from_metric(frame.metric_from_world(lonlat))
    _, _, error = GEOD.inv(lonlat[:, 0], lonlat[:, 1], back[:, 0], back[:, 1])
    assert np.max(error) < 1e-3
    assert np.max(error) < 1e-6  # in fact nanometres


@pytest.mark.parametrize("lat", [0.0, 45.0, 70.0])
@pytest.mark.parametrize("radius", [1000.0, MAX_FIELD_RADIUS])
def test_distances_agree_with_the_geodesic_to_the_stated_distortion(lat, radius):
    frame = Frame.centred_on(LONLAT, lon=10.0, lat=lat)
    bound = scale_error_bound(radius)
    rng = np.random.default_rng(3)
    # random points inside the radius, plus a short north-south chord at its east edge where
    # the scale error is largest
    r = radius * np.sqrt(rng.uniform(0, 1, 400))
    t = rng.uniform(0, 2 * np.pi, 400)
    xy = np.stack([r * np.cos(t), r * np.sin(t)], axis=1)
    xy = np.vstack([xy, [[0.999 * radius, -10.0], [0.999 * radius, 10.0]]])
    lonlat = frame.world_from_metric(xy)
    a, b = np.arange(0, len(xy), 2), np.arange(1, len(xy), 2)
    planar = np.hypot(*(xy[a] - xy[b]).T)
    _, _, geodesic = GEOD.inv(lonlat[a, 0], lonlat[a, 1], lonlat[b, 0], lonlat[b, 1])
    relative = planar / geodesic - 1
    assert relative.max() <= bound * (1 + 1e-3) + 1e-12
    assert relative.min() >= -1e-12  # transverse Mercator only stretches
    # the bound is the real size of the distortion, not a loose one: the edge chord nearly meets it
    assert relative[-1] > 0.95 * bound


def test_the_frame_is_centred_on_the_field_and_refuses_lonlat_that_is_not():
    ll = box(-8.6205, 41.2495, -8.6195, 41.2505)
    frame = frame_for(ll, LONLAT)
    assert (frame.lon0, frame.lat0) == pytest.approx((-8.62, 41.25))
    metric = to_metric(ll, frame, LONLAT)
    assert metric.centroid.distance(shapely.Point(0, 0)) < 0.1
    # a thousandth of a degree of latitude is 111.04 m at 41.25 degrees north
    y0, y1 = metric.bounds[1], metric.bounds[3]
    assert y1 - y0 == pytest.approx(111.04, abs=0.05)
    projected = r"coordinate \(500100, 4\.6e\+06\) is not in the frame OGC:CRS84: longitude"
    with pytest.raises(InputError, match=projected):
        frame_for(box(500000, 4.6e6, 500100, 4.6e6 + 80), LONLAT)
    # metres read as degrees: a 50 m x 30 m field becomes a continent
    metres = box(0, 0, 50, 30)
    frame = frame_for(metres, LONLAT)
    with pytest.raises(InputError, match=r"reaches .* km from its centre; a geo-referenced"):
        field_from_polygon(to_metric(metres, frame, LONLAT), cell_size=1.0, frame=frame)


def test_mixing_a_georeferenced_and_a_local_frame_is_refused():
    frame = Frame.centred_on(LONLAT, lon=0, lat=0)
    with pytest.raises(InputError, match="cannot mix"):
        to_metric(box(0, 0, 1, 1), frame, None)
    with pytest.raises(InputError, match="cannot mix"):
        to_metric(box(0, 0, 1, 1), Frame.local(), LONLAT)


def test_a_projected_crs_gives_the_same_field_as_lonlat():
    ll = box(-8.6205, 41.2495, -8.6195, 41.2505)
    utm = to_metric(ll, Frame.centred_on("EPSG:32629", lon=-8.62, lat=41.25), LONLAT)
    # utm now holds local metres; express the same square in UTM zone 29N
    from pyproj import Transformer

    to_utm = Transformer.from_crs("OGC:CRS84", "EPSG:32629", always_xy=True)
    square = shapely.transform(ll, lambda xy: np.stack(to_utm.transform(*xy.T), 1))
    a = field_from_polygon(
        to_metric(ll, frame_for(ll, LONLAT), LONLAT), cell_size=5.0, frame=frame_for(ll, LONLAT)
    )
    frame_utm = frame_for(square, "EPSG:32629")
    b = field_from_polygon(
        to_metric(square, frame_utm, "EPSG:32629"), cell_size=5.0, frame=frame_utm
    )
    assert a.grid.same_as(b.grid)
    cells = np.array([(0, 0), (5, 7)])
    lonlat_b = frame_utm.lonlat_from_world(b.world_from_cells(cells))
    _, _, error = GEOD.inv(*a.world_from_cells(cells).T, *lonlat_b.T)
    assert error.max() < 1e-3
    assert utm.area == pytest.approx(a.area.area, rel=1e-6)


# --- priors ----------------------------------------------------------------------------------


def test_weighted_polygons_add_and_are_zero_outside_and_normalise():
    field = field_from_polygon(box(0, 0, 4, 2), cell_size=1.0)
    prior = prior_from_polygons(
        field, [(box(0, 0, 2, 2), 1.0), (box(0, 0, 1, 1), 3.0), (box(1.5, 0, 2.5, 1), 2.0)]
    )
    expected = np.array([[4.0, 2.0, 1.0, 0.0], [1.0, 1.0, 0.0, 0.0]])
    np.testing.assert_allclose(prior, expected, atol=1e-12)
    weights = field.with_prior(prior).grid.cell_weights()
    np.testing.assert_allclose(weights, expected / 9.0, atol=1e-15)
    assert weights.sum() == pytest.approx(1.0)


def test_a_prior_puts_no_mass_in_the_obstacles_or_outside_the_area():
    # the cell (0, 1) is 40 % pond: its mass under a uniform polygon is 0.6 of a cell
    field = field_from_polygon(box(0, 0, 3, 1), cell_size=1.0, obstacles=box(1.6, 0, 2.0, 1))
    prior = prior_from_polygons(field, [(box(-10, -10, 10, 10), 2.0)])
    np.testing.assert_allclose(prior, [[2.0, 1.2, 2.0]], atol=1e-12)


@pytest.mark.parametrize(
    ("polygons", "message"),
    [
        ([(box(0, 0, 1, 1), -1.0)], "weight must be finite and non-negative, got -1.0"),
        ([(box(0, 0, 1, 1), math.nan)], "weight must be finite and non-negative, got nan"),
        (
            [(box(0, 0, 1, 1), 1.0), (box(1, 0, 2, 1), "heavy")],
            "prior polygon 2: the weight must be a number, got 'heavy'",
        ),
        ([(box(0, 0, 1, 1), None)], "prior polygon 1: the weight must be a number, got None"),
        ([(box(10, 10, 11, 11), 1.0)], "no weight on any free cell"),
        ([(box(0, 0, 1, 1), 0.0)], "no weight on any free cell"),
    ],
)
def test_bad_prior_polygons_are_refused(polygons, message):
    field = field_from_polygon(box(0, 0, 3, 2), cell_size=1.0)
    with pytest.raises(InputError, match=message):
        prior_from_polygons(field, polygons)


def test_the_docs_table_of_the_shipped_field_gives_the_exact_model_s_numbers():
    # docs/fields.md's "Measured" table (prior, start, one column per planner) holds the
    # expected detection steps the report computes, to the two decimals printed
    from pathlib import Path

    from robosurvey.coverage.grid import Target
    from robosurvey.coverage.planners import PLANNERS
    from robosurvey.report.fields import (
        FIELD_CELL,
        STARTS,
        expected_steps_by_case,
        prior_scenarios,
        shipped_field,
    )
    from robosurvey.report.surveying import DEFAULT_OBJECT

    text = (Path(__file__).resolve().parents[1] / "docs/fields.md").read_text()
    lines = text.splitlines()
    head = lines.index("| prior | start | " + " | ".join(PLANNERS) + " |")
    rows = [line.strip("|").split("|") for line in lines[head + 2 : head + 8]]
    target = Target.in_cells(*DEFAULT_OBJECT, cell_size=FIELD_CELL)
    results = expected_steps_by_case(prior_scenarios(shipped_field()), target)
    cases = [(scenario, label) for scenario in results for label, _ in STARTS]
    assert len(rows) == len(cases) == 6
    for row, (scenario, label) in zip(rows, cases, strict=True):
        printed = [float(cell) for cell in row[2:]]
        computed = [results[scenario][label][name] for name in PLANNERS]
        assert printed == pytest.approx(computed, abs=0.005 + 1e-9), (scenario, label)
