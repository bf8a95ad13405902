"""A robotics engineer's own logs, robot files and fields, as a hostile newcomer would give
them: odd but legal formats, self-contradicting specs, fields at the edges of the map. Each
test was written against a defect found that way (it failed before the fix)."""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
from pathlib import Path

import numpy as np
import pyproj
import pytest
import shapely

from robosurvey.cli import build_parser
from robosurvey.errors import SpecError
from robosurvey.io.logs import read_encoder_log
from robosurvey.io.optiodom import read_optiodom
from robosurvey.robot import PAPER_ROBOT, robot_from_toml
from robosurvey.units import RPM, parse_length, parse_time

LIMITED = dataclasses.replace(PAPER_ROBOT, max_wheel_speed=120 * RPM, encoder="quadrature")


# --- encoder logs ------------------------------------------------------------------------
def test_a_repeated_time_is_skipped_and_reported_so_no_pulse_is_lost(tmp_path, cli):
    """A coarse clock repeats a stamp: the repeated counter reading must not become a 0 s
    interval (the jump limit zeroed its pulses, and evo refuses a TUM file with two equal
    stamps); skipping it loses nothing, the next reading's step holds its pulses."""
    path = tmp_path / "log.csv"
    path.write_text("t,left_total,right_total\n0,0,0\n0.25,6,6\n0.25,12,12\n0.5,18,18\n")
    log = read_encoder_log(path, spec=LIMITED)
    assert [(i.line, i.kind) for i in log.issues] == [(4, "time")]
    assert "repeats" in log.issues[0].message
    np.testing.assert_array_equal(log.left, [6, 12])  # all 18 pulses, none rejected
    np.testing.assert_allclose(log.times, [0.0, 0.25, 0.5])
    status, _, err = cli(
        "odometry", "run", str(path), "--robot", "paper", "--out", str(tmp_path / "t.tum")
    )
    assert status == 0 and "line 4" in err
    from evo.tools import file_interface

    trajectory = file_interface.read_tum_trajectory_file(str(tmp_path / "t.tum"))
    valid, details = trajectory.check()  # evo's rule: stamps ascending, no duplicates
    assert valid, details


@pytest.mark.parametrize("chunk_bytes", [16, 1 << 20])
def test_a_repeated_time_in_counts_per_interval_keeps_its_pulses(tmp_path, chunk_bytes):
    """Counts per interval with a repeated stamp: the line is skipped (no 0 s interval) and
    its pulses are added to the next interval, as a counter would count them; the same
    log as counter readings gives the same intervals. At the end of the log, with no
    interval after them, they are reported again."""
    from robosurvey.io.logs import LogReader, rules_for_robot

    counts = tmp_path / "counts.csv"
    counts.write_text("t,left,right\n0.25,6,5\n0.5,6,6\n0.5,4,3\n0.75,6,7\n1.0,1,1\n1.0,2,3\n")
    totals = tmp_path / "totals.csv"
    totals.write_text(
        "t,left_total,right_total\n0,0,0\n0.25,6,5\n0.5,12,11\n0.5,16,14\n0.75,22,21\n"
        "1.0,23,22\n1.0,25,25\n"
    )
    rules = rules_for_robot(LIMITED)
    chunks = list(LogReader(counts, rules, chunk_bytes=chunk_bytes))
    left = np.concatenate([c.left for c in chunks]).tolist()
    right = np.concatenate([c.right for c in chunks]).tolist()
    assert (left, right) == ([6, 6, 10, 1], [5, 6, 10, 1])  # line 4's (4, 3) in line 5's
    issues = [(i.line, i.kind, i.message) for c in chunks for i in c.issues]
    assert [i[:2] for i in issues] == [(4, "time"), (7, "time"), (7, "carried")]
    assert "its pulses go to the next interval" in issues[0][2]
    assert "its pulses (2, 3) are not integrated" in issues[2][2]
    counter = read_encoder_log(totals, spec=LIMITED)
    assert counter.left.tolist() == [6, 6, 10, 1] and counter.right.tolist() == [5, 6, 10, 1]


