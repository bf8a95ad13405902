import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.cli import main
from robosurvey.coverage.blocks import block_model, expected_sum
from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, Target
from robosurvey.coverage.optimum import estimate_optimum, optimum, walk_problem
from robosurvey.coverage.planners import PLANNERS, plan
from robosurvey.coverage.walksearch import search_walks
from robosurvey.errors import InputError, ResourceError

DATA = Path(__file__).parent / "data"


def exact_expected_steps(cells, grid, target):
    p = detection_probabilities(cells, grid, target)
    return float(np.dot(np.arange(len(p)), p) / p.sum())


# the issue's table: grid, object, optimum as printed
ISSUE_TABLE = [
    (4, 4, 0.25, 0.25, 6.593),
    (4, 5, 0.5, 0.5, 7.003),
    (5, 5, 0.9, 0.4, 7.894),
    (5, 6, 1.0, 1.0, 7.523),
]


@pytest.mark.parametrize(("rows", "cols", "dx", "dy", "printed"), ISSUE_TABLE)
def test_the_optimum_reproduces_the_issues_table(rows, cols, dx, dy, printed):
    grid = Grid(rows=rows, cols=cols, cell_size=1.0)
    target = Target(dx=dx, dy=dy)
    best = optimum(grid, target)
    assert round(best.expected_steps, 3) == printed
    # the walk it returns has that expected detection time in the exact model
    assert exact_expected_steps(best.cells, grid, target) == pytest.approx(
        best.expected_steps, abs=1e-9
    )
    for name in PLANNERS:  # and no planner beats it
        cells = plan(name, grid, target, beam=0)
        assert exact_expected_steps(cells, grid, target) >= best.expected_steps - 1e-9


def test_the_issues_5x6_half_by_quarter_entry_is_above_a_walk_the_exact_model_confirms(
    stored_optima,
):
    # The issue prints 11.512 for 5 x 6 cells and 0.5 x 0.25 objects; the search (16 s, so the
    # walk is stored) finds a walk of 11.5107, which the exact polygon model confirms.
    text = (DATA / "optimal_walk_5x6_0.5x0.25.csv").read_text().splitlines()
    cells = np.array([[int(v) for v in line.split(",")] for line in text if line[0].isdigit()])
    grid = Grid(rows=5, cols=6, cell_size=1.0)
    value = exact_expected_steps(cells, grid, Target(dx=0.5, dy=0.25))
    assert value == pytest.approx(stored_optima[(5, 6, 0.5, 0.25)], abs=1e-9)
    assert round(value, 3) == 11.511 < 11.512


@pytest.mark.parametrize("cols", [4, 5])
def test_the_stored_optima_of_4_row_grids_are_recomputed(cols, stored_optima):
    stored = stored_optima
    for dx, dy in ((0.25, 0.25), (0.5, 0.25), (0.5, 0.5), (0.9, 0.4), (1.0, 1.0)):
        best = optimum(Grid(rows=4, cols=cols, cell_size=1.0), Target(dx=dx, dy=dy))
        assert best.expected_steps == pytest.approx(stored[(4, cols, dx, dy)], abs=1e-9)


def brute_force(grid, target, start, *, revisits):
    """Least sum of U over all orders of new cells, each reached by a shortest transfer
    through the cells entered before (enumerated: tiny maps only)."""
    model = block_model(grid, target)
    free = [tuple(c) for c in np.argwhere(grid.free_mask()).tolist()]
    others = [c for c in free if c != start]
    best = np.inf
    for order in itertools.permutations(others):
        walk = [start]
        visited = {start}
        ok = True
        for cell in order:
            path = shortest_through(walk[-1], cell, visited, grid)
            if path is None or (not revisits and len(path) != 2):
                ok = False
                break
            walk += path[1:]
            visited.add(cell)
        if ok:
            best = min(best, expected_sum(model.probabilities(np.array(walk))))
    return best


def shortest_through(a, b, visited, grid):
    from collections import deque

    parent = {a: a}
    queue = deque([a])
    while queue:
        cell = queue.popleft()
        if cell == b:
            path = [b]
            while path[-1] != a:
                path.append(parent[path[-1]])
            return path[::-1]
        for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
            nxt = (cell[0] + dr, cell[1] + dc)
            if nxt not in parent and (nxt in visited or nxt == b) and grid.is_free(nxt):
                parent[nxt] = cell
                queue.append(nxt)
    return None


@settings(max_examples=12, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    target=st.sampled_from([Target(dx=0.5, dy=0.25), Target(dx=1.0, dy=1.0)]),
    revisits=st.booleans(),
)
def test_the_search_equals_brute_force_on_tiny_maps_with_priors(seed, target, revisits):
    rng = np.random.default_rng(seed)
    rows, cols = 2, 3 + int(rng.integers(2))
    free = np.ones((rows, cols), dtype=bool)
    if rng.random() < 0.5:
        free[rng.integers(rows), rng.integers(1, cols)] = False
    grid = Grid(rows=rows, cols=cols, cell_size=1.0, free=free, prior=rng.random((rows, cols)))
    problem, cells = walk_problem(grid, target)
    expected = brute_force(grid, target, (0, 0), revisits=revisits)
    result = search_walks(problem, np.array([0]), revisits=revisits)
    if not np.isfinite(expected):
        assert result is None
        return
    assert result.cost == pytest.approx(expected, abs=1e-12)
    assert expected_sum(block_model(grid, target).probabilities(cells[result.walk])) == (
        pytest.approx(expected, abs=1e-12)
    )


