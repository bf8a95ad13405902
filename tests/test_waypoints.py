import dataclasses
import math

import numpy as np
import pytest

from robosurvey.coverage.grid import Grid, world_from_cells
from robosurvey.coverage.planners import plan
from robosurvey.errors import InputError
from robosurvey.mission import path_waypoints
from robosurvey.odometry.methods import integrate_travel
from robosurvey.odometry.simulator import EDGE, simulate
from robosurvey.odometry.waypoints import Waypoint, waypoint_program
from robosurvey.robot import PAPER_ROBOT

W = PAPER_ROBOT.wheel_separation
QUAD = dataclasses.replace(PAPER_ROBOT, encoder="quadrature")
# a calibrated belief: unequal wheels turn at unequal rates, so their pulses fall apart
CALIBRATED = dataclasses.replace(PAPER_ROBOT, left_scale=0.9995, right_scale=1.0005)
# out along row 0, a reversal at (0, 2), back, then up and along row 1
REVERSAL = np.array([(0, 0), (0, 1), (0, 2), (0, 1), (1, 1), (1, 2)])


def start_pose(cells, grid):
    x, y = world_from_cells(cells[:1], grid)[0]
    return (float(x), float(y), math.atan2(*(cells[1] - cells[0])))


def believed_segment_ends(drive, spec, pose):
    """Poses at the end of each segment of a robot exactly as ``spec`` believes itself: each
    segment's wheel rotation integrated as the arc it is (constant wheel rates)."""
    radius_left, radius_right = np.array(spec.wheel_diameters) / 2
    left = np.array([s.left * s.duration * radius_left for s in drive.program])
    right = np.array([s.right * s.duration * radius_right for s in drive.program])
    return integrate_travel(left, right, spec.wheel_separation, method="exact", pose=pose)


def assert_on_its_tracks(sim, cells, grid):
    """The simulated robot ends on the last cell's centre, heading along the last step, and
    on the straight legs its axle centre is on a row or a column centre line."""
    end = world_from_cells(cells[-1:], grid)[0]
    np.testing.assert_allclose(sim.end_pose[:2], end, atol=1e-9)
    drow, dcol = cells[-1] - cells[-2]
    assert math.remainder(sim.end_pose[2] - math.atan2(drow, dcol), 2 * math.pi) == pytest.approx(
        0, abs=1e-9
    )
    s = grid.cell_size
    straight = sim.poses[1:][sim.movements == 1, :2] / s - 0.5
    off_line = np.abs(straight - np.round(straight)).min(axis=1)
    np.testing.assert_allclose(off_line * s, 0.0, atol=1e-9)


@pytest.mark.parametrize("turns", ["pivot", "spin"])
@pytest.mark.parametrize("path", ["lawnmower", "reversal"])
def test_waypoints_driven_exactly_keep_the_robot_on_its_tracks(turns, path):
    grid = Grid(rows=3, cols=4, cell_size=0.3)
    cells = plan("lawnmower", grid) if path == "lawnmower" else REVERSAL
    pose = start_pose(cells, grid)
    waypoints = path_waypoints(cells, grid, PAPER_ROBOT, turns=turns)
    drive = waypoint_program(waypoints, PAPER_ROBOT, pose=pose, stopping="interpolated")
    sim = simulate(drive.program, PAPER_ROBOT, pose=pose)
    assert_on_its_tracks(sim, cells, grid)
    # and the controller's estimate is the truth: every waypoint reached
    reached = drive.estimates[1:, :2]
    np.testing.assert_allclose(reached, [w.point for w in waypoints], atol=1e-9)
    if turns == "pivot":  # compensated: W/2 short of the first corner's centre
        corner = 3 if path == "lawnmower" else 2
        centre = world_from_cells(cells[[corner]], grid)[0]
        assert waypoints[corner - 1].point == pytest.approx(tuple(centre - [W / 2, 0]))