def test_a_repeated_last_time_counts_as_one_skipped_line(tmp_path, cli):
    """A log of counts per interval ending on a repeated time: its line is skipped once (the
    second report, that its pulses are left over, is of another kind), and the summary
    names both."""
    path = tmp_path / "counts.csv"
    path.write_text("t,left,right\n0.25,6,5\n0.5,6,6\n0.75,4,3\n0.75,6,7\n")
    log = read_encoder_log(path, spec=LIMITED)
    assert len(log.left) == 3 and log.skipped == 1
    status, _, err = cli(
        "odometry", "run", str(path), "--robot", "paper", "--out", str(tmp_path / "t.csv")
    )
    assert status == 0
    assert "time going backwards or repeated: 1" in err
    assert "repeated time's pulses left at the end (not integrated): 1" in err


# --- robot files -------------------------------------------------------------------------
ROBOT = 'width = "15cm"\nwheel_diameter = "5cm"\nspeed = "60rpm"\ninterval = "0.25s"\n'


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            'resolution = "0.544cm"\npulses_per_revolution = 28\n',
            "give exactly one of resolution, pulses_per_revolution, not both",
        ),
        ("", "missing exactly one of resolution, pulses_per_revolution"),
        (
            'pulses_per_revolution = "2796.8"',
            r"^r\.toml: pulses_per_revolution must be a positive",
        ),
        (
            'resolution = "0.544cm"\nmax_wheel_speed = "30rpm"\n',
            "max_wheel_speed 30 rpm is below speed 60 rpm",
        ),
    ],
)
def test_a_robot_file_that_contradicts_itself_is_refused_naming_both(extra, message):
    with pytest.raises(SpecError, match=message):
        robot_from_toml(ROBOT + extra, source="r.toml")


def test_a_top_wheel_speed_at_the_driving_speed_is_allowed():
    spec = robot_from_toml(ROBOT + 'resolution = "0.544cm"\nmax_wheel_speed = "60rpm"\n')
    assert spec.max_wheel_speed == pytest.approx(spec.wheel_speed)


# --- fields ------------------------------------------------------------------------------
def _geojson(path, coordinates, kind="Polygon"):
    path.write_text(json.dumps({"type": kind, "coordinates": coordinates}))
    return str(path)


def _ring(lon0, lon1, lat0=-16.8, lat1=-16.799):
    return [[lon0, lat0], [lon1, lat0], [lon1, lat1], [lon0, lat1], [lon0, lat0]]


TAVEUNI = (_ring(179.9995, 180.0), _ring(-180.0, -179.9995))
"""A 107 m x 111 m field across the antimeridian, cut there as RFC 7946 asks."""


def test_a_hole_touching_the_border_in_lon_lat_stays_valid_once_projected(tmp_path, cli):
    """A hole whose corner lies on the outer ring is valid (OGC) in lon/lat; projecting it
    moved that corner a rounding error across the ring, and the area was refused as a
    'Self-intersection' at a point in robosurvey's own metric frame."""
    shell = [[0, 0], [0.001, 0], [0.001, 0.001], [0, 0.001], [0, 0]]
    hole = [[0, 0.0004], [0.0003, 0.0004], [0.0003, 0.0006], [0, 0.0004]]
    area = _geojson(tmp_path / "a.geojson", [shell, hole])
    assert shapely.geometry.shape(json.loads(Path(area).read_text())).is_valid
    status, out, err = cli("field", "--area", area, "--cell", "5m", "--json", "-")
    assert status == 0, err
    oriented = shapely.geometry.polygon.orient(shapely.geometry.Polygon(shell, [hole]))
    geodesic, _ = pyproj.Geod(ellps="WGS84").geometry_area_perimeter(oriented)
    assert json.loads(out)["area_m2"] == pytest.approx(abs(geodesic), rel=1e-6)


