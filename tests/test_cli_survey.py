import json
import math
import os
import shutil
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from robosurvey.cli import main
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.planners import plan
from robosurvey.coverage.survey import evaluate_path


def test_survey_json_has_the_documented_fields(cli, tmp_path):
    status, out, _ = cli(
        "survey",
        "--rows",
        "5",
        "--cols",
        "6",
        "--cell",
        "30cm",
        "--trials",
        "3000",
        "--json",
        "-",
        "--quiet",
    )
    assert status == 0
    doc = json.loads(out)
    assert doc["grid"] == {"rows": 5, "cols": 6, "cell_size_m": 0.3}
    assert doc["object"] == {"dx_m": pytest.approx(0.15), "dy_m": pytest.approx(0.075)}
    assert [p["name"] for p in doc["planners"]] == ["lawnmower", "floodfill", "probabilistic"]
    for p in doc["planners"]:
        assert len(p["cdf"]) == p["steps"] + 1
        assert p["cdf"][-1] == pytest.approx(1.0)
        assert len(p["paper_pn"]) == 30
        assert p["efficiency"] == pytest.approx(
            doc["limit"]["expected_detection_steps"] / p["expected_detection_steps"]
        )
        lo, hi = p["montecarlo"]["ci95"]
        assert lo < p["montecarlo"]["expected_detection_steps"] < hi
        # exact and Monte Carlo agree (4 sigma of 3000 objects)
        assert abs(
            p["montecarlo"]["expected_detection_steps"] - p["expected_detection_steps"]
        ) < 2 * (hi - lo)
    assert doc["planners"][0]["turns"] == 8 and doc["planners"][0]["revisits"] == 0


def test_survey_json_records_each_planners_options_as_plan_does(tmp_path, capsys):
    """survey --json lacked the planner options plan --out and mission --json record: each
    planned entry now records them the same way (planner_record), a given path none."""
    size = ["--rows", "3", "--cols", "4"]
    path = tmp_path / "mine.csv"
    path.write_text("row,col\n0,0\n0,1\n0,2\n0,3\n1,3\n1,2\n1,1\n1,0\n2,0\n2,1\n2,2\n2,3\n")
    for options in (["--start", "0,1", "--budget", "50ms", "--beam", "7"], []):
        common = [
            *size,
            *options,
            "--trials",
            "0",
            "--planners",
            "lawnmower,floodfill,probabilistic",
        ]
        assert main(["survey", *common, "--path", str(path), "--json", "-", "--quiet"]) == 0
        entries = {e["name"]: e for e in json.loads(capsys.readouterr().out)["planners"]}
        assert set(entries) == {"lawnmower", "floodfill", "probabilistic", "mine"}
        assert "planner_options" not in entries["mine"] and "planner" not in entries["mine"]
        for name in ("lawnmower", "floodfill", "probabilistic"):
            steer = options if name == "probabilistic" else options[:2]
            out = tmp_path / f"{name}{len(options)}.json"
            assert main(["plan", *size, *steer, "--planner", name, "--out", str(out)]) == 0
            want = json.loads(out.read_text())
            got = entries[name]
            assert (got["planner"], got["planner_options"]) == (name, want["planner_options"])
        if options:
            assert entries["probabilistic"]["planner_options"] == {
                "start": [0, 1],
                "budget_s": 0.05,
                "beam": 7,
            }
            assert entries["lawnmower"]["planner_options"]["beam"] is None


