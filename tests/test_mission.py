import argparse
import json
import math

import numpy as np
import pytest

from robosurvey.cli import main
from robosurvey.coverage.grid import Grid, world_from_cells
from robosurvey.coverage.objects import objects_meet_boxes
from robosurvey.coverage.planners import plan
from robosurvey.mission import path_moves, path_waypoints, run_mission, started_on_the_clock
from robosurvey.odometry.bounds import interval_error_bound
from robosurvey.odometry.simulator import (
    MIXED,
    STOP,
    RobotErrors,
    odometry_driven_program,
    simulate,
)
from robosurvey.odometry.uncertainty import CovarianceOdometry
from robosurvey.odometry.waypoints import waypoint_program
from robosurvey.robot import PAPER_ROBOT
from test_waypoints import assert_on_its_tracks

GRID = Grid(rows=8, cols=8, cell_size=0.3)


@pytest.mark.parametrize("turns", ["pivot", "spin"])
def test_compensated_turns_keep_the_robot_on_its_tracks(turns):
    grid = Grid(rows=3, cols=4, cell_size=0.3)
    cells = plan("lawnmower", grid)
    moves = path_moves(cells, grid, PAPER_ROBOT, turns=turns)
    if turns == "pivot":
        w = PAPER_ROBOT.wheel_separation
        assert moves[0] == ("straight", pytest.approx(3 * 0.3 - w / 2))
        assert moves[2] == ("straight", pytest.approx(0.3 - w))
    start = world_from_cells(cells[:1], grid)[0]
    program = odometry_driven_program(moves, PAPER_ROBOT, stopping="interpolated")
    sim = simulate(program, PAPER_ROBOT, pose=(start[0], start[1], 0.0))
    assert_on_its_tracks(sim, cells, grid)


def centre_line_offsets(result):
    """Distance [m] of the true axle centre from the centre line of its leg (the row's when
    it heads along x, the column's along y), at the samples inside straight stretches."""
    s = result.grid.cell_size
    poses = result.simulation.poses[1:][result.simulation.movements == 1]
    along_x = np.abs(np.cos(poses[:, 2])) > np.abs(np.sin(poses[:, 2]))
    across = np.where(along_x, poses[:, 1], poses[:, 0]) / s - 0.5
    return np.abs(across - np.round(across)) * s


def plan_detects(result):
    """Which of the mission's objects the plan's cell model detects: those meeting the node
    square (half side R) of a cell the path visits (docs/surveying.md)."""
    objects = np.array([o.object for o in result.objects])
    s, reach = result.grid.cell_size, result.grid.cell_size / 2
    centres = (np.unique(result.cells, axis=0)[:, ::-1] + 0.5) * s
    hits = objects_meet_boxes(
        objects[:, None, :2] - centres[None], objects[:, 2], result.target, (reach, reach)
    )
    return hits.any(axis=1)


# the turn to head for a waypoint is ended at the nearest pulse of one wheel: the heading is
# off by at most half a pulse's turn, R / 2W, over a leg of at most a cell, and the next
# waypoint is aimed at from where the robot is (the estimate, exact at every stop when the
# wheels are in step): the true track stays within s R / 2W of its centre line
ON_LINE = 0.3 * PAPER_ROBOT.resolution / (2 * PAPER_ROBOT.wheel_separation)