def test_a_field_cut_at_the_antimeridian_as_rfc_7946_asks_is_one_field(tmp_path, cli):
    """RFC 7946 (3.1.9) cuts a polygon crossing 180 degrees into a MultiPolygon of two halves
    (Taveuni, Fiji, lies across it). It was refused as reaching 16 000 km from its centre (the
    centre was taken at lon 0)."""
    east, west = TAVEUNI
    area = _geojson(tmp_path / "a.geojson", [[east], [west]], kind="MultiPolygon")
    status, out, err = cli("field", "--area", area, "--cell", "5m", "--json", "-")
    assert status == 0, err
    summary = json.loads(out)
    assert abs(summary["frame"]["centre_lonlat"][0]) == pytest.approx(180, abs=1e-6)
    geod = pyproj.Geod(ellps="WGS84")
    both = sum(abs(geod.geometry_area_perimeter(shapely.Polygon(p))[0]) for p in (east, west))
    assert summary["area_m2"] == pytest.approx(both, rel=1e-6)
    same = _geojson(tmp_path / "b.geojson", [_ring(-0.0005, 0.0005)])
    status, out, err = cli("field", "--area", same, "--cell", "5m", "--json", "-")
    assert status == 0, err
    assert summary["free_cells"] == json.loads(out)["free_cells"] > 400  # no seam


# --- OptiOdom folders --------------------------------------------------------------------
SQUARE = Path(__file__).resolve().parents[1] / "src/robosurvey/data/optiodom/square-230620202317"


@pytest.fixture
def square_copy(tmp_path):
    folder = tmp_path / "square-230620202317"
    folder.mkdir()
    for path in SQUARE.glob("*.csv"):
        (folder / path.name).write_bytes(path.read_bytes())
    return folder


def test_a_run_given_twice_is_refused_not_counted_twice(square_copy, cli):
    """A glob typed twice, or a run copied under a new number, counted the same run twice
    and changed E_max,syst (2.985 -> 3.078 cm) with exit 0."""
    runs = sorted(map(str, square_copy.glob("*_run-*.csv")))
    status, _, err = cli("umbmark", "calibrate", "--format", "optiodom", "--runs", *runs, runs[0])
    assert status == 2 and f"{runs[0]} is given twice" in err, err
    copy = square_copy / "230620202317_run-11.csv"
    copy.write_bytes(Path(runs[0]).read_bytes())
    status, _, err = cli(
        "umbmark", "calibrate", "--format", "optiodom", "--runs", *runs, str(copy)
    )
    assert status == 2 and "run-11" in err and "run-01" in err and "same" in err, err
    with pytest.raises(ValueError, match="given twice"):
        read_optiodom([Path(runs[0]), Path(runs[0])])


def test_wheels_in_millimetres_give_a_correction_out_of_range_not_a_negative_wheelbase(
    square_copy, cli
):
    """Di typed in mm (84 for 0.084 m): the square's errors are then enormous and UMBmark's
    correction gave a negative wheelbase; the message named wheel_separation, which the user
    never gave."""
    meta = square_copy / "230620202317_metadata.csv"
    meta.write_text(meta.read_text().replace("Di,0.084,0.084", "Di,84,84"))
    runs = sorted(map(str, square_copy.glob("*_run-*.csv")))
    status, _, err = cli("umbmark", "calibrate", "--format", "optiodom", "--runs", *runs)
    assert status == 2 and "wheel_separation" not in err, err
    assert "E_b" in err and "0.5 to 2" in err and "units" in err, err


@pytest.mark.parametrize("ed", ["1.3", "1.05"])
def test_a_simulated_robot_too_far_off_for_umbmark_names_the_errors_given(cli, ed):
    """--ed takes 0.5 to 2, but beyond a few percent the simulated squares do not close; at
    1.3 the clockwise runs turned three and a half times round and the message said 'needs at
    least 1 clockwise run, got none'."""
    status, out, err = cli("umbmark", "simulate", "--ed", ed, "--runs", "1")
    assert status == 2 and out == "", err
    assert f"--ed {ed} --eb 1" in err and "closer to 1" in err, err
    assert "needs at least" not in err
    status, out, _ = cli("umbmark", "simulate", "--help")  # it said only 'true D_R / D_L'
    assert status == 0 and "squares do not close" in " ".join(out.split())