def test_fewer_choices_never_give_a_lower_optimum():
    grid = Grid(rows=4, cols=4, cell_size=1.0)
    target = Target(dx=0.5, dy=0.5)
    walks = optimum(grid, target).expected_steps
    once = optimum(grid, target, revisits=False)
    anywhere = optimum(grid, target, start="auto")
    assert anywhere.expected_steps <= walks <= once.expected_steps
    assert len(once.cells) == grid.n_free
    assert anywhere.start != (0, 0)  # the issue: from 4 x 4 up it starts one ring in
    assert 0 < anywhere.start[0] < 3 or 0 < anywhere.start[1] < 3


def test_bad_requests_are_refused_with_the_reason(monkeypatch):
    with pytest.raises(InputError, match=r"at most 40 free cells, got 49 \(its search would"):
        optimum(Grid(rows=7, cols=7), Target(dx=0.1, dy=0.1))
    with pytest.raises(InputError, match="below half a cell"):
        optimum(Grid(rows=3, cols=3, cell_size=1.0), Target(dx=0.5, dy=0.5), sensor_range=0.4)
    with pytest.raises(InputError, match="no path enters each of the 9 free cells once"):
        optimum(Grid(rows=3, cols=3, cell_size=1.0), start=(0, 1), revisits=False)
    with pytest.raises(InputError, match="separate areas"):
        optimum(Grid.with_blocked(rows=3, cols=3, blocked=[(0, 1), (1, 1), (2, 1)]))
    _, needed, _ = estimate_optimum(Grid(rows=6, cols=6))
    assert needed > 2**30  # a 36-cell search needs gigabytes: refused on a 1 GiB machine
    monkeypatch.setattr("robosurvey.resources.available_memory", lambda: 2**30)
    with pytest.raises(ResourceError, match=r"needs about .* GiB"):
        optimum(Grid(rows=6, cols=6), Target(dx=0.5, dy=0.5))


def test_optimum_command(tmp_path, capsys):
    out, doc = tmp_path / "walk.geojson", tmp_path / "optimum.json"
    args = ["optimum", "--rows", "4", "--cols", "5", "--object", "0.5x0.5"]
    assert main([*args, "--out", str(out), "--json", str(doc)]) == 0
    text = capsys.readouterr().out
    assert "E[T] = 7.0031 steps" in text and "probabilistic" in text
    result = json.loads(doc.read_text())
    assert result["expected_detection_steps"] == pytest.approx(7.003082, abs=1e-6)
    assert json.loads(out.read_text())["features"][0]["geometry"]["type"] == "LineString"
    for bad, message in (
        (["--rows", "7", "--cols", "7"], "at most 40 free cells"),
        (["--start", "9,9"], "outside the 5x6 grid"),
        (["--range", "0.1"], "below half a cell"),
    ):
        assert main(["optimum", *bad, "--json", str(tmp_path / "no.json")]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1
        assert not (tmp_path / "no.json").exists()


def test_optimum_bound_command(tmp_path, capsys):
    from robosurvey.coverage.bounds import detection_time_bound, revisit_charged_bound

    doc = tmp_path / "bound.json"
    args = ["optimum", "--bound", "--rows", "12", "--cols", "9", "--object", "0.5x0.5"]
    assert main([*args, "--json", str(doc)]) == 0
    text = capsys.readouterr().out
    grid, target = Grid(rows=12, cols=9, cell_size=1.0), Target(dx=0.5, dy=0.5)
    result = json.loads(doc.read_text())
    walk = revisit_charged_bound(grid, target)
    assert result["lower_bound_any_walk"] == pytest.approx(walk, rel=1e-12)
    assert result["lower_bound_paths_once"] == pytest.approx(
        detection_time_bound(grid, target).once, rel=1e-12
    )
    assert f"every walk {walk:.4f} steps" in text
    model = block_model(grid, target)
    for name, value in result["planners"].items():  # each planner's walk, and above the bound
        assert value == pytest.approx(expected_sum(model.probabilities(plan(name, grid, target))))
        assert value > walk
    out = tmp_path / "walk.csv"
    assert main([*args, "--out", str(out)]) == 2  # no walk to write
    assert "writes no --out" in capsys.readouterr().err and not out.exists()


def test_optimum_bound_reports_the_start_the_planners_took(tmp_path):
    # (0, 0) blocked: the planners start at the first free cell of row 0, (0, 1)
    mask = tmp_path / "mask.csv"
    mask.write_text("0,1,1,1\n1,1,1,1\n1,1,1,0\n")
    doc = tmp_path / "bound.json"
    assert main(["optimum", "--bound", "--area", str(mask), "--json", str(doc)]) == 0
    result = json.loads(doc.read_text())
    assert result["start"] == [0, 1]
    grid = Grid(rows=3, cols=4, cell_size=0.3, free=np.loadtxt(mask, delimiter=",") == 1)
    target = Target(dx=0.5 * 0.3, dy=0.25 * 0.3)
    for name, value in result["planners"].items():
        walk = plan(name, grid, target, start=(0, 1))
        assert value == pytest.approx(expected_sum(block_model(grid, target).probabilities(walk)))