@pytest.mark.parametrize("planner", ["probabilistic", "lawnmower"])
@pytest.mark.parametrize("size", [8, 16])
def test_closed_loop_missions_stay_on_the_centre_lines_and_find_what_the_plan_detects(
    planner, size
):
    grid = Grid(rows=size, cols=size, cell_size=0.3)
    result = run_mission(grid, PAPER_ROBOT, planner=planner, objects=200, curve_objects=10, rng=4)
    offsets = centre_line_offsets(result)
    assert offsets.max() <= ON_LINE * 1.02  # measured: up to 0.99 ON_LINE (0.544 cm)
    # every cell the plan visits is swept as when the plan is driven exactly (centre lines,
    # compensated turns, no quantization), which leaves only the pivots' outer corners
    assert len(result.missed_cells) == 0
    # measured, explored / the plan driven exactly: probabilistic 8 x 8 99.29 / 99.37 %,
    # 16 x 16 99.74 / 99.77 %; lawnmower 99.10 / 99.12 %, 99.56 / 99.55 %. Open loop falls
    # 4.1 and 15.6 points short (next test)
    assert result.explored_fraction == pytest.approx(result.planned_fraction, abs=2e-3)
    moves = np.diff(result.cells, axis=0)
    cross = moves[:-1, 0] * moves[1:, 1] - moves[:-1, 1] * moves[1:, 0]
    pivots = np.sum(cross != 0)  # 90-degree turns
    corner = 4 / 64  # the 4 of a cell's 8 x 8 samples in its outer W/2 x W/2 corner
    assert result.planned_fraction >= 1 - pivots * corner / grid.rows / grid.cols
    found = np.array([o.detected for o in result.objects])
    detected = plan_detects(result)
    assert detected.all()  # the plans cover the area
    np.testing.assert_array_equal(found, detected)


# the closed-loop test's scenario driven open loop (the default planner, seed 4, 200 objects):
# the same checks fail. Measured, closed loop / open loop: 8 x 8 explored 99.29 / 95.24 %
# (the plan driven exactly 99.37 %), off the centre lines at most 0.89 / 17.5 ON_LINE, 0 / 0
# cells missed, 200 / 200 objects found; 16 x 16 explored 99.74 / 84.13 % (plan 99.77 %), off
# the lines 0.94 / 27.5 ON_LINE, 0 / 16 cells missed, 200 / 198 objects found
@pytest.mark.parametrize(("size", "shortfall", "missed"), [(8, 0.03, 0), (16, 0.1, 10)])
def test_the_open_loop_program_drifts_off_the_centre_lines_and_misses_objects(
    size, shortfall, missed
):
    grid = Grid(rows=size, cols=size, cell_size=0.3)
    result = run_mission(
        grid, PAPER_ROBOT, objects=200, curve_objects=10, rng=4, drive="open-loop"
    )
    assert centre_line_offsets(result).max() > 10 * ON_LINE  # closed loop: <= 1.02 ON_LINE
    assert result.explored_fraction < result.planned_fraction - shortfall  # closed: 2e-3
    found = np.array([o.detected for o in result.objects])
    if size == 16:  # on 8 x 8 the missing area holds none of the 200 objects
        assert len(result.missed_cells) > missed
        assert found.sum() < plan_detects(result).sum() == len(found)


def quantization_bound(result, k):
    """What encoder quantization alone allows at sample k (no systematic or random error).

    Counts are floors of the true rotation, so each wheel's count is less than one pulse off
    and the heading less than R / W off, at every instant, without accumulating. A heading
    off by R / W displaces everything driven with it: at most s R / W over the distance s
    driven so far (one pulse of difference between the wheels persisting along a leg). The
    travel error (under R) changes direction with every turn: R (1 + total turn). Intervals
    that mix a turn and a straight stretch are not constant-curvature arcs: eq. 16's bound,
    with the correct kinematics, each. The sensor's reading (at most R_s sqrt 2 from the
    robot) is turned by the heading error too.
    """
    sim = result.simulation
    r, w = PAPER_ROBOT.resolution, PAPER_ROBOT.wheel_separation
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(sim.poses[:, :2], axis=0).T))])
    turned = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(sim.poses[:, 2])))])
    mixed = np.concatenate([[0], np.cumsum(sim.movements == MIXED)])
    lever = result.grid.cell_size / 2 * math.sqrt(2)
    e_max = interval_error_bound(PAPER_ROBOT, kinematics="correct").emax
    return (travelled[k] + lever) * r / w + r * (1 + turned[k]) + mixed[k] * e_max


