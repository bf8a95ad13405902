"""The API refuses work too big for the machine before it starts, with the estimate, through
the same checks as the command line (robosurvey.budgets), and takes the same work that fits."""

import math
import re

import numpy as np
import pytest

from robosurvey import budgets
from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.montecarlo import simulate_detections
from robosurvey.coverage.objects import random_objects
from robosurvey.coverage.planners import plan
from robosurvey.coverage.planners.lawnmower import boustrophedon
from robosurvey.errors import InputError, ResourceError
from robosurvey.io.logs import read_encoder_log
from robosurvey.mission import run_mission
from robosurvey.odometry.simulator import RobotErrors, simulate, straight
from robosurvey.odometry.square import run_square
from robosurvey.odometry.umbmark import calibrate_simulated, simulate_runs
from robosurvey.resources import MEMORY_VARIABLE, SMALL, format_bytes, memory_cap
from robosurvey.robot import PAPER_ROBOT

TARGET = Target(dx=0.5, dy=0.25)
SMALL_GRID = Grid(rows=3, cols=4, cell_size=1.0)


@pytest.fixture
def cap(monkeypatch):
    """Plan for ``limit`` bytes whatever the machine has (ROBOSURVEY_MEMORY)."""

    def set_cap(limit: str) -> None:
        monkeypatch.setenv(MEMORY_VARIABLE, limit)

    return set_cap


def test_monte_carlo_of_1e13_objects_is_refused_with_its_estimate():
    cells = plan("lawnmower", SMALL_GRID)
    with pytest.raises(
        ResourceError,
        match=r"a Monte Carlo of 10000000000000 objects on 3 x 4 "
        r"cells needs about 146 TiB of memory",
    ):
        simulate_detections(cells, SMALL_GRID, TARGET, trials=10**13)
    # the time is refused too where the memory fits: 1e8 objects are 1.6 GB, but with 441
    # footprints within reach of each they take about 2.5 h
    grid = Grid(rows=40, cols=40, cell_size=1.0)
    with pytest.raises(ResourceError, match=r"would take about 2\.45 h \(estimated\)"):
        simulate_detections(plan("lawnmower", grid), grid, TARGET, trials=10**8, sensor_range=10.0)
    assert simulate_detections(cells, SMALL_GRID, TARGET, trials=1000, rng=1).trials == 1000


def test_the_memory_cap_moves_the_verdict(cap):
    """One size, refused or run by the memory the guard may plan for (ROBOSURVEY_MEMORY)."""
    grid = Grid(rows=1200, cols=1200, cell_size=1.0)
    cells = boustrophedon(1200, 1200)
    needed = (len(cells) + 1200 * 1200) * budgets.DETECTION_BYTES_PER_STEP
    assert needed > SMALL
    cap(f"{math.ceil(needed / 0.8 / 2**20) - 1}MiB")
    with pytest.raises(
        ResourceError,
        match=r"the exact detection model of a 1440000-step path "
        rf"on 1200 x 1200 cells needs about {format_bytes(needed)} of memory",
    ):
        detection_probabilities(cells, grid, TARGET)
    cap(f"{math.ceil(needed / 0.8 / 2**20) + 1}MiB")
    assert detection_probabilities(cells, grid, TARGET).sum() == pytest.approx(1.0)


def test_plan_on_a_huge_grid_is_refused_before_the_planner_runs():
    grid = Grid(rows=100_000, cols=100_000, cell_size=1.0)
    for name in ("lawnmower", "floodfill", "probabilistic"):
        with pytest.raises(
            ResourceError,
            match=r"a plan of 100000 x 100000 cells needs about "
            r"1\.16 TiB of memory",
        ):
            plan(name, grid)


def test_random_objects_are_refused_before_any_is_drawn():
    rng = np.random.default_rng(1)
    with pytest.raises(
        ResourceError,
        match=r"1000000000000 random objects on 3 x 4 cells "
        r"needs about 87.3 TiB",
    ):
        random_objects(SMALL_GRID, 10**12, rng)
    with pytest.raises(InputError, match="whole number >= 0, got -1"):
        random_objects(SMALL_GRID, -1, rng)
    assert random_objects(SMALL_GRID, 5, rng).shape == (5, 3)


def test_a_simulated_drive_of_1e6_km_is_refused():
    spec = PAPER_ROBOT
    with pytest.raises(
        ResourceError,
        match=r"a simulated drive of .* s \(2\.55e\+10 intervals\)"
        r" needs about 11\.9 TiB of memory",
    ):
        simulate([straight(spec, 1e9)], spec)
    assert simulate([straight(spec, 1.0)], spec).poses.shape[1] == 3


def test_umbmark_and_the_square_are_refused_before_the_first_run():
    errors = RobotErrors()
    message = r"UMBmark with 5 runs per direction of 1e\+06 m squares needs about"
    with pytest.raises(ResourceError, match=message):
        calibrate_simulated(PAPER_ROBOT, errors=errors, side=1e6)
    with pytest.raises(ResourceError, match=message):
        simulate_runs(PAPER_ROBOT, errors=errors, side=1e6)
    with pytest.raises(ResourceError, match=r"a square of 1e\+07 m needs about"):
        run_square(PAPER_ROBOT, side=1e7)
    assert len(simulate_runs(PAPER_ROBOT, errors=errors, side=0.5, runs=1)) == 2


def test_a_mission_with_1e10_objects_is_refused_before_it_plans():
    with pytest.raises(
        ResourceError,
        match=r"a mission over 3 x 4 cells with 10000000000 "
        r"objects needs about 18\.6 TiB",
    ):
        run_mission(SMALL_GRID, PAPER_ROBOT, objects=10**10)


