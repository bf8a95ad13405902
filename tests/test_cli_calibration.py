import json

import pytest

from robosurvey.data import optiodom_runs, optiodom_set
from robosurvey.robot import load_robot

DATA = optiodom_set("square-230620202317")
RUNS = [str(p) for p in sorted(DATA.glob("*_run-*.csv"))]


def check_umbmark_json(doc):
    for key in ("before", "after"):
        assert {"emax_syst_m", "cg_cw", "cg_ccw", "errors_cw", "errors_ccw"} <= set(doc[key])
    assert {"alpha_rad", "beta_rad", "ed", "eb", "wheel_diameters_m", "wheelbase_m", "ros"} <= set(
        doc["estimate"]
    )
    assert set(doc["estimate"]["ros"]) == {
        "left_wheel_radius_multiplier",
        "right_wheel_radius_multiplier",
        "wheel_separation_multiplier",
    }
    assert doc["improvement"] == pytest.approx(
        doc["before"]["emax_syst_m"] / doc["after"]["emax_syst_m"]
    )


def test_simulate_json_plot_and_spec(cli, tmp_path, assert_figure):
    status, out, _ = cli(
        "umbmark",
        "simulate",
        "--ed",
        "1.001",
        "--eb",
        "0.995",
        "--turns",
        "pivot",
        "--runs",
        "3",
        "--json",
        "-",
        "--plot",
        str(tmp_path / "u.png"),
        "--write-spec",
        str(tmp_path / "c.toml"),
    )
    assert status == 0
    doc = json.loads(out)
    check_umbmark_json(doc)
    assert len(doc["before"]["errors_cw"]) == 3
    assert doc["improvement"] > 8
    spec = load_robot(tmp_path / "c.toml")
    assert spec.right_scale / spec.left_scale == pytest.approx(doc["estimate"]["ed"])
    assert_figure(tmp_path / "u.png")


def test_calibrate_real_runs_and_check_the_written_spec_on_them(cli, tmp_path):
    spec_file = tmp_path / "robot.toml"
    status, out, _ = cli(
        "umbmark",
        "calibrate",
        "--runs",
        *RUNS,
        "--format",
        "optiodom",
        "--json",
        "-",
        "--write-spec",
        str(spec_file),
    )
    assert status == 0
    doc = json.loads(out)
    check_umbmark_json(doc)
    assert doc["side_m"] == 0.75
    status, out, _ = cli(
        "umbmark",
        "calibrate",
        "--runs",
        *RUNS,
        "--format",
        "optiodom",
        "--robot",
        str(spec_file),
        "--json",
        "-",
    )
    again = json.loads(out)
    assert again["before"]["emax_syst_m"] == pytest.approx(doc["after"]["emax_syst_m"], rel=1e-6)


def test_lsq_on_real_runs(cli):
    status, out, _ = cli(
        "calibrate", "lsq", "--runs", *RUNS, "--format", "optiodom", "--pieces", "4", "--json", "-"
    )
    assert status == 0
    doc = json.loads(out)
    assert doc["pieces"] == 40 and doc["cut"] == 4
    assert doc["emax_syst_after_m"] < doc["emax_syst_before_m"] / 5
    assert doc["estimate"]["wheelbase_m"] == pytest.approx(0.2013, abs=5e-4)


def test_hand_measured_errors(cli, tmp_path):
    errors = tmp_path / "e.csv"
    errors.write_text(
        "direction,x_error_m,y_error_m\ncw,-0.10,0.01\ncw,-0.11,0.0\nccw,-0.08,0.0\nCCW,-0.07,0.01\n"
    )
    argv = ["umbmark", "calibrate", "--errors", str(errors), "--side", "4m", "--json", "-"]
    status, out, _ = cli(*argv, "--robot", "paper")
    assert status == 0
    doc = json.loads(out)
    assert doc["after"] is None
    # alpha = (x_cw + x_ccw) / (-4 L) = (-0.105 - 0.075) / -16
    assert doc["estimate"]["alpha_rad"] == pytest.approx(0.18 / 16)
    # without --robot it was the paper's robot: a corrected spec of a robot the user never had
    status, out, err = cli(*argv, "--write-spec", str(tmp_path / "c.toml"))
    assert status == 2 and out == ""
    assert err.strip() == (
        "robosurvey: error: --robot is needed with --errors: the corrections and the "
        "corrected spec are of the robot that drove the squares (its wheelbase and wheels); "
        "give FILE.toml, or paper for the paper's robot"
    )
    assert not (tmp_path / "c.toml").exists()