# --- help --------------------------------------------------------------------------------
def _options(parser, prefix=""):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _options(sub, f"{prefix} {name}".strip())
        else:
            yield prefix, action


UNITS = {"length": "metres", "cell size": "metres", "duration": "seconds"}


def test_every_length_and_time_option_says_what_a_bare_number_means():
    """--range 1 is 1 m while --object 1x1 is one cell: a newcomer reading 'sensor range
    (default: half a cell)' took it for cells. Every option taking a length or a time says
    what a number without a unit is."""
    silent = [
        f"{command} {action.option_strings[-1]}"
        for command, action in _options(build_parser())
        if getattr(action.type, "__name__", "") in UNITS
        and UNITS[action.type.__name__] not in (action.help or "")
    ]
    assert silent == []


def test_the_prior_column_of_field_cells_reads_back_as_the_same_prior(tmp_path, cli):
    """docs/fields.md: --cells 'is the easy way to build a per-cell prior'. Its prior column
    had 6 digits, so a prior built from it moved E[T] in the 7th (13.0438661 -> 13.0438641)."""
    from robosurvey.data import FIELDS_DIR
    from robosurvey.io.fields import load_field

    area, prior = FIELDS_DIR / "l-field.geojson", FIELDS_DIR / "l-field-prior.geojson"
    cells = tmp_path / "cells.csv"
    status, _, err = cli(
        "field", "--area", str(area), "--prior", str(prior), "--cell", "10m", "--cells", str(cells)
    )
    assert status == 0, err
    table = np.genfromtxt(cells, delimiter=",", names=True)
    shape = (int(table["row"].max()) + 1, int(table["col"].max()) + 1)
    values = table["prior"].reshape(shape)
    per_cell = tmp_path / "prior.csv"
    per_cell.write_text("".join(",".join(map(repr, row.tolist())) + "\n" for row in values))
    original = load_field(cell_size=10.0, area=area, prior=prior).grid.cell_weights()
    again = load_field(cell_size=10.0, area=area, prior=per_cell).grid.cell_weights()
    np.testing.assert_array_equal(again, original)


@pytest.mark.parametrize("plot", [False, True])
def test_a_negative_count_for_a_single_channel_encoder_names_its_line(tmp_path, cli, plot):
    """The paper's robot counts without sign. A negative count said 'interval 1' (of the
    chunk being integrated, not of the file: line 3 here, any line in a long log)."""
    path = tmp_path / "log.csv"
    path.write_text("t,left,right\n0,1,1\n0.25,2,2\n0.5,-3,3\n0.75,1,1\n")
    extra = ["--plot", str(tmp_path / "t.png")] if plot else []
    status, _, err = cli(
        "odometry", "run", str(path), "--robot", "paper", "--out", str(tmp_path / "t.tum"), *extra
    )
    assert status == 2, err
    assert "line 4" in err and "-3" in err and "quadrature" in err, err
    assert not (tmp_path / "t.tum").exists()


def test_a_header_with_quoted_names_reads_like_a_plain_one(tmp_path):
    """pandas' to_csv(quoting=QUOTE_NONNUMERIC) and spreadsheets quote the header's names
    (RFC 4180); the log was refused as lacking the columns left,right."""
    plain, quoted = tmp_path / "plain.csv", tmp_path / "quoted.csv"
    plain.write_text("t,left,right\r\n0,1,1\r\n0.25,2,3\r\n0.5,3,3\r\n")
    quoted.write_text('"t","left","right"\r\n0,1,1\r\n0.25,2,3\r\n0.5,3,3\r\n')
    a, b = read_encoder_log(plain), read_encoder_log(quoted)
    np.testing.assert_array_equal(b.left, a.left)
    np.testing.assert_array_equal(b.right, a.right)
    np.testing.assert_array_equal(b.times, a.times)
    assert b.issues == a.issues == ()