def test_survey_writes_json_file_and_plot_and_prints_a_table(cli, tmp_path):
    status, out, _ = cli(
        "survey",
        "--trials",
        "0",
        "--json",
        str(tmp_path / "s.json"),
        "--plot",
        str(tmp_path / "s.png"),
    )
    assert status == 0
    assert "probabilistic" in out and "Koopman limit" in out
    assert json.loads((tmp_path / "s.json").read_text())["grid"]["rows"] == 8
    assert (tmp_path / "s.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_survey_evaluates_a_users_path(cli, tmp_path):
    path = tmp_path / "mine.csv"
    path.write_text("row,col\n0,0\n0,1\n1,1\n1,0\n")
    status, out, _ = cli(
        "survey",
        "--rows",
        "2",
        "--cols",
        "2",
        "--path",
        str(path),
        "--object",
        "0x0",
        "--trials",
        "0",
        "--json",
        "-",
    )
    assert status == 0
    (only,) = json.loads(out)["planners"]
    assert only["name"] == "mine"
    assert only["expected_detection_steps"] == pytest.approx(1.5)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["survey", "--rows", "0"], "invalid positive integer '0'"),
        (["survey", "--rows", "2.5"], "invalid positive integer '2.5'"),
        (["survey", "--cell=-3cm"], "invalid cell size '-3cm'"),
        (["survey", "--range", "0"], "invalid length '0'"),
        (["survey", "--object", "0.5by0.25"], "--object must look like"),
        (["survey", "--object", "9x1"], "larger than"),
        (["survey", "--trials", "-1"], "invalid count"),
        (["survey", "--planners", "lawnmower,zigzag"], "unknown planner 'zigzag'"),
        (["plan", "--planner", "zigzag"], "unknown planner 'zigzag'"),
        (["survey", "--robot", "nosuch"], "preset"),
        (["umbmark", "simulate", "--eb", "nan"], "invalid ratio 'nan': must be finite"),
        (["umbmark", "simulate", "--slip", "0.5"], "invalid slip '0.5': must be in [0, 0.5)"),
        (["mission", "--ed", "0"], "invalid ratio '0': must be between 0.5 and 2"),
        (["mission", "--slip", "lots"], "invalid slip 'lots': expected a number"),
        (["mission", "--bump-rate", "-1"], "invalid probability '-1': must be in [0, 1]"),
        (
            ["odometry", "run", "x.csv", "--robot", "paper", "--out", "y.tum", "--max-gap", "0s"],
            "invalid duration '0s': must be positive",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(cli, argv, message):
    status, _, err = cli(*argv)
    assert status == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("row,col\n0,0\n0,1\n1,2\n", "line 4: cell (1, 2) is not a 4-neighbour"),
        ("row,col\n0,0\n0,1\n0,x\n", "line 4: expected integer row,col"),
        ("r,c\n0,0\n", "expected columns row,col"),
        ("row,col\n0,0\n1,0\n2,0\n", "line 4: cell (2, 0) is outside"),
    ],
)
def test_bad_path_files_name_the_line(cli, tmp_path, content, message):
    path = tmp_path / "p.csv"
    path.write_text(content)
    status, _, err = cli(
        "survey", "--rows", "2", "--cols", "3", "--path", str(path), "--trials", "0"
    )
    assert status == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1


def test_plan_writes_csv_and_json_that_read_back(cli, tmp_path, assert_figure):
    status, _, _ = cli(
        "plan",
        "--rows",
        "3",
        "--cols",
        "4",
        "--planner",
        "floodfill",
        "--out",
        str(tmp_path / "p.csv"),
        "--plot",
        str(tmp_path / "p.png"),
    )
    assert status == 0
    lines = (tmp_path / "p.csv").read_text().splitlines()
    assert lines[0] == "step,row,col,x_m,y_m"
    assert lines[1] == "0,0,0,0.15,0.15"
    assert len(lines) == 13
    assert_figure(tmp_path / "p.png")
    # the CSV is a valid --path input
    status, out, _ = cli(
        "survey",
        "--rows",
        "3",
        "--cols",
        "4",
        "--path",
        str(tmp_path / "p.csv"),
        "--trials",
        "0",
        "--json",
        "-",
    )
    assert status == 0 and json.loads(out)["planners"][0]["steps"] == 11
    status, _, _ = cli("plan", "--rows", "3", "--cols", "4", "--out", str(tmp_path / "p.json"))
    doc = json.loads((tmp_path / "p.json").read_text())
    assert doc["planner"] == "probabilistic"
    np.testing.assert_allclose(doc["xy_m"][0], [0.15, 0.15])