def reporting(result):
    times = result.simulation.times
    out = []
    for o in result.objects:
        if o.detected:
            k = int(np.argmin(np.abs(times - o.detection_time)))
            out.append((k, o.error))
    return out


def test_without_errors_objects_are_reported_within_the_quantization_bound():
    result = run_mission(GRID, PAPER_ROBOT, objects=60, method="exact", rng=3)
    found = reporting(result)
    assert len(found) >= 55
    errors = np.array([e for _, e in found])
    bounds = np.array([quantization_bound(result, k) for k, _ in found])
    assert np.all(errors <= bounds)
    assert errors.max() > 0  # quantization does show
    # a first-order method is not held by it: its error grows with every turn
    euler = run_mission(GRID, PAPER_ROBOT, objects=60, method="recursive-half", rng=3)
    assert any(e > quantization_bound(euler, k) for k, e in reporting(euler))


def test_unequal_wheels_make_the_reporting_error_grow_with_distance():
    result = run_mission(GRID, PAPER_ROBOT, objects=80, errors=RobotErrors(ed=1.003), rng=5)
    found = sorted(reporting(result))
    errors = np.array([e for _, e in found])
    third = len(errors) // 3
    assert errors[-third:].mean() > 3 * errors[:third].mean()
    d = result.to_dict()
    assert d["drift"]["max_m"] > 0.2
    assert d["explored"]["true_fraction"] < d["explored"]["plan_fraction"]


def test_mission_json(capsys, tmp_path, assert_figure):
    status = main(
        [
            "mission",
            "--rows",
            "5",
            "--cols",
            "6",
            "--objects",
            "5",
            "--ed",
            "1.002",
            "--json",
            "-",
            "--plot",
            str(tmp_path / "m.png"),
        ]
    )
    assert status == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["objects"]) == 5
    assert {"detected", "detection_time_s", "true_xy_m", "reported_xy_m", "error_m"} <= set(
        doc["objects"][0]
    )
    assert {"final_m", "max_m"} == set(doc["drift"])
    assert len(doc["curves"]["plan"]["cdf"]) == len(doc["curves"]["plan"]["time_s"])
    assert doc["curves"]["true"]["cdf"][-1] <= 1
    assert_figure(tmp_path / "m.png")