def test_prior_polygons_with_huge_weights_are_the_same_prior_as_small_ones():
    """Weights are relative densities; 1e308 on overlapping polygons overflowed their sum and
    leaked numpy's RuntimeWarning (an error under -W error) onto the terminal."""
    from robosurvey.coverage.field import field_from_polygon, prior_from_polygons

    field = field_from_polygon(shapely.box(0, 0, 4, 3), cell_size=1.0)
    parts = [shapely.box(0, 0, 3, 3), shapely.box(1, 0, 4, 2)]
    small = prior_from_polygons(field, [(parts[0], 1.0), (parts[1], 2.0)])
    huge = prior_from_polygons(field, [(parts[0], 0.5e308), (parts[1], 1e308)])
    assert np.isfinite(huge).all()
    weights = [field.with_prior(p).grid.cell_weights() for p in (small, huge)]
    np.testing.assert_allclose(weights[1], weights[0], rtol=1e-15)


def test_a_returns_file_with_a_comment_and_blank_lines_reads_with_true_line_numbers(tmp_path):
    """Hand-measured returns are the file most likely to carry a note; a '#' line (skipped in
    logs, masks and WKT) was taken for the header, and errors named line 1 wherever it was."""
    from robosurvey.io.returns import read_return_errors

    path = tmp_path / "returns.csv"
    path.write_text(
        "# measured by tape, 15 Dec\n\ndirection,x_error_m,y_error_m\ncw,0.01,0.02\n"
        "# the second run slipped\nccw,-0.01,0.03\n"
    )
    cw, ccw = read_return_errors(path)
    np.testing.assert_array_equal(cw, [[0.01, 0.02]])
    np.testing.assert_array_equal(ccw, [[-0.01, 0.03]])
    path.write_text("# notes\n\ndirection,x,y\ncw,0,0\n")
    with pytest.raises(ValueError, match="line 3: expected columns"):
        read_return_errors(path)
    path.write_text("# notes\ndirection,x_error_m,y_error_m\n\ncw,1cm,0\n")
    with pytest.raises(ValueError, match=r"line 4: the errors must be plain numbers in metres"):
        read_return_errors(path)


# --- outputs -----------------------------------------------------------------------------
@pytest.fixture
def fake_report(monkeypatch):
    """``report`` with its computing replaced by three small files (calls counted)."""
    import robosurvey.report.build as build

    calls = []
    meta = {"meta": {"versions": {"robosurvey": "0"}}}
    files = {
        "fig4_grid.png": b"png",
        "results.json": json.dumps(meta).encode(),
        "index.html": b"new",
    }
    monkeypatch.setattr(build, "run_sections", lambda options, sections: calls.append(1))
    monkeypatch.setattr(build, "report_files", lambda report: files)
    return calls


@pytest.mark.parametrize("name", ["index.html", "results.json", "fig4_grid.png"])
def test_report_never_replaces_a_file_no_report_wrote(tmp_path, cli, fake_report, name):
    """'--out DIR: other files in it are left alone', but a user's own index.html (a web
    folder, say) was replaced by the report's with exit 0."""
    (tmp_path / name).write_text("mine")
    status, _, err = cli("report", "--out", str(tmp_path), "--quiet")
    assert status == 2 and name in err and "no robosurvey report wrote" in err, err
    assert (tmp_path / name).read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]
    if name != "fig4_grid.png":  # a fixed name is checked before any computing
        assert fake_report == []


def test_report_replaces_an_earlier_report_and_keeps_other_files(tmp_path, cli, fake_report):
    earlier = {"meta": {"versions": {"robosurvey": "0.1.0"}}}
    (tmp_path / "results.json").write_text(json.dumps(earlier))
    (tmp_path / "index.html").write_text("old")
    (tmp_path / "notes.txt").write_text("mine")
    status, _, err = cli("report", "--out", str(tmp_path), "--quiet")
    assert status == 0, err
    assert (tmp_path / "index.html").read_text() == "new"
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_a_path_file_takes_comments_and_a_wrong_file_gets_a_short_line(tmp_path, cli):
    """A path from one's own planner may start with a '#' note (refused as the header), and
    `survey --path path.geojson` (what plan writes) printed the whole GeoJSON as its 'one
    line' error."""
    noted = tmp_path / "mine.csv"
    noted.write_text("# from my planner\nrow,col\n0,0\n\n0,1\n1,1\n1,0\n")
    status, out, err = cli(
        "survey",
        "--rows",
        "2",
        "--cols",
        "2",
        "--path",
        str(noted),
        "--planners",
        "lawnmower",
        "--trials",
        "0",
    )
    assert status == 0 and "mine" in out, err
    geojson = tmp_path / "p.geojson"
    assert cli("plan", "--rows", "8", "--cols", "8", "--out", str(geojson))[0] == 0
    status, _, err = cli("survey", "--rows", "8", "--cols", "8", "--path", str(geojson))
    assert status == 2 and "plan --out path.csv" in err and len(err) < 300, err


