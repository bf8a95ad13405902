"""``robosurvey campaign``: run, resume, summary, and every bad input as one line, exit 2,
with nothing stored changed."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from robosurvey.campaign import read_results

SMALL = """
[campaign]
study = "survey"
name = "cli-test"
[axes]
rows = [2, 3]
cols = [3, 4]
planner = ["lawnmower", "probabilistic"]
"""


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (relative path -> bytes)."""
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    return path


def test_run_then_resume_then_summarise(cli, small, tmp_path, assert_figure):
    out = tmp_path / "out"
    status, text, err = cli("campaign", "run", str(small), "--out", str(out), "--workers", "1")
    assert status == 0, err
    assert "campaign cli-test (survey): 8 cases; 8 run now (0 failed), 0 already stored" in text
    assert (out / "campaign.toml").read_text() == SMALL
    assert json.loads((out / "campaign.json").read_text())["axes"][0] == ["rows", [2, 3]]
    status, text, _ = cli("campaign", "run", str(small), "--out", str(out), "--workers", "1")
    assert status == 0 and "0 run now (0 failed), 8 already stored" in text

    status, text, _ = cli(
        "campaign", "summary", str(out), "--by", "planner", "--figures", str(tmp_path / "f")
    )
    assert status == 0
    assert "campaign cli-test (survey): 8 cases stored, 0 failed" in text
    assert "rows  planner" in text and "expected_steps" in text
    for axis in ("rows", "cols"):
        assert_figure(tmp_path / "f" / f"{axis}.png")
    status, text, _ = cli("campaign", "summary", str(out), "--json", "-")
    doc = json.loads(text)
    assert doc["cases"] == 8 and doc["failed"] == 0
    rows = {r["value"]: r for r in doc["tables"][0]["rows"]}
    frame = read_results(out)
    mean = frame[frame["rows"] == 2]["expected_steps"].mean()
    assert rows[2]["expected_steps"]["mean"] == pytest.approx(mean, rel=1e-12)
    assert rows[2]["expected_steps"]["n"] == 4


def test_summary_figures_go_into_a_folder_beside_other_files(cli, small, tmp_path):
    out = tmp_path / "out"
    assert cli("campaign", "run", str(small), "--out", str(out), "--workers", "1")[0] == 0
    figures = tmp_path / "figures"
    figures.mkdir()
    (figures / "mine.txt").write_text("mine")
    status, _, err = cli("campaign", "summary", str(out), "--figures", str(figures))
    assert status == 0, err
    assert sorted(p.name for p in figures.iterdir()) == [
        "cols.png",
        "mine.txt",
        "planner.png",
        "rows.png",
    ]
    assert (figures / "mine.txt").read_text() == "mine"
    # an output that cannot be written is refused before anything is computed or written
    status, _, err = cli("campaign", "summary", str(out), "--json", str(small / "x.json"))
    assert status == 2 and "--json" in err and len(err.strip().splitlines()) == 1


def test_studies_lists_the_parameters(cli):
    status, text, _ = cli("campaign", "studies", "umbmark")
    assert status == 0
    assert text.startswith("umbmark: ") and "  side" in text and "emax_syst_after_m" in text


def _campaign(tmp_path: Path, text: str) -> str:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize(
    ("text", "extra", "message"),
    [
        ('[campaign]\nstudy = "sweep"\n[axes]\nrows = [1]\n', [], "unknown study 'sweep'"),
        (
            '[campaign]\nstudy = "survey"\n[axes]\nplanners = ["x"]\n',
            [],
            "no parameter 'planners'",
        ),
        ('[campaign]\nstudy = "survey"\n[axes]\nrows = []\n', [], "axis rows is empty"),
        (
            '[campaign]\nstudy = "survey"\nlimit = 3\n[axes]\nrows = [2, 3]\ncols = [2, 3]\n',
            [],
            "4 cases, more than its limit of 3: pass --yes",
        ),
        ('[campaign]\nstudy = "survey"\n[axes]\nrows = [2]\n', ["--dask", "lokal"], "--dask"),
        ("\xff\xfe not text", [], "is not UTF-8 text"),
        (
            '[campaign]\nstudy = "survey"\n[axes]\nrows = [4, 100000]\ncols = [100000]\n',
            [],
            "campaign case rows=100000, cols=100000, cell=0.3, object=0.5x0.25, "
            "sensor_range=None, trials=0, area=None: a survey of 100000 x 100000 cells",
        ),
        (
            '[campaign]\nstudy = "umbmark"\n[axes]\nside = ["4m", "2000km"]\n',
            [],
            "campaign case robot=paper, side=2000000.0, runs=5, iterations=1: UMBmark",
        ),
    ],
)
def test_bad_campaigns_are_one_line_exit_2_and_create_nothing(cli, tmp_path, text, extra, message):
    path = tmp_path / "bad.toml"
    if text.startswith("\xff"):
        path.write_bytes(b"\xff\xfe not text")
    else:
        path.write_text(text)
    status, _, err = cli("campaign", "run", str(path), "--out", str(tmp_path / "out"), *extra)
    assert status == 2
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_yes_runs_a_campaign_above_its_limit(cli, tmp_path):
    text = '[campaign]\nstudy = "survey"\nlimit = 3\n[axes]\nrows = [2, 3]\ncols = [2, 3]\n'
    path = _campaign(tmp_path, text)
    status, out, _ = cli("campaign", "run", path, "--out", str(tmp_path / "o"), "--yes")
    assert status == 0 and "4 run now" in out