def test_installed_entry_point_runs():
    exe = shutil.which("robosurvey")
    cmd = [exe] if exe else [sys.executable, "-m", "robosurvey"]
    out = subprocess.run(
        [*cmd, "plan", "--rows", "2", "--cols", "2", "--planner", "lawnmower"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.splitlines()[1:] == [
        "0,0,0,0.15,0.15",
        "1,0,1,0.45,0.15",
        "2,1,1,0.45,0.45",
        "3,1,0,0.15,0.45",
    ]
    bad = subprocess.run([*cmd, "survey", "--rows", "x"], capture_output=True, text=True)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


def test_a_single_cell_area_has_no_efficiency_and_still_writes_valid_json(cli):
    status, out, _ = cli("survey", "--rows", "1", "--cols", "1", "--trials", "10", "--json", "-")
    assert status == 0
    (first, *_) = json.loads(out)["planners"]
    assert first["expected_detection_steps"] == 0.0
    assert first["efficiency"] is None


def test_files_are_written_with_ordinary_permissions(tmp_path):
    out = tmp_path / "p.csv"
    old = os.umask(0o022)
    try:
        assert main(["plan", "--rows", "2", "--cols", "2", "--out", str(out)]) == 0
    finally:
        os.umask(old)
    assert out.stat().st_mode & 0o777 == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["p.csv"]  # no temporary file left behind


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["plan", "--rows", "4", "--cols", "5", "--start", "4,0"], "outside the 4x5 grid"),
        (["plan", "--start", "1;2"], "invalid start '1;2': expected ROW,COL"),
        (["survey", "--start=-1,0", "--trials", "0"], "start cell (-1, 0) is outside"),
        (["plan", "--budget", "-2"], "invalid time budget '-2': must be at least 0"),
        (["plan", "--beam", "-1"], "invalid count '-1'"),
        (["plan", "--beam", "100000"], "beam must be a whole number from 0 to 65536"),
        (["plan", "--format", "points"], "invalid choice: 'points'"),
    ],
)
def test_bad_starts_budgets_and_formats_are_refused_and_nothing_is_written(
    cli, tmp_path, argv, message
):
    out = tmp_path / "p.csv"
    status, _, err = cli(*argv, "--out" if argv[0] == "plan" else "--json", str(out))
    assert status == 2
    assert message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_plan_from_a_start_and_as_turn_points(cli, tmp_path):
    status, _, _ = cli(
        "plan", "--rows", "4", "--cols", "6", "--planner", "lawnmower", "--start", "3,5",
        "--out", str(tmp_path / "cells.csv"),
    )  # fmt: skip
    assert status == 0
    cells = np.loadtxt(tmp_path / "cells.csv", delimiter=",", skiprows=1)[:, 1:3].astype(int)
    assert cells[0].tolist() == [3, 5] and len(cells) == 24
    status, _, _ = cli(
        "plan", "--rows", "4", "--cols", "6", "--planner", "lawnmower", "--start", "3,5",
        "--format", "turns", "--out", str(tmp_path / "turns.csv"),
    )  # fmt: skip
    assert status == 0
    lines = (tmp_path / "turns.csv").read_text().splitlines()
    assert lines[0] == "point,row,col,x_m,y_m"
    points = np.array([[int(v) for v in line.split(",")[1:3]] for line in lines[1:]])
    # two turn points a strip, and exactly the corners where the cell path turns
    assert len(points) == 8
    moves = np.diff(cells, axis=0)
    turning = 1 + np.flatnonzero(np.any(moves[1:] != moves[:-1], axis=1))
    assert points[1:-1].tolist() == cells[turning].tolist()
    status, _, _ = cli(
        "plan", "--rows", "5", "--cols", "6", "--format", "turns", "--start", "auto",
        "--out", str(tmp_path / "turns.geojson"),
    )  # fmt: skip
    assert status == 0
    doc = json.loads((tmp_path / "turns.geojson").read_text())
    assert doc["features"][0]["geometry"]["type"] == "LineString"


@pytest.mark.parametrize("cells", [1, 2, 6])
def test_a_partial_path_reports_coverage_and_detection_but_no_efficiency(cli, tmp_path, cells):
    # a path over 1, 2 or 6 of 30 cells: it may miss the object, so its E[T] is a mean over
    # the objects it finds and comparing it with the exhaustive-search limit means nothing
    walk = [(0, c) for c in range(cells)]
    path = tmp_path / "partial.csv"
    path.write_text("row,col\n" + "".join(f"{r},{c}\n" for r, c in walk))
    status, out, err = cli(
        "survey", "--rows", "5", "--cols", "6", "--path", str(path), "--trials", "0",
        "--json", "-",
    )  # fmt: skip
    assert status == 0
    (mine,) = json.loads(out)["planners"]
    assert mine["efficiency"] is None and mine["efficiency_time"] is None
    assert 0 < mine["detection_probability"] < 1
    assert mine["coverage"] == pytest.approx(cells / 30)
    assert "explores only part of the area" in err  # the table goes to stderr with --json -
    status, out, _ = cli("survey", "--rows", "5", "--cols", "6", "--trials", "0")
    assert all(
        "-" not in line.split()[7] for line in out.splitlines()[2:5]
    )  # every planner's path explores everything and has an efficiency


def test_efficiency_is_reported_for_a_uniform_object_only():
    # Koopman's limit assumes a uniform object: a flat prior keeps the efficiency (and the
    # same number), a prior dense at the start loses it (the lawn mower would beat the limit)
    grid = Grid(rows=6, cols=6, cell_size=0.3)
    target = Target.in_cells(0.5, 0.5, cell_size=0.3)
    cells = plan("lawnmower", grid)
    uniform = evaluate_path(cells, grid, target)
    flat = evaluate_path(cells, replace(grid, prior=np.full((6, 6), 2.5)), target)
    dense = np.ones((6, 6))
    dense[0, :] = 50.0
    skewed = evaluate_path(cells, replace(grid, prior=dense), target)
    assert 0.5 < uniform.efficiency < 1.2
    assert flat.efficiency == pytest.approx(uniform.efficiency, rel=1e-12)
    limit = uniform.efficiency * uniform.expected_steps
    assert skewed.expected_steps < limit  # it beats Koopman's "limit" ...
    assert math.isnan(skewed.efficiency) and math.isnan(skewed.efficiency_time)  # ... so none