@pytest.mark.parametrize("plot", [False, True])
def test_a_log_timed_in_microseconds_is_written_with_a_warning_naming_the_ratio(
    tmp_path, cli, plot
):
    """A microcontroller's micros() in the t column went into the TUM file as seconds (a
    0.25 s step became 250000 s) without a word."""
    seconds, micros = tmp_path / "s.csv", tmp_path / "us.csv"
    rows = [(k * 0.25, 7, 7) for k in range(8)]
    seconds.write_text("t,left,right\n" + "".join(f"{t},{a},{b}\n" for t, a, b in rows))
    micros.write_text(
        "t,left,right\n" + "".join(f"{round(t * 1e6)},{a},{b}\n" for t, a, b in rows)
    )
    extra = ["--plot", str(tmp_path / "t.png")] if plot else []
    for log, warned in ((seconds, False), (micros, True)):
        status, _, err = cli(
            "odometry",
            "run",
            str(log),
            "--robot",
            "paper",
            "--out",
            str(tmp_path / f"{log.stem}.tum"),
            *extra,
        )
        assert status == 0, err
        assert ("1e+06 times the robot's interval of 0.25 s" in err) == warned, err


def test_obstacles_over_the_whole_area_say_so_instead_of_asking_for_smaller_cells():
    from robosurvey.coverage.field import field_from_polygon
    from robosurvey.errors import InputError

    with pytest.raises(InputError, match="the obstacles cover the whole area"):
        field_from_polygon(
            shapely.box(0, 0, 4, 3), cell_size=1.0, obstacles=shapely.box(-1, -1, 5, 4)
        )
    with pytest.raises(InputError, match="use a smaller --cell"):  # a thin strip is left
        field_from_polygon(
            shapely.box(0, 0, 4, 3), cell_size=1.0, obstacles=shapely.box(0, 0.2, 4, 3)
        )


@pytest.mark.parametrize("option", ["--cells", "--plot"])
def test_field_refuses_to_write_or_draw_ten_billion_cells_before_starting(tmp_path, cli, option):
    """`field --rows 100000 --cols 100000 --cells c.csv` set out to allocate 9.3 GiB and write
    10^10 lines (--plot: 74.5 GiB), failing only if numpy's allocation did."""
    target = str(tmp_path / ("c.csv" if option == "--cells" else "c.png"))
    status, _, err = cli("field", "--rows", "100000", "--cols", "100000", option, target)
    assert status == 2 and f"field {option} of 100000 x 100000 cells needs about" in err, err
    assert list(tmp_path.iterdir()) == []
    assert cli("field", "--rows", "30", "--cols", "20", option, target)[0] == 0


@pytest.mark.parametrize("area", [None, "one.csv"])
def test_a_one_cell_path_is_valid_geojson(tmp_path, cli, area):
    """RFC 7946 (3.1.4) asks two or more positions of a LineString; a one-cell field's path
    had one, and shapely (GEOS) and GDAL refuse to read it."""
    (tmp_path / "one.csv").write_text("1\n")
    where = (
        ["--area", str(tmp_path / area), "--cell", "1m"]
        if area
        else ["--rows", "1", "--cols", "1"]
    )
    out = tmp_path / "p.geojson"
    status, _, err = cli("plan", *where, "--out", str(out))
    assert status == 0, err
    features = json.loads(out.read_text())["features"]
    shapes = [shapely.geometry.shape(f["geometry"]) for f in features]
    assert shapes[0].geom_type == "LineString" and shapes[0].length == 0
    assert [s.geom_type for s in shapes[1:]] == ["Point"]
    status, _, err = cli("plan", *where, "--format", "turns", "--out", str(out))
    assert status == 0, err
    turns = json.loads(out.read_text())["features"][0]["geometry"]
    assert shapely.geometry.shape(turns).geom_type == "LineString"


