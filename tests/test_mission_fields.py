"""``robosurvey mission`` on real fields: an area with obstacles and a prior, through the same
options as ``survey`` and ``plan``."""

import json
import math

import numpy as np
import shapely

from robosurvey.coverage.grid import Grid
from robosurvey.io.fields import load_field
from robosurvey.mission import run_mission
from robosurvey.robot import PAPER_ROBOT

L_FIELD = "POLYGON((0 0, 8 0, 8 4, 4 4, 4 8, 0 8, 0 0))\n"
POND = "POLYGON((1.2 1.2, 2.8 1.2, 2.8 2.8, 1.2 2.8, 1.2 1.2))\n"
"""An L-shaped field in metres, 8 m on a side with a 4 x 4 m notch, and a square pond."""


def _l_field(tmp_path, angle=0.0):
    (tmp_path / "l.wkt").write_text(L_FIELD)
    (tmp_path / "pond.wkt").write_text(POND)
    field = load_field(
        cell_size=1.0, area=tmp_path / "l.wkt", obstacles=tmp_path / "pond.wkt", angle=angle
    )
    args = ["--area", str(tmp_path / "l.wkt"), "--obstacles", str(tmp_path / "pond.wkt")]
    return field, [*args, "--cell", "1m", "--grid-angle", f"{math.degrees(angle):g}"]


def test_a_mission_on_an_l_field_with_a_pond_finds_objects_only_in_free_cells(
    cli, tmp_path, assert_figure
):
    field, options = _l_field(tmp_path, angle=math.radians(30))
    grid = field.grid
    assert not grid.is_open and grid.n_free < grid.rows * grid.cols
    out, png = tmp_path / "m.json", tmp_path / "m.png"
    status, text, err = cli(
        "mission", *options, "--objects", "300", "--quiet", "--json", str(out), "--plot", str(png)
    )
    assert status == 0, err
    assert f"({grid.n_free} free)" in text and "field " in text
    assert_figure(png)
    doc = json.loads(out.read_text())
    objects = doc["objects"]
    assert len(objects) == 300 and sum(o["detected"] for o in objects) > 250
    xy = np.array([o["object_xy_angle"][:2] for o in objects])
    cells = np.floor(xy[:, ::-1] / grid.cell_size).astype(int)
    assert grid.free_mask()[cells[:, 0], cells[:, 1]].all()
    # the area's frame: the grid frame turned and moved by the placement the JSON states
    angle = math.radians(doc["field"]["grid_angle_deg"])
    turn = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    metric = xy @ turn.T + doc["field"]["grid_origin_m"]
    in_area = np.array([o["area_frame"]["object_xy_m"] for o in objects])
    np.testing.assert_allclose(in_area, metric, atol=1e-8)
    assert abs(angle - math.radians(30)) < 1e-12
    # and every centre is in a free cell, so within half a cell's diagonal of the free space
    free_space = shapely.from_wkt(L_FIELD).difference(shapely.from_wkt(POND))
    distance = shapely.distance(free_space, shapely.points(in_area))
    assert distance.max() <= grid.cell_size * math.sqrt(2) / 2 + 1e-9
    found = [o for o in objects if o["detected"]]
    for o in found:  # reported points in the area's frame, as the object is
        true_in_area = np.array(o["true_xy_m"]) @ turn.T + doc["field"]["grid_origin_m"]
        np.testing.assert_allclose(o["area_frame"]["true_xy_m"], true_in_area, atol=1e-8)


def test_the_robot_drives_only_through_free_cells(tmp_path):
    field, _ = _l_field(tmp_path)
    grid = field.grid
    result = run_mission(grid, PAPER_ROBOT, objects=50, rng=3)
    free = grid.free_mask()
    assert free[result.cells[:, 0], result.cells[:, 1]].all()
    assert len(np.unique(result.cells, axis=0)) == grid.n_free  # and it covers them all
    poses = result.simulation.poses[:, :2]
    cells = np.floor(poses[:, ::-1] / grid.cell_size).astype(int)
    assert free[cells[:, 0], cells[:, 1]].all()
    assert not free[1:3, 1:3].any()  # the pond's four cells are blocked, and never entered


def test_objects_follow_the_prior():
    """Each free cell's count of N objects within 4 standard deviations of N p (binomial), p
    the cell's normalised prior; the same rule refuses a uniform placement."""
    free = np.ones((4, 5), dtype=bool)
    free[1, 2] = False
    prior = np.add.outer(np.arange(4.0), np.arange(5.0)) + 1.0  # 1 at (0, 0) .. 8 at (3, 4)
    grid = Grid(rows=4, cols=5, cell_size=0.3, free=free, prior=prior)
    n = 20_000
    result = run_mission(grid, PAPER_ROBOT, objects=n, rng=11)
    xy = np.array([o.object[:2] for o in result.objects])
    cells = np.floor(xy[:, ::-1] / grid.cell_size).astype(int)
    counts = np.zeros(grid.shape)
    np.add.at(counts, (cells[:, 0], cells[:, 1]), 1)
    assert counts[1, 2] == 0  # none under the obstacle

    def within_4_sigma(p):
        sigma = np.sqrt(n * p * (1 - p))
        return bool((np.abs(counts - n * p)[free] <= 4 * sigma[free]).all())

    weights = grid.cell_weights()
    assert weights[1, 2] == 0 and abs(weights.sum() - 1) < 1e-12
    assert within_4_sigma(weights)
    assert not within_4_sigma(free / free.sum())


def test_a_start_inside_an_obstacle_is_refused(cli, tmp_path):
    field, options = _l_field(tmp_path)
    assert not field.grid.free_mask()[1, 1]
    out = tmp_path / "m.json"
    for start in ("1,1", "6,6"):  # under the pond; in the notch, outside the area
        status, text, err = cli("mission", *options, "--start", start, "--json", str(out))
        assert status == 2 and text == ""
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
        assert f"({start.replace(',', ', ')})" in err, err
        assert not out.exists()


def test_a_geo_referenced_missions_objects_are_reported_in_longitude_and_latitude(
    shipped_l_field,
):
    field = shipped_l_field("auto")
    result = run_mission(field.grid, PAPER_ROBOT, planner="lawnmower", objects=40, rng=5)
    doc = result.to_dict(field)
    assert doc["world_axes"] == ["lon", "lat"]
    lonlat = field.frame.world_from_metric(shapely.get_coordinates(field.area))
    for report, o in zip(doc["objects"], result.objects, strict=True):
        metric = field.placement.metric_from_grid([o.object[:2]])
        np.testing.assert_allclose(report["area_frame"]["object_xy_m"], metric[0], atol=1e-8)
        lon, lat = report["area_frame"]["object_world"]
        assert lonlat[:, 0].min() - 1e-4 < lon < lonlat[:, 0].max() + 1e-4  # about 8 m
        assert lonlat[:, 1].min() - 1e-4 < lat < lonlat[:, 1].max() + 1e-4
        if o.detected:
            assert report["area_frame"]["reported_world"] is not None
    assert "area_frame" not in result.to_dict()["objects"][0]  # only with the field