def test_reading_a_log_too_big_for_the_memory_is_refused(tmp_path, monkeypatch):
    log = tmp_path / "log.csv"
    log.write_text("t,left,right\n" + "".join(f"{k * 0.25},1,1\n" for k in range(100)))
    assert len(read_encoder_log(log).times) > 0
    monkeypatch.setattr(budgets, "LOG_BYTES_PER_FILE_BYTE", 1e12)  # as if the file were huge
    with pytest.raises(
        ResourceError,
        match=r"reading the log '.*log\.csv' \(923 "
        r"bytes\) needs about",
    ):
        read_encoder_log(log)


@pytest.mark.parametrize(
    ("text", "count"),
    [
        ("8GiB", 8 * 2**30),
        ("8gib", 8 * 2**30),
        ("512 MiB", 512 * 2**20),
        ("16GB", 16 * 10**9),
        ("1e6", 10**6),
        ("4096B", 4096),
        ("2.5kB", 2500),
    ],
)
def test_memory_cap_reads_units(text, count):
    assert memory_cap(text) == count


@pytest.mark.parametrize("text", ["lots", "-1GiB", "0", "8 G", "inf", "nanMiB", "8GiBs"])
def test_a_bad_memory_cap_names_the_variable(text):
    with pytest.raises(
        InputError, match=rf"ROBOSURVEY_MEMORY must be a positive amount .* got '{text}'"
    ):
        memory_cap(text)


def test_the_cli_and_the_api_refuse_with_one_message(capsys):
    from robosurvey.cli import main

    assert main(["umbmark", "simulate", "--side", "1000km", "--quiet"]) == 2
    cli_line = capsys.readouterr().err.strip()
    with pytest.raises(ResourceError) as caught:
        calibrate_simulated(PAPER_ROBOT, errors=RobotErrors(), side=1e6)
    assert cli_line.endswith(str(caught.value))


def test_a_survey_too_big_is_refused_before_the_first_plan_or_exact_curve(monkeypatch):
    import robosurvey.coverage.survey as survey

    def not_reached(*args, **kwargs):
        raise AssertionError("work started before the refusal")

    monkeypatch.setattr(survey, "detection_probabilities", not_reached)
    monkeypatch.setattr(survey, "plan", not_reached)
    grid = Grid(rows=40, cols=40, cell_size=1.0)
    with pytest.raises(ResourceError, match=r"a survey of 40 x 40 cells with 100000000 Monte "):
        survey.compare_planners(grid, TARGET, trials=10**8, sensor_range=10.0)
    cells = boustrophedon(40, 40)
    with pytest.raises(ResourceError, match=r"a Monte Carlo of 100000000 objects on 40 x 40"):
        survey.evaluate_path(cells, grid, TARGET, trials=10**8, sensor_range=10.0)
    with pytest.raises(InputError, match=r"trials must be a positive integer, got 'many'"):
        survey.evaluate_path(cells, grid, TARGET, trials="many")
    monkeypatch.undo()
    assert survey.evaluate_path(cells, grid, TARGET, trials=100, rng=1).montecarlo.trials == 100


def test_a_bad_memory_cap_is_refused_even_for_small_work(cap, capsys):
    from robosurvey.cli import main

    cap("8 gigs")
    with pytest.raises(InputError, match="ROBOSURVEY_MEMORY must be"):
        plan("lawnmower", SMALL_GRID)
    assert main(["plan", "--rows", "3", "--cols", "4"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "got '8 gigs'" in err[0]
    cap("8GiB")
    assert len(plan("lawnmower", SMALL_GRID)) == 12


def test_odometry_run_refuses_a_log_too_big_to_integrate_whole(tmp_path, monkeypatch, capsys):
    """Streamed (no covariance, no figure) memory does not grow with the log; read whole it
    does, and a log too big for that is refused before anything is written."""
    from robosurvey.cli import main

    log = tmp_path / "log.csv"
    log.write_text("t,left,right\n" + "".join(f"{k * 0.25},1,2\n" for k in range(50)))
    monkeypatch.setattr(budgets, "LOG_INTEGRATED_BYTES_PER_FILE_BYTE", 1e12)
    out, png = tmp_path / "run.tum", tmp_path / "run.png"
    streamed = ["odometry", "run", str(log), "--robot", "paper", "--out", str(out)]
    assert main([*streamed, "--plot", str(png)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert re.search(
        rf"reading the log '.*log\.csv' whole \({log.stat().st_size} bytes\) needs about", err[0]
    )
    assert not out.exists() and not png.exists()
    assert main(streamed) == 0
    assert out.exists()


def test_run_campaign_refuses_a_case_too_big_before_any_runs(tmp_path):
    """The check the campaign command made is run_campaign's own: an API caller gets it too."""
    from robosurvey.campaign import run_campaign
    from robosurvey.campaign.spec import parse_campaign

    class NoRunner:
        description = "none"

        def __getattr__(self, name):
            raise AssertionError(f"a case was started ({name})")

    text = '[campaign]\nstudy = "survey"\n[axes]\nrows = [4, 100000]\ncols = [100000]\n'
    campaign = parse_campaign(text, folder=tmp_path)
    with pytest.raises(
        ResourceError,
        match=r"campaign case rows=100000, cols=100000, .*: a "
        r"survey of 100000 x 100000 cells needs about",
    ):
        run_campaign(campaign, tmp_path / "out", NoRunner())
    assert not (tmp_path / "out").exists()