def test_a_counter_width_for_a_log_of_counts_per_interval_is_a_contradiction(tmp_path, cli):
    """Columns named left,right holding a microcontroller's running totals (a common naming)
    were integrated as counts per interval, and --counter u16 was silently ignored."""
    path = tmp_path / "log.csv"
    path.write_text("t,left,right\n0,65530,65530\n0.25,65535,65535\n0.5,4,4\n")
    out = str(tmp_path / "t.tum")
    status, _, err = cli(
        "odometry", "run", str(path), "--robot", "paper", "--counter", "u16", "--out", out
    )
    assert status == 2 and "--columns left_total=left,right_total=right" in err, err
    status, _, err = cli(
        "odometry",
        "run",
        str(path),
        "--robot",
        "paper",
        "--counter",
        "u16",
        "--columns",
        "left_total=left,right_total=right",
        "--out",
        out,
    )
    assert status == 0, err
    x = np.loadtxt(out)[:, 1]
    np.testing.assert_allclose(x[-1], 10 * PAPER_ROBOT.resolution)  # 5 + 5 pulses, wrapped


def test_a_link_into_a_missing_folder_names_that_folder(tmp_path, cli, monkeypatch):
    """A dangling link whose target's folder is missing said '. is not a folder'."""
    monkeypatch.chdir(tmp_path)
    Path("out.csv").symlink_to("nodir/x.csv")
    status, _, err = cli("plan", "--rows", "2", "--cols", "2", "--out", "out.csv")
    assert status == 2 and f"folder {tmp_path / 'nodir'} does not exist" in err, err
    Path("into").symlink_to(tmp_path / "real", target_is_directory=True)
    status, _, err = cli("plan", "--rows", "2", "--cols", "2", "--out", "into/x.csv")
    assert status == 2 and "folder into does not exist" in err, err


@pytest.mark.parametrize(
    ("text", "si"),
    [("94.356um", 94.356e-6), ("94.356 \u00b5m", 94.356e-6), ("94.356\u03bcm", 94.356e-6)],
)
def test_micrometres_are_a_length(text, si):
    """A wheel's travel per pulse is micrometres (the README's 0.094mm is 94.356 um), and
    docs/cli.md allows intervals from 1 us to 1 h, but 'um', 'us' and 'h' were unknown."""
    assert parse_length(text) == pytest.approx(si, rel=1e-15)


@pytest.mark.parametrize(("text", "si"), [("500us", 5e-4), ("500 \u00b5s", 5e-4), ("1h", 3600.0)])
def test_microseconds_and_hours_are_a_time(text, si):
    assert parse_time(text) == pytest.approx(si, rel=1e-15)


def test_the_top_level_help_says_where_to_start_and_how_sizes_are_read(cli):
    """`robosurvey --help` listed the commands only: not how to see a command's options, nor
    that a bare number is metres while --object counts cells."""
    status, out, _ = cli("--help")
    text = " ".join(out.split())
    assert status == 0 and "COMMAND --help" in text and "a bare number is metres" in text


def test_all_beside_set_names_says_all_stands_alone(cli):
    """`--sets all square-...` said "unknown OptiOdom data set 'all'", which the help offers."""
    status, _, err = cli("calibrate", "fit", "--sets", "all", "square-230620202317")
    assert status == 2 and "'all' names every shipped set" in err, err


def test_a_typographic_minus_reads_as_a_minus():
    """Copied from a PDF, '\u221215cm' (U+2212) was 'cannot read length'; it is -15 cm, and
    a robot file then says what is wrong with a negative width."""
    assert parse_length("\u22120.5m") == -0.5
    with pytest.raises(SpecError, match="width"):
        robot_from_toml(ROBOT.replace('"15cm"', '"\u221215cm"') + 'resolution = "0.544cm"\n')