@pytest.mark.parametrize("spec", [PAPER_ROBOT, QUAD, CALIBRATED], ids=["single", "quad", "calib"])
@pytest.mark.parametrize("turns", ["pivot", "spin"])
def test_the_controller_counts_the_pulses_the_encoders_count(spec, turns):
    grid = Grid(rows=4, cols=5, cell_size=0.3)
    cells = plan("lawnmower", grid)
    pose = start_pose(cells, grid)
    waypoints = path_waypoints(cells, grid, spec, turns=turns)
    drive = waypoint_program(waypoints, spec, pose=pose)
    sim = simulate(drive.program, spec, pose=pose)
    np.testing.assert_array_equal(sim.counts.sum(axis=0), drive.counts)
    # every move ends just past an edge of each wheel that moved, so with wheels in step
    # (equal rates from equal phases) and counts that rise, the estimate at every waypoint is
    # the truth to the hair past the edge. A calibrated belief's wheels fall out of step (one
    # is anywhere in its pulse when the other stops); a quadrature count that falls is the
    # floor of a phase just below the edge, a pulse short: the estimate is off by those
    # fractions, within the quantization bound of docs/mission.md
    truth = believed_segment_ends(drive, spec, pose)
    gap = np.hypot(*(drive.estimates[-1, :2] - truth[-1, :2]))
    hair = 10 * EDGE * spec.resolution
    if spec is CALIBRATED or (spec is QUAD and turns == "spin"):
        travelled = sum(abs(g) for kind, g in drive.moves if kind == "straight")
        turned = sum(abs(g) for kind, g in drive.moves if kind in ("pivot", "spin"))
        r = spec.resolution
        assert hair < gap < travelled * r / spec.wheel_separation + r * (1 + turned)
    else:
        assert gap < hair


def test_single_channel_encoders_never_mix_a_wheels_directions_in_an_interval():
    grid = Grid(rows=2, cols=3, cell_size=0.3)
    for turns in ("pivot", "spin"):
        drive = waypoint_program(
            path_waypoints(REVERSAL, grid, PAPER_ROBOT, turns=turns),
            PAPER_ROBOT,
            pose=start_pose(REVERSAL, grid),
        )
        moving = [s for s in drive.program if s.movement != 0]
        assert any(s.left < 0 or s.right < 0 for s in moving)  # a wheel runs backwards
        last: tuple[float, float] | None = None
        for s in drive.program:
            if s.movement == 0:
                last = None if s.duration >= PAPER_ROBOT.interval else last
                continue
            if last is not None:
                assert last[0] * s.left >= 0 and last[1] * s.right >= 0, (turns, s.label)
            last = (s.left, s.right)


def test_a_heading_right_within_half_a_pulse_is_kept_and_one_further_off_corrected():
    # a waypoint 0.3 m ahead along x; the heading 0.4 of a pulse's turn (R/W) off: kept
    step = PAPER_ROBOT.resolution / W
    ahead = [Waypoint(point=(0.3, 0.0))]
    drive = waypoint_program(ahead, PAPER_ROBOT, pose=(0.0, 0.0, 0.4 * step))
    assert [kind for kind, _ in drive.moves] == ["straight"]
    # 0.6 of a pulse off: one pulse of the left wheel, the right one stopped (a right pivot)
    drive = waypoint_program(ahead, PAPER_ROBOT, pose=(0.0, 0.0, 0.6 * step))
    assert [kind for kind, _ in drive.moves] == ["pivot", "straight"]
    assert drive.program[0].left > 0 and drive.program[0].right == 0
    assert drive.estimates[1, 2] == pytest.approx(-0.4 * step, abs=1e-9)


def test_waypoints_a_pivot_cannot_head_for_are_refused():
    with pytest.raises(InputError, match="within half a wheelbase"):
        waypoint_program(
            [Waypoint(point=(0.0, W / 2 + 0.01), nominal=math.pi / 2)],
            PAPER_ROBOT,
            pose=(0.0, 0.0, 0.0),
        )
    with pytest.raises(InputError, match="turn must be one of"):
        Waypoint(point=(1.0, 0.0), turn="arc")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="must be finite"):
        Waypoint(point=(math.nan, 0.0))