@pytest.mark.parametrize("skewed", [False, True])
def test_the_figure_labels_koopman_as_no_bound_under_a_prior(skewed):
    from robosurvey.coverage.survey import compare_planners
    from robosurvey.plot.coverage import comparison_figure

    prior = np.ones((5, 5))
    prior[0] = 9.0 if skewed else 1.0
    grid = Grid(rows=5, cols=5, cell_size=0.3, prior=prior)
    comparison = compare_planners(grid, Target.in_cells(0.5, 0.5, cell_size=0.3))
    legend = comparison_figure(comparison).axes[0].get_legend()
    labels = [text.get_text() for text in legend.get_texts()]
    koopman = [label for label in labels if label.startswith("Koopman")]
    assert len(koopman) == 1
    assert ("no bound under the prior" in koopman[0]) is skewed  # a flat prior is uniform


def test_the_planners_time_budget_takes_a_unit(cli, tmp_path):
    """``--budget`` is a time like ``--max-gap``: ``500ms`` (it took only a bare number)."""
    from robosurvey.cli.common import time_budget

    assert time_budget("500ms") == 0.5 and time_budget("2") == 2.0 and time_budget("0") == 0.0
    status, _, err = cli("plan", "--rows", "4", "--cols", "4", "--budget", "50ms", "--out", "-")
    assert status == 0, err


def test_budget_and_beam_go_to_the_planner_that_improves_and_zero_is_any_planners():
    """plan() holds the rule the command line held: a budget or beam for a planner without an
    improvement step is refused (it was ignored by the API); 0, no improvement, is what every
    planner does; a comparison steers the probabilistic planner and plans the others as
    they are."""
    from robosurvey.coverage.planners import IMPROVING, improvement
    from robosurvey.coverage.survey import compare_planners
    from robosurvey.errors import InputError

    grid, target = Grid(rows=4, cols=5, cell_size=1.0), Target(dx=0.5, dy=0.25)
    for name in ("lawnmower", "floodfill"):
        with pytest.raises(InputError, match=f"beam 8 steers .*; the {name} planner has none"):
            plan(name, grid, target, beam=8)
        assert np.array_equal(plan(name, grid, target, beam=0, budget=0), plan(name, grid, target))
    assert {"probabilistic"} == IMPROVING and improvement("lawnmower", beam=8) == {}
    beams = {b: plan("probabilistic", grid, target, beam=b) for b in (0, 64)}
    assert not np.array_equal(beams[0], beams[64])  # the beam shows in the path
    for b, walk in beams.items():
        both = compare_planners(grid, target, planners=["lawnmower", "probabilistic"], beam=b)
        assert (
            both.evaluations[0].shape
            == evaluate_path(plan("lawnmower", grid, target), grid, target).shape
        )
        assert np.array_equal(both.evaluations[0].cells, plan("lawnmower", grid, target))
        assert np.array_equal(both.evaluations[1].cells, walk)


def test_an_area_of_an_unknown_file_type_names_every_type_an_area_takes(cli, tmp_path):
    """A mask (.csv, .npy) is an area too: the error listed only the polygon files."""
    area = tmp_path / "field.txt"
    area.write_text("POLYGON ((0 0, 10 0, 10 10, 0 10, 0 0))\n")
    status, out, err = cli("field", "--area", str(area), "--cell", "1m")
    assert status == 2 and out == ""
    assert err.strip() == (
        f"robosurvey: error: area {str(area)!r}: unknown file type '.txt'; use .geojson, .json, "
        ".wkt, .csv, .npy"
    )
    mask = tmp_path / "mask.csv"
    mask.write_text("1,1\n1,1\n")
    status, _, err = cli("field", "--area", str(mask), "--obstacles", str(mask), "--cell", "1m")
    assert status == 2
    assert "unknown file type '.csv'; use .geojson, .json, .wkt" in err  # obstacles: polygons


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (  # a path written by another tool without a header
            "0,0\n0,1\n1,1\n",
            "line 1: the path starts with numbers (0,0), not a header; add a first line row,col",
        ),
        (  # numbers a spreadsheet wrote as floats are no header either
            "0.0, 1e0\n0,1\n",
            "line 1: the path starts with numbers (0.0,1e0), not a header; add a first line",
        ),
        (  # int() reads "1_0" as 10, which on this grid is a cell
            "row,col\n0,0\n0,1\n1,1\n1,1_0\n",
            "line 5: expected integer row,col, got '1,1_0'",
        ),
    ],
)
def test_a_path_file_is_read_plainly_and_named_when_it_has_no_header(
    cli, tmp_path, content, message
):
    path = tmp_path / "path.csv"
    path.write_text(content)
    status, out, err = cli("survey", "--rows", "12", "--cols", "12", "--path", str(path))
    assert status == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1