def test_mission_takes_the_planning_options_of_plan(capsys, monkeypatch):
    """mission lacked --budget and --beam; they now come from the same code as plan's
    (cli/planning.py) and reach the planner, with the same refusal for a planner without an
    improvement step."""
    import robosurvey.mission as mission_module
    from robosurvey.cli import build_parser

    def options(command):
        sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
        parser = sub.choices[command]
        return {o: a.help for a in parser._actions for o in a.option_strings}

    for option in ("--start", "--budget", "--beam"):
        assert options("mission")[option] == options("plan")[option] == options("survey")[option]
    seen = []

    def planned(*args, **kwargs):
        seen.append(kwargs)
        return plan(*args, **kwargs)

    monkeypatch.setattr(mission_module, "plan", planned)
    argv = ["mission", "--rows", "3", "--cols", "4", "--objects", "1", "--quiet"]
    assert main([*argv, "--budget", "500ms", "--beam", "7"]) == 0
    assert (seen[-1]["budget"], seen[-1]["beam"]) == (0.5, 7)
    assert main(argv) == 0
    assert (seen[-1]["budget"], seen[-1]["beam"]) == (None, None)
    capsys.readouterr()
    assert main([*argv, "--planner", "lawnmower", "--beam", "7"]) == 2
    assert capsys.readouterr().err.strip() == (
        "robosurvey: error: --beam steers the probabilistic planner's improvement step; the "
        "lawnmower planner has none"
    )


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--planner", "zigzag"], "unknown planner"),
        (["--method", "kalman"], "unknown odometry method"),
        (["--cell", "10cm"], "turns on one wheel need cells longer"),
        (["--objects", "-1"], "invalid count"),
    ],
)
def test_mission_bad_input(capsys, argv, message):
    assert main(["mission", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_a_umbmark_calibrated_robot_reports_objects_better():
    from robosurvey.odometry.umbmark import calibrate_simulated

    errors = RobotErrors(ed=1.001, eb=0.995)
    calibrated = calibrate_simulated(
        PAPER_ROBOT, errors=errors, turns="pivot", iterations=3
    ).corrected
    raw = run_mission(GRID, PAPER_ROBOT, errors=errors, objects=40, rng=2).to_dict()
    fixed = run_mission(
        GRID, calibrated, truth=PAPER_ROBOT, errors=errors, objects=40, rng=2
    ).to_dict()
    assert fixed["reporting_error_m"]["mean"] < raw["reporting_error_m"]["mean"] / 4
    assert fixed["drift"]["max_m"] < raw["drift"]["max_m"] / 4


def test_reports_carry_95_percent_ellipses_that_hold_the_objects():
    # the simulated robot's wheel noise is the one it assumes: its ellipses hold most objects;
    # assuming 30x less noise, they hold few (the rule can come out either way)
    grid = Grid(rows=5, cols=6, cell_size=0.3)
    k = 1e-4
    counts = {"matched": [0, 0], "too small": [0, 0]}
    for seed in range(5):
        for name, assumed in (("matched", k), ("too small", k / 30)):
            result = run_mission(
                grid,
                PAPER_ROBOT,
                planner="lawnmower",
                errors=RobotErrors(wheel_noise=k),
                wheel_noise=assumed,
                objects=40,
                curve_objects=10,
                rng=seed,
            )
            inside, found = result.ellipse_coverage
            counts[name][0] += inside
            counts[name][1] += found
    matched, small = (counts[n][0] / counts[n][1] for n in ("matched", "too small"))
    assert counts["matched"][1] > 150
    assert 0.9 <= matched <= 1.0 and small < 0.5
    doc = result.to_dict()
    found = [o for o in doc["objects"] if o["detected"]]
    for o in found:  # a point at the start pose, where nothing has been driven yet
        major, minor = o["ellipse_95"]["semi_major_m"], o["ellipse_95"]["semi_minor_m"]
        assert major >= minor > 0 if o["detection_time_s"] > 0 else major == minor == 0
    assert doc["ellipse_coverage"]["found"] == len(found)
    # without a wheel noise, no covariance and no ellipses
    plain = run_mission(grid, PAPER_ROBOT, objects=5, curve_objects=10, rng=1)
    assert plain.ellipse_coverage is None and plain.to_dict()["ellipse_coverage"] is None
    assert plain.objects[0].to_dict()["ellipse_95"] is None


def test_the_missions_ellipses_in_one_pass_are_each_reports_own():
    # the whole mission's ellipses and inside tests (one eigen-decomposition of all found
    # objects) against each report's own, one object at a time, on a real mission with
    # wheel noise and objects left unfound
    result = run_mission(
        GRID,
        PAPER_ROBOT,
        errors=RobotErrors(wheel_noise=1e-4, ed=1.002),
        wheel_noise=1e-4,
        objects=2000,
        curve_objects=10,
        rng=3,
    )
    found = [o for o in result.objects if o.detected]
    assert len(found) < len(result.objects) and len(found) > 1500
    one_by_one = np.array([(e.major, e.minor, e.angle) for o in found if (e := o.ellipse)])
    np.testing.assert_allclose(result.ellipses, one_by_one, rtol=0, atol=1e-12)
    held = [o.inside for o in found]
    assert 0 < sum(held) < len(found)  # both kinds occur, so the order is checked
    assert result.ellipse_coverage == (sum(held), len(found))
    doc = result.to_dict()
    assert doc["ellipse_coverage"]["inside"] == sum(held)
    for mine, own in zip(doc["objects"], (o.to_dict() for o in result.objects), strict=True):
        assert mine.keys() == own.keys()
        assert mine["inside_ellipse_95"] is own["inside_ellipse_95"]
        if own["ellipse_95"] is None:
            assert mine["ellipse_95"] is None
            continue
        for key, value in own["ellipse_95"].items():
            assert mine["ellipse_95"][key] == pytest.approx(value, rel=0, abs=1e-12)
        assert {k: v for k, v in mine.items() if k != "ellipse_95"} == {
            k: v for k, v in own.items() if k != "ellipse_95"
        }
    assert sum(o["ellipse_95"] is None for o in doc["objects"]) == len(result.objects) - len(found)


def test_a_mission_starts_where_it_is_told(tmp_path, capsys):
    result = run_mission(GRID, PAPER_ROBOT, start=(3, 4), objects=3, curve_objects=10, rng=1)
    assert result.cells[0].tolist() == [3, 4] and result.to_dict()["start_cell"] == [3, 4]
    start = world_from_cells(result.cells[:1], GRID)[0]
    np.testing.assert_allclose(result.simulation.poses[0, :2], start, rtol=0, atol=1e-12)
    out = tmp_path / "m.json"
    argv = ["mission", "--start", "3,4", "--objects", "3", "--quiet", "--json", str(out)]
    assert main(argv) == 0
    assert json.loads(out.read_text())["start_cell"] == [3, 4]
    # a negative cell is a value, not an option: the start's own one-line error
    assert main(["mission", "--start", "-1,4"]) == 2
    err = capsys.readouterr().err
    assert err == "robosurvey: error: start cell (-1, 4) is outside the 8x8 grid\n"


def test_mission_prints_its_ellipse_coverage(capsys, tmp_path, assert_figure):
    argv = ["mission", "--rows", "4", "--cols", "5", "--objects", "8", "--wheel-noise", "1e-4m"]
    assert (
        main([*argv, "--json", str(tmp_path / "m.json"), "--plot", str(tmp_path / "m.png")]) == 0
    )
    out = capsys.readouterr().out
    doc = json.loads((tmp_path / "m.json").read_text())
    cov = doc["ellipse_coverage"]
    assert f"hold the true point of {cov['inside']} of {cov['found']} found objects" in out
    assert_figure(tmp_path / "m.png")
    assert main(argv[:-2]) == 0
    assert "95 % ellipses: none (no wheel noise" in capsys.readouterr().out


def test_the_controller_and_the_odometry_agree_on_the_closed_loop_mission():
    """The controller steers by its own per-move estimate; the mission reports with the
    odometry of the pulses per interval T (batch), which a robot could run as a stream.
    With moves started on the estimator's clock the two agree; started the moment the move
    before ends, an interval can hold two moves, and the odometry's step over it is no arc."""
    grid = Grid(rows=16, cols=16, cell_size=0.3)
    k = 1e-4
    e_max = interval_error_bound(PAPER_ROBOT, kinematics="correct").emax
    for errors, on_the_clock in (
        (RobotErrors(), True),
        (RobotErrors(ed=1.003, slip=0.01), True),
        (RobotErrors(), False),
    ):
        result = run_mission(
            grid,
            PAPER_ROBOT,
            errors=errors,
            wheel_noise=k,
            objects=10,
            curve_objects=10,
            rng=4,
            on_the_clock=on_the_clock,
        )
        sim = result.simulation
        pose = (
            *world_from_cells(result.cells[:1], grid)[0],
            math.atan2(*(result.cells[1] - result.cells[0])),
        )
        drive = waypoint_program(
            path_waypoints(result.cells, grid, PAPER_ROBOT, turns="pivot"), PAPER_ROBOT, pose=pose
        )
        # the encoders count what the controller counted, whatever the wheels' errors
        np.testing.assert_array_equal(sim.counts.sum(axis=0), drive.counts)
        truth_gap = math.dist(sim.end_pose[:2], drive.estimates[-1, :2])
        if errors.ed == 1:  # the controller's estimate is the truth, to the hair past the edge
            assert truth_gap < 1e-6
        else:  # unequal wheels move the truth away unseen (measured 3.5 m)
            assert truth_gap > 1.0
        # the batch odometry: the same heading (the count difference); the same position when
        # no interval holds two moves, else off by those intervals (eq. 16's e_max each)
        mixed = int(np.sum(sim.movements == MIXED))
        assert result.estimate[-1, 2] == pytest.approx(drive.estimates[-1, 2], abs=1e-9)
        gap = math.dist(result.estimate[-1, :2], drive.estimates[-1, :2])
        if on_the_clock:
            assert mixed == 0 and gap < 1e-9  # measured 5.8e-14 m
        else:
            assert 1e-4 < gap < mixed * e_max  # measured 1.99 mm; 189 mixed intervals
            continue
        # the streaming odometry with its covariance gives the batch poses and covariances
        stream = CovarianceOdometry(PAPER_ROBOT, method="exact", pose=pose, wheel_noise=k)
        poses, covariances = [], []
        for counts, directions in zip(sim.counts.tolist(), sim.directions.tolist(), strict=True):
            p, c = stream.update(*counts, directions=tuple(directions))
            poses.append(p)
            covariances.append(c)
        np.testing.assert_allclose(poses, result.estimate[1:], rtol=0, atol=1e-12)
        assert result.covariances is not None
        np.testing.assert_allclose(covariances, result.covariances[1:], rtol=1e-9, atol=1e-15)


def test_moves_started_on_the_clock_start_at_estimation_instants():
    grid = Grid(rows=4, cols=5, cell_size=0.3)
    cells = plan("probabilistic", grid)
    start = world_from_cells(cells[:1], grid)[0]
    pose = (start[0], start[1], math.atan2(*(cells[1] - cells[0])))
    waypoints = path_waypoints(cells, grid, PAPER_ROBOT, turns="pivot")
    program = waypoint_program(waypoints, PAPER_ROBOT, pose=pose).program
    clocked = started_on_the_clock(program, PAPER_ROBOT.interval)
    assert [g for g in clocked if g.movement != STOP] == [g for g in program if g.movement != STOP]
    starts = np.cumsum([0.0] + [g.duration for g in clocked])[:-1]
    moving = np.array([g.movement != STOP for g in clocked])
    ticks = starts[moving] / PAPER_ROBOT.interval
    np.testing.assert_allclose(ticks, np.round(ticks), rtol=0, atol=1e-8)
    assert len(clocked) > len(program)  # some moves had to wait
    free, held = (simulate(p, PAPER_ROBOT, pose=pose) for p in (program, clocked))
    np.testing.assert_allclose(held.end_pose, free.end_pose, rtol=0, atol=1e-12)
    assert np.sum(free.movements == MIXED) > 0 and np.sum(held.movements == MIXED) == 0


def test_closing_the_loop_reports_no_worse_than_open_loop():
    # the simulator's ground truth, on the objects both drives find (16 x 16, no wheel error):
    # with moves started on the estimator's clock the closed loop reports no worse than the
    # open loop (measured mean 0.193 against 0.269 cm, worst 0.476 against 0.724 cm); started
    # off the clock, the closed loop's many more moves leave more intervals that hold two
    # moves, and it reports worse (mean 0.882 against 0.868 cm, worst 1.852 against 1.779)
    grid = Grid(rows=16, cols=16, cell_size=0.3)
    for on_the_clock in (True, False):
        results = {
            drive: run_mission(
                grid,
                PAPER_ROBOT,
                objects=200,
                curve_objects=10,
                rng=1,
                drive=drive,
                on_the_clock=on_the_clock,
            )
            for drive in ("open-loop", "closed-loop")
        }
        found = [o.detected for r in results.values() for o in r.objects]
        both = np.logical_and(*np.reshape(found, (2, -1)))
        assert both.sum() > 150
        errors = {
            drive: np.array([o.error for o, b in zip(r.objects, both, strict=True) if b])
            for drive, r in results.items()
        }
        closed, opened = errors["closed-loop"], errors["open-loop"]
        no_worse = closed.mean() <= opened.mean() and closed.max() <= opened.max()
        assert no_worse == on_the_clock, (closed.mean(), opened.mean(), closed.max(), opened.max())
        mixed = {d: int(np.sum(r.simulation.movements == MIXED)) for d, r in results.items()}
        if on_the_clock:
            assert mixed == {"open-loop": 0, "closed-loop": 0}
        else:
            assert mixed["closed-loop"] > 2 * mixed["open-loop"] > 0
            assert closed.mean() > opened.mean() and closed.max() > opened.max()


def test_a_mission_shows_its_stages_when_asked(capsys):
    grid = Grid(rows=4, cols=5, cell_size=0.3)
    quiet = run_mission(grid, PAPER_ROBOT, objects=5, curve_objects=10, rng=1)
    assert capsys.readouterr().err == ""
    shown = run_mission(grid, PAPER_ROBOT, objects=5, curve_objects=10, rng=1, progress=True)
    err = capsys.readouterr().err
    assert "plan: " in err and "detect objects: " in err and "0/5 [" in err and "step" in err
    assert shown.to_dict() == quiet.to_dict()


def test_ctrl_c_during_a_mission_leaves_its_outputs_untouched(tmp_path, capsys, monkeypatch):
    import robosurvey.mission as mission

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    old = {name: f"old {name}" for name in ("m.json", "m.png")}
    for name, text in old.items():
        (tmp_path / name).write_text(text)
    monkeypatch.setattr(mission, "_reports", interrupted)
    argv = ["mission", "--rows", "4", "--cols", "5", "--json", str(tmp_path / "m.json")]
    assert main([*argv, "--plot", str(tmp_path / "m.png")]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == old


@pytest.mark.parametrize("drive", ["closed-loop", "open-loop"])
def test_the_mission_summary_says_what_its_json_says(capsys, tmp_path, drive):
    argv = ["mission", "--rows", "6", "--cols", "6", "--objects", "30", "--drive", drive]
    assert main([*argv, "--json", str(tmp_path / "m.json")]) == 0
    out = capsys.readouterr().out
    doc = json.loads((tmp_path / "m.json").read_text())
    found = sum(o["detected"] for o in doc["objects"])
    err, drift, explored = doc["reporting_error_m"], doc["drift"], doc["explored"]
    assert doc["drive"] == drive
    assert f"mission: probabilistic on 6 x 6, {drive.replace('-', ' ')}, " in out
    assert f"objects found: {found} of 30; reporting error mean {err['mean'] * 100:.2f} cm" in out
    assert f"final {drift['final_m'] * 100:.2f} cm, max {drift['max_m'] * 100:.2f} cm" in out
    assert f"explored: {explored['true_fraction'] * 100:.1f} % of the area" in out
    assert f"left less than half explored: {len(explored['missed_cells'])}" in out
    assert main(argv) == 0  # without --json, the same summary
    assert capsys.readouterr().out == out


def test_the_drift_curve_of_a_long_run_keeps_each_stretchs_peak():
    from robosurvey.plot.mission import _BINS, _envelope

    times = np.arange(5000) * 0.25
    drift = np.abs(np.sin(times * 3)) * (1 + times / times[-1])  # fast swings, rising
    t, d = _envelope(times, drift)
    assert len(t) == _BINS and np.all(np.diff(t) > 0)
    np.testing.assert_array_equal(d, drift[np.searchsorted(times, t)])  # samples, not made up
    assert d.max() == drift.max() and d.min() > 0.9  # the peaks, not the swings to 0
    short = times[: 2 * _BINS], drift[: 2 * _BINS]
    assert all(a is b for a, b in zip(_envelope(*short), short, strict=True))


@pytest.mark.parametrize("drive", ["closed-loop", "open-loop"])
@pytest.mark.parametrize("on_the_clock", [True, False])
def test_the_plans_curve_runs_on_the_program_the_robot_drives(drive, on_the_clock):
    # the plan's last cell is reached when the program the robot drives ends (the waits of
    # the clock included): the mission's duration, to within the last sample's interval
    result = run_mission(
        GRID,
        PAPER_ROBOT,
        objects=0,
        curve_objects=10,
        rng=2,
        drive=drive,
        on_the_clock=on_the_clock,
    )
    times = result.plan_curve[0]
    assert len(times) == len(result.cells)
    assert times[0] == 0
    assert np.all(np.diff(times) > 0)
    assert times[-1] == pytest.approx(result.simulation.times[-1], abs=PAPER_ROBOT.interval)


def test_the_plans_detection_curve_agrees_with_the_missions_monte_carlo():
    # The plan's curve, the exact probability of each cell (node squares, docs/surveying.md) at
    # the instant the robot reaches it, against the true run's Monte Carlo curve (n objects
    # found by the true footprint at each estimation instant). The Monte Carlo CDF is within
    # eps of the truth everywhere with probability 0.999 (Dvoretzky-Kiefer-Wolfowitz, with
    # Massart's constant: P(sup |F_n - F| > eps) <= 2 exp(-2 n eps^2)); the footprint sweeps
    # continuously, so an object the plan counts on reaching a cell is found on the way to it:
    # one cell's probability more. Measured sup: 0.0098; with the step-time model the plan's
    # curve ran 167 s short of the 2387 s mission (its waits on the clock left out): 0.037.
    n = 20_000
    grid = Grid(rows=32, cols=32, cell_size=0.3)
    result = run_mission(grid, PAPER_ROBOT, objects=0, curve_objects=n, rng=3)
    (plan_times, plan_cdf), (times, cdf) = result.plan_curve, result.true_curve
    reached = np.searchsorted(plan_times, times, side="right") - 1
    predicted = plan_cdf[reached]  # the start cell is reached at 0, the first instant
    eps = math.sqrt(math.log(2 / 0.001) / (2 * n))
    one_cell = np.diff(plan_cdf).max()
    assert np.abs(predicted - cdf).max() <= eps + one_cell


def test_the_found_objects_covariances_are_built_once(monkeypatch):
    # the (M, 2, 2) blocks are built with the result, from each report's (xx, xy, yy), and
    # the ellipses, the ellipse coverage and the JSON all use that one array
    import dataclasses

    import robosurvey.mission as mission

    result = run_mission(
        GRID,
        PAPER_ROBOT,
        errors=RobotErrors(wheel_noise=1e-4),
        wheel_noise=1e-4,
        objects=300,
        curve_objects=10,
        rng=5,
    )
    blocks = result.found_covariances
    found = [o for o in result.objects if o.detected]
    assert blocks is not None and blocks.shape == (len(found), 2, 2)
    for block, report in zip(blocks.tolist(), found, strict=True):
        xx, xy, yy = report.covariance
        assert block == [[xx, xy], [xy, yy]]
    used = []
    nees, ellipses = mission.nees, mission.ellipses
    monkeypatch.setattr(mission, "nees", lambda e, c: used.append(c) or nees(e, c))
    monkeypatch.setattr(mission, "ellipses", lambda c: used.append(c) or ellipses(c))
    assert result.ellipses is not None and result.ellipse_coverage is not None
    result.to_dict()
    assert len(used) == 4 and all(c is blocks for c in used)
    again = dataclasses.replace(result, planner="again")
    np.testing.assert_array_equal(again.found_covariances, blocks)
    quiet = run_mission(GRID, PAPER_ROBOT, objects=5, curve_objects=10, rng=5)
    assert quiet.found_covariances is None and quiet.ellipses is None