def test_a_folder_of_another_campaign_is_refused_and_left_as_it_was(cli, small, tmp_path):
    out = tmp_path / "out"
    assert cli("campaign", "run", str(small), "--out", str(out), "--workers", "1")[0] == 0
    before = snapshot(out)
    for other in (
        SMALL.replace('name = "cli-test"', 'name = "other"'),
        SMALL.replace('study = "survey"', 'study = "mission"'),
    ):
        status, _, err = cli("campaign", "run", _campaign(tmp_path, other), "--out", str(out))
        assert status == 2 and len(err.strip().splitlines()) == 1
        assert f"{out} holds campaign 'cli-test' (study survey)" in err
        assert snapshot(out) == before


@pytest.mark.parametrize("kind", ["file", "foreign folder", "bad manifest"])
def test_outputs_that_are_not_campaign_folders_are_refused(cli, small, tmp_path, kind):
    out = tmp_path / "out"
    if kind == "file":
        out.write_text("mine")
        message = "is a file"
    elif kind == "foreign folder":
        out.mkdir()
        (out / "notes.txt").write_text("mine")
        message = "not empty and holds no campaign"
    else:
        out.mkdir()
        (out / "campaign.json").write_text("{not json")
        message = "is not a campaign manifest"
    before = snapshot(tmp_path)
    status, _, err = cli("campaign", "run", str(small), "--out", str(out))
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["campaign", "summary", "nowhere"], "holds no campaign"),
        (["campaign", "studies", "nope"], "unknown study 'nope'"),
        (["campaign", "run", "missing.toml", "--out", "o"], "cannot read campaign file"),
        (["campaign", "run", "x.toml"], "--out"),
    ],
)
def test_other_bad_input(cli, tmp_path, argv, message, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, _, err = cli(*argv)
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1


def test_summary_by_an_unknown_axis(cli, small, tmp_path):
    out = tmp_path / "out"
    cli("campaign", "run", str(small), "--out", str(out), "--workers", "1")
    status, _, err = cli("campaign", "summary", str(out), "--by", "planer")
    assert status == 2 and "--by 'planer' is not an axis" in err


MISSIONS = """
[campaign]
study = "mission"
[fixed]
rows = 14
cols = 14
[axes]
replicate = { from = 0, to = 15 }
"""
"""16 missions of about 0.3 s each (on an idle machine): seconds on two workers."""


def test_ctrl_c_stops_a_run_that_resumes_to_the_same_rows(tmp_path):
    """The installed entry point, interrupted by SIGINT as Ctrl-C would, then resumed."""
    path = tmp_path / "c.toml"
    path.write_text(MISSIONS)
    exe = Path(sys.executable).parent / "robosurvey"
    argv = [str(exe), "campaign", "run", str(path), "--out", str(tmp_path / "out"), "--quiet"]
    process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    started = time.monotonic()  # the run records its campaign once its workers are up
    while not (tmp_path / "out" / "campaign.json").exists() and time.monotonic() - started < 30:
        time.sleep(0.05)
    time.sleep(0.8)
    assert process.poll() is None, "the campaign ended before the interrupt: make it longer"
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert "interrupted:" in err and "run the same command again to resume" in err
    assert len(err.strip().splitlines()) == 1
    partial = read_results(tmp_path / "out")
    assert len(partial) < 16 and partial["key"].is_unique
    done = subprocess.run(argv, capture_output=True, text=True, timeout=120, check=True)
    assert f"{16 - len(partial)} run now (0 failed), {len(partial)} already stored" in done.stdout
    frame = read_results(tmp_path / "out")
    assert len(frame) == 16 and frame["key"].is_unique
    assert set(partial["key"]) <= set(frame["key"])
    # nothing half-written: only finished Parquet files and the lock
    hidden = [p.name for p in (tmp_path / "out").rglob(".*")]
    assert hidden == [".lock"]
