import json

import pytest

from robosurvey.data import optiodom_set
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
        "calibrate", "lsq", "--runs", *RUNS, "--format", "optiodom", "--json", "-"
    )
    assert status == 0
    doc = json.loads(out)
    assert doc["pieces"] == 40
    assert doc["emax_syst_after_m"] < doc["emax_syst_before_m"] / 5
    assert doc["estimate"]["wheelbase_m"] == pytest.approx(0.2013, abs=5e-4)


def test_hand_measured_errors(cli, tmp_path):
    errors = tmp_path / "e.csv"
    errors.write_text(
        "direction,x_error_m,y_error_m\ncw,-0.10,0.01\ncw,-0.11,0.0\nccw,-0.08,0.0\nCCW,-0.07,0.01\n"
    )
    status, out, _ = cli(
        "umbmark", "calibrate", "--errors", str(errors), "--side", "4m", "--json", "-"
    )
    assert status == 0
    doc = json.loads(out)
    assert doc["after"] is None
    # alpha = (x_cw + x_ccw) / (-4 L) = (-0.105 - 0.075) / -16
    assert doc["estimate"]["alpha_rad"] == pytest.approx(0.18 / 16)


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
            "direction,x_error_m,y_error_m\ncw,0,0\nccw,0,0\nccw,0,0\n",
            "at least 2 clockwise runs",
        ),
        ([], "direction,x_error_m,y_error_m\ncw,0,0\n", "--side is needed"),
        (["--side", "4"], "dir,x,y\n", "expected columns direction,x_error_m,y_error_m"),
        (
            ["--side", "4"],
            "direction,x_error_m,y_error_m\ncw,a,0\n",
            "line 2: the errors must be numbers",
        ),
    ],
)
def test_bad_error_files(cli, tmp_path, argv, content, message):
    errors = tmp_path / "e.csv"
    errors.write_text(content)
    status, _, err = cli("umbmark", "calibrate", "--errors", str(errors), *argv)
    assert status == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1


def test_bad_run_inputs(cli, tmp_path):
    status, _, err = cli("umbmark", "calibrate", "--runs", RUNS[0], "--format", "optiodom")
    assert status == 2 and "at least 2" in err
    lonely = tmp_path / "x_run-01.csv"
    lonely.write_text("0,0,0,0,0,0\n")
    status, _, err = cli("umbmark", "calibrate", "--runs", str(lonely), "--format", "optiodom")
    assert status == 2 and "metadata" in err
    status, _, err = cli("umbmark", "calibrate", "--runs", RUNS[0])
    assert status == 2 and "--format" in err
    status, _, err = cli("umbmark", "simulate", "--ed", "0")
    assert status == 2 and "must be between 0.5 and 2" in err