@pytest.mark.parametrize(
    ("argv", "content", "message"),
    [
        (
            ["--side", "4"],
            "direction,x_error_m,y_error_m\ncw,0,0\nsideways,0,0\n",
            "line 3: unknown direction",
        ),
        (
            ["--side", "4"],
            "direction,x_error_m,y_error_m\nccw,0,0\nccw,0,0\n",
            "at least 1 clockwise run",
        ),
        ([], "direction,x_error_m,y_error_m\ncw,0,0\n", "--side is needed"),
        (["--side", "4"], "dir,x,y\n", "expected columns direction,x_error_m,y_error_m"),
        (
            ["--side", "4"],
            "direction,x_error_m,y_error_m\ncw,a,0\n",
            "line 2: the errors must be plain numbers in metres (0.012, -1.5e-2), got a, 0",
        ),
        (  # float() reads "1_0" as 10 (a 10 m error refused as larger than the side, not here)
            ["--side", "4"],
            "direction,x_error_m,y_error_m\ncw,1_0,0\nccw,0,0\n",
            "line 2: the errors must be plain numbers in metres (0.012, -1.5e-2), got 1_0, 0",
        ),
        (
            ["--side", "4"],
            "direction,x_error_m,y_error_m\ncw,0,2cm\nccw,0,0\n",
            "line 2: the errors must be plain numbers in metres (0.012, -1.5e-2), got 0, 2cm",
        ),
    ],
)
def test_bad_error_files(cli, tmp_path, argv, content, message):
    errors = tmp_path / "e.csv"
    errors.write_text(content)
    status, _, err = cli(
        "umbmark", "calibrate", "--errors", str(errors), *argv, "--robot", "paper"
    )
    assert status == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1


def test_bad_run_inputs(cli, tmp_path):
    status, _, err = cli("umbmark", "calibrate", "--runs", RUNS[0], "--format", "optiodom")
    assert status == 2 and "at least 1 counter-clockwise run" in err
    lonely = tmp_path / "x_run-01.csv"
    lonely.write_text("0,0,0,0,0,0\n")
    status, _, err = cli("umbmark", "calibrate", "--runs", str(lonely), "--format", "optiodom")
    assert status == 2 and "metadata" in err
    status, _, err = cli("umbmark", "calibrate", "--runs", RUNS[0])
    assert status == 2 and "--format" in err
    status, _, err = cli("umbmark", "simulate", "--ed", "0")
    assert status == 2 and "must be between 0.5 and 2" in err


DECEMBER = [
    str(p) for name in ("square-231220200045", "square-231220200048") for p in optiodom_runs(name)
]


def test_lsq_cut_at_the_motion_breaks_fits_december_squares_as_well_as_umbmark(cli):
    # each December square is 4 legs and 4 turns on the spot without stops: 8 pieces a run
    status, out, _ = cli(
        "calibrate", "lsq", "--runs", *DECEMBER, "--format", "optiodom", "--json", "-"
    )
    assert status == 0
    lsq = json.loads(out)
    assert lsq["pieces"] == 32 and lsq["cut"] == "breaks"
    assert lsq["data_sets"] == ["square-231220200045", "square-231220200048"]
    # the marker offset is not identifiable on these paths: not kept, its standard error says why
    assert not lsq["estimate"]["marker_offset_kept"]
    assert min(lsq["estimate"]["marker_offset_std_m"]) > 0.002
    status, out, err = cli(
        "umbmark", "calibrate", "--runs", *DECEMBER, "--format", "optiodom", "--json", "-"
    )
    assert status == 0 and "warning" not in err  # two clockwise and two counter-clockwise runs
    umbmark = json.loads(out)
    assert lsq["emax_syst_after_m"] < 1.05 * umbmark["after"]["emax_syst_m"]
    assert lsq["emax_syst_after_m"] < lsq["emax_syst_before_m"] / 5


def test_one_run_per_direction_calibrates_with_a_warning(cli):
    runs = [str(p) for p in optiodom_runs("square-231220200045")]
    status, out, err = cli(
        "umbmark", "calibrate", "--runs", *runs, "--format", "optiodom", "--json", "-"
    )
    assert status == 0
    assert err.count("warning: only one") == 2
    assert json.loads(out)["before"]["warnings"]
    status, _, err = cli(
        "calibrate", "lsq", "--runs", *runs, "--format", "optiodom", "--json", "-"
    )
    assert status == 0


def test_runs_of_robots_that_differ_are_refused_naming_the_parameter(cli, tmp_path):
    other = tmp_path / "square-999"
    other.mkdir()
    source = optiodom_set("square-231220200045")
    for path in source.iterdir():
        text = path.read_text()
        if path.name.endswith("_metadata.csv"):
            text = text.replace("Li,0.2", "Li,0.21")
        (other / path.name.replace("231220200045", "999")).write_text(text)
    status, _, err = cli(
        "calibrate",
        "lsq",
        "--runs",
        *RUNS[:2],
        str(other / "999_run-01.csv"),
        "--format",
        "optiodom",
    )
    assert status == 2
    assert "wheelbase Li is 0.2" in err and "0.21" in err and len(err.strip().splitlines()) == 1
    # squares of different sides pool for least squares but not for UMBmark
    status, _, err = cli(
        "umbmark", "calibrate", "--runs", *RUNS, *DECEMBER, "--format", "optiodom"
    )
    assert status == 2 and "different sides (0.75 m" in err


def test_fit_on_one_data_set_counts_it_in_the_singular(cli):
    """The summary said 'on 10 runs of 1 data sets'."""
    status, out, err = cli("calibrate", "fit", "--sets", "square-230620202317")
    assert status == 0, err
    assert f"on {len(RUNS)} runs of 1 data set:" in out
    assert "needs runs of 2 or more data sets" in out