def test_seconds_in_a_stamp_ns_column_are_not_called_not_a_number(tmp_path, cli):
    """'1700000000.25' under stamp_ns was refused as 'a value is not a number'."""
    path = tmp_path / "log.csv"
    path.write_text("stamp_ns,left,right\n1700000000.0,1,1\n1700000000.25,2,2\n")
    status, _, err = cli("odometry", "run", str(path), "--robot", "paper", "--out", "-")
    assert status == 2 and "stamp_ns is integer nanoseconds; seconds go in t" in err, err


def test_a_path_across_the_antimeridian_is_cut_there_in_its_geojson(tmp_path, cli):
    """Once a field across 180 degrees is read, its lawn-mower path stepped from lon 179.9996
    to -179.9998: a GIS draws that step round the whole Earth (RFC 7946, 3.1.9: cut it)."""
    east, west = TAVEUNI
    area = _geojson(tmp_path / "a.geojson", [[east], [west]], kind="MultiPolygon")
    out = tmp_path / "p.geojson"
    status, _, err = cli(
        "plan", "--area", area, "--cell", "20m", "--planner", "lawnmower", "--out", str(out)
    )
    assert status == 0, err
    features = json.loads(out.read_text())["features"]
    path = features[0]["geometry"]
    assert path["type"] == "MultiLineString" and len(path["coordinates"]) >= 2
    cells = len(features) - 1  # each cell visited once
    crossings = len(path["coordinates"]) - 1
    assert sum(map(len, path["coordinates"])) == cells + 2 * crossings
    for part in path["coordinates"]:
        lons = np.array(part)[:, 0]
        assert np.all(np.abs(lons) <= 180) and np.all(np.abs(np.diff(lons)) < 1e-3)
    ends = [(p[0], p[-1]) for p in path["coordinates"]]
    for (_, last), (first, _) in itertools.pairwise(ends):  # a cut leaves no gap
        assert abs(last[0]) == abs(first[0]) == 180 and last[1] == first[1]
    whole = shapely.geometry.shape(path)
    assert whole.geom_type == "MultiLineString"


def test_geojson_positions_with_a_measure_or_mixed_heights_read_as_the_plane(tmp_path, cli):
    """RFC 7946 lets a position hold more than x, y, z and its positions differ in length
    (an RTK survey with altitudes, a corner added by hand); such an area was 'not a GeoJSON
    geometry' (shapely's 'dimension should be 2 or 3', numpy's 'inhomogeneous shape')."""
    plane = _ring(0.0, 0.001, 0.0, 0.001)
    measured = [[lon, lat, 12.5, 7.0] for lon, lat in plane]
    mixed = [p if k % 2 else [*p, 40.0] for k, p in enumerate(plane)]
    summaries = []
    for name, ring in (("plane", plane), ("measured", measured), ("mixed", mixed)):
        status, out, err = cli(
            "field",
            "--area",
            _geojson(tmp_path / f"{name}.geojson", [ring]),
            "--cell",
            "10m",
            "--json",
            "-",
        )
        assert status == 0, err
        summaries.append(json.loads(out)["area_m2"])
    assert summaries[0] == summaries[1] == summaries[2]


def test_a_wkt_area_in_degrees_is_named_as_probably_lon_lat(tmp_path, cli):
    """WKT is read in metres; a field pasted in degrees was 'the area is 1e-06 m^2, smaller
    than one cell; use a smaller --cell', which cannot help."""
    path = tmp_path / "a.wkt"
    path.write_text(
        "POLYGON((-8.620 41.249,-8.619 41.249,-8.619 41.250,-8.620 41.250,-8.620 41.249))\n"
    )
    status, _, err = cli("field", "--area", str(path), "--cell", "5m")
    assert status == 2 and "is longitude and latitude, give the area as GeoJSON" in err, err
    path.write_text("POLYGON((0 0,0.5 0,0.5 0.5,0 0.5,0 0))\n")  # a real 0.25 m^2 area, in m
    status, _, err = cli("field", "--area", str(path), "--cell", "0.1m")
    assert status == 0, err
