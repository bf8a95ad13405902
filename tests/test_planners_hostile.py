"""Hostile checks of the planners, the lower bound and the plan command on odd masks and
priors: one cell, one row, corridors, combs, rings, ponds, a one-cell bridge; priors that
vanish almost everywhere or span 600 decades."""

import hashlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.coverage.bounds import detection_time_bound
from robosurvey.coverage.grid import Grid, Target, sensor_range_of
from robosurvey.coverage.planners import PLANNERS, PlanRequest, plan, walks
from robosurvey.coverage.planners.lawnmower import decompose, sweep_runs
from robosurvey.coverage.planners.scoring import expected_time
from robosurvey.coverage.planners.walks import Walk, components, row_runs
from robosurvey.errors import InputError

TARGET = Target(dx=0.5, dy=0.25)


def snake(rows, cols):
    """A one-cell-wide corridor winding row by row."""
    m = np.zeros((rows, cols), dtype=bool)
    m[::2, :] = True
    for i, r in enumerate(range(1, rows, 2)):
        m[r, cols - 1 if i % 2 == 0 else 0] = True
    return m


def spiral_corridor(n):
    """A one-cell-wide corridor spiralling inwards from (0, 0)."""
    m = np.zeros((n, n), dtype=bool)
    r, c, d, length, segment = 0, 0, 0, n - 1, 0
    m[0, 0] = True
    moves = [(0, 1), (1, 0), (0, -1), (-1, 0)]
    while length > 0:
        for _ in range(length):
            r, c = r + moves[d][0], c + moves[d][1]
            m[r, c] = True
        d, segment = (d + 1) % 4, segment + 1
        if segment >= 2 and segment % 2 == 0:
            length -= 2
    return m


def comb(rows, cols):
    m = np.zeros((rows, cols), dtype=bool)
    m[0, :] = True
    m[:, ::2] = True
    return m


def ring(n, hole):
    m = np.ones((n, n), dtype=bool)
    a = (n - hole) // 2
    m[a : a + hole, a : a + hole] = False
    return m


def ponds(n, seed):
    """Many one-cell ponds (at odd rows and columns, so the rest stays connected)."""
    rng = np.random.default_rng(seed)
    m = np.ones((n, n), dtype=bool)
    m[1::2, 1::2] = rng.random(m[1::2, 1::2].shape) < 0.6
    m[1::2, 1::2] = ~m[1::2, 1::2]
    return m


def checker(n):
    """Every cell at odd row and odd column blocked: 4-connected, a hole at every other cell."""
    m = np.ones((n, n), dtype=bool)
    m[1::2, 1::2] = False
    return m


def bridge(n):
    """Two n x n squares joined by a single cell."""
    m = np.zeros((n, 2 * n + 1), dtype=bool)
    m[:, :n] = True
    m[:, n + 1 :] = True
    m[n // 2, n] = True
    return m


MASKS = {
    "one cell": np.ones((1, 1), dtype=bool),
    "one row": np.ones((1, 9), dtype=bool),
    "one column": np.ones((9, 1), dtype=bool),
    "snake": snake(9, 7),
    "spiral": spiral_corridor(11),
    "comb": comb(7, 9),
    "ring": ring(10, 6),
    "ponds": ponds(12, 1),
    "checker": checker(9),
    "bridge": bridge(5),
}


def kinds_of_start(free):
    """A dead end, a corridor cell, a corner, a cell next to a blocked cell, an inner cell
    (those the mask has), and 'auto'."""
    padded = np.pad(free, 1)
    degree = (
        padded[:-2, 1:-1].astype(int) + padded[2:, 1:-1] + padded[1:-1, :-2] + padded[1:-1, 2:]
    )
    blocked_near = ~np.pad(free, 1, constant_values=True)
    near_hole = (
        blocked_near[:-2, 1:-1] | blocked_near[2:, 1:-1] | blocked_near[1:-1, :-2]
    ) | blocked_near[1:-1, 2:]
    found = {}
    for name, where in [
        ("dead end", free & (degree == 1)),
        ("corridor", free & (degree == 2)),
        ("junction", free & (degree >= 3)),
        ("next to a hole", free & near_hole),
        ("last", free),
    ]:
        cells = np.argwhere(where)
        if len(cells):
            found[name] = tuple(int(v) for v in cells[len(cells) // 2 if name != "last" else -1])
    return [*sorted(set(found.values())), "auto"]


def request(grid, start, target=TARGET):
    return PlanRequest(
        grid=grid, target=target, sensor_range=sensor_range_of(grid, None), start=start
    )


def check_walk(path, free, start):
    """The planner's promises, checked here independently of plan()'s own check."""
    assert path.ndim == 2 and path.shape[1] == 2 and path.dtype == np.int64
    if start != "auto":
        assert tuple(path[0]) == start
    steps = np.abs(np.diff(path, axis=0)).sum(axis=1)
    assert np.all(steps == 1), "a move that is not to a 4-neighbour"
    assert free[path[:, 0], path[:, 1]].all(), "a blocked cell entered"
    seen = np.zeros_like(free)
    seen[path[:, 0], path[:, 1]] = True
    assert np.array_equal(seen, free), "a free cell left unvisited"


CASES = [
    (mask_name, name, start)
    for mask_name, free in MASKS.items()
    for name in PLANNERS
    for start in kinds_of_start(free)
]


@pytest.mark.parametrize(("mask_name", "name", "start"), CASES)
def test_every_planner_walks_odd_masks_from_every_kind_of_start(mask_name, name, start):
    free = MASKS[mask_name]
    grid = Grid(rows=free.shape[0], cols=free.shape[1], cell_size=1.0, free=free)
    path = plan(name, grid, TARGET, start=start)
    check_walk(path, free, start)
    assert np.array_equal(path, plan(name, grid, TARGET, start=start)), "not deterministic"
    # a one-cell-wide corridor from a dead end: every planner goes once along it
    if mask_name in ("one row", "one column", "snake", "spiral") and start == (0, 0):
        assert len(path) == free.sum()
    bound = detection_time_bound(grid, TARGET)
    e = expected_time(path, request(grid, start))
    assert bound.any_walk <= e + 1e-9
    if len(path) == free.sum():  # entered each cell once
        assert bound.once <= e + 1e-9


def odd_priors(free, kind, seed):
    cells = np.argwhere(free)
    rng = np.random.default_rng(seed)
    prior = np.zeros(free.shape)
    if kind == "hot cell":
        prior[tuple(cells[rng.integers(len(cells))])] = 1.0
    elif kind == "two hot cells":
        prior[tuple(cells[rng.integers(len(cells))])] = 1.0
        prior[tuple(cells[rng.integers(len(cells))])] = 1e-3
    elif kind == "600 decades":
        prior = 10.0 ** rng.uniform(-300, 0, free.shape)
    elif kind == "zero at the start":
        prior[:] = rng.random(free.shape)
        prior[tuple(cells[0])] = 0.0
    elif kind == "near overflow":  # every value finite, their sum is not
        prior[:] = 1e308
        prior[tuple(cells[-1])] = 1.0
    return prior


PRIOR_KINDS = ["hot cell", "two hot cells", "600 decades", "zero at the start", "near overflow"]


@settings(max_examples=40, deadline=None)
@given(
    mask_name=st.sampled_from(sorted(MASKS)),
    kind=st.sampled_from(PRIOR_KINDS),
    seed=st.integers(0, 2**16),
    name=st.sampled_from(PLANNERS),
    target=st.sampled_from([TARGET, Target(dx=0, dy=0), Target(dx=0.9, dy=0.4)]),
)
def test_the_bound_is_below_every_planners_expected_time_under_odd_priors(
    mask_name, kind, seed, name, target
):
    free = MASKS[mask_name]
    prior = odd_priors(free, kind, seed)
    if not prior[free].max() > 0:  # a one-cell mask with the start's zero: refused, rightly
        with pytest.raises(InputError, match="sums to zero"):
            Grid(rows=free.shape[0], cols=free.shape[1], cell_size=1.0, free=free, prior=prior)
        return
    grid = Grid(rows=free.shape[0], cols=free.shape[1], cell_size=1.0, free=free, prior=prior)
    weights = grid.cell_weights()
    assert np.isfinite(weights).all() and weights.sum() == pytest.approx(1.0)
    start = tuple(int(v) for v in np.argwhere(free)[0])
    path = plan(name, grid, target, start=start)
    check_walk(path, free, start)
    bound = detection_time_bound(grid, target)
    e = expected_time(path, request(grid, start, target))
    assert np.isfinite(e)
    assert bound.any_walk <= e + 1e-9 * max(1.0, e)
    if len(path) == free.sum():
        assert bound.once <= e + 1e-9 * max(1.0, e)


def test_a_prior_whose_sum_overflows_still_weighs_the_cells():
    """Finite values of 1e308 sum to inf; the weights were 0 / inf = 0 everywhere, the
    bound came out 0 and the probabilistic planner failed an assertion."""
    prior = np.full((3, 4), 1e308)
    prior[0, 0] = 1.0
    grid = Grid(rows=3, cols=4, cell_size=1.0, prior=prior)
    weights = grid.cell_weights()
    assert weights[0, 0] == pytest.approx(1e-308 / 11, rel=1e-6, abs=0)
    assert weights[1, 1] == pytest.approx(1 / 11)
    assert detection_time_bound(grid, TARGET).any_walk > 1.0
    check_walk(plan("probabilistic", grid, TARGET), grid.free_mask(), (0, 0))


def reference_sweep_runs(walk, cells):
    """The nearest-cell-first rule of sweep_runs written out pair by pair (as it was)."""
    todo = list(range(len(cells)))
    while todo:

        def entry(k, r0=walk.position[0], c0=walk.position[1]):
            first, last = cells[k][0], cells[k][-1]
            d_top = abs(first[0] - r0) + min(abs(first[1] - c0), abs(first[2] - c0))
            d_bottom = abs(last[0] - r0) + min(abs(last[1] - c0), abs(last[2] - c0))
            return (min(d_top, d_bottom), k, d_bottom < d_top)

        _, k, upward = min(entry(k) for k in todo)
        todo.remove(k)
        for run in reversed(cells[k]) if upward else cells[k]:
            row, a, b = run
            if walk.visited[row, a : b + 1].all():
                continue
            other = walk.go_to_run(run)
            walk.sweep(row, walk.position[1], other)


def random_part(shape, density, seed, pick):
    """The largest 4-connected part of a random mask (cell (0, 0) free) and a start in it."""
    mask = np.random.default_rng(seed).random(shape) < density
    mask[0, 0] = True
    free = np.zeros_like(mask)
    for r, a, b in components(mask)[0]:
        free[r, a : b + 1] = True
    cells = np.argwhere(free)
    return free, tuple(int(v) for v in cells[pick % len(cells)])


RANDOM_PARTS = {
    "density": st.sampled_from([0.6, 0.8, 0.95]),
    "seed": st.integers(0, 2**32 - 1),
    "pick": st.integers(0, 10**6),
}
"""The draws of :func:`random_part` besides the side."""


@settings(max_examples=40, deadline=None)
@given(side=st.integers(2, 14), **RANDOM_PARTS)
def test_sweep_runs_takes_the_cells_in_the_order_of_the_pairwise_rule(side, density, seed, pick):
    """The vectorised nearest-cell search (one numpy pass per cell instead of a Python
    loop over every pair: 164 s -> 14 s for the lawn mower on a 300 x 300 checker mask)
    keeps the order, ties included."""
    free, start = random_part((side, side + 1), density, seed, pick)
    ours, theirs = Walk(free, start), Walk(free, start)
    sweep_runs(ours, decompose(free))
    reference_sweep_runs(theirs, decompose(free))
    assert np.array_equal(ours.cells(), theirs.cells())


def test_the_bound_refuses_what_the_block_model_cannot_place():
    grid = Grid(rows=4, cols=5, cell_size=1.0)
    for sensor_range in (-1.0, float("nan"), float("inf"), 0.1, 3.0, "1", True):
        with pytest.raises(InputError):
            detection_time_bound(grid, TARGET, sensor_range)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="3 x 3 block"):
        detection_time_bound(grid, Target(dx=5, dy=5))


@pytest.fixture
def ring_csv(tmp_path):
    path = tmp_path / "ring.csv"
    path.write_text("1,1,1\n1,0,1\n1,1,1\n")
    return path


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--start", "1,1"], "start cell (1, 1) is blocked"),
        (["--start", "5,5"], "outside the 3x3 grid"),
        (["--start", "a,b"], "invalid start 'a,b'"),
        (["--start", "0.5,1"], "invalid start '0.5,1'"),
        (["--prior", "{zero}"], "the prior is zero on every free cell"),
        (["--prior", "{small}"], "has 2 rows x 2 columns"),
        (["--prior", "{nan}"], "nan is not allowed in a prior"),
        (["--planner", "nope"], "unknown planner 'nope'"),
        (["--budget", "nan"], "must be finite"),
        (["--beam", "70000"], "70000"),
    ],
)
def test_bad_plan_values_exit_2_with_one_line_and_write_nothing(
    ring_csv, tmp_path, cli, extra, message
):
    files = {
        "zero": "0,0,0\n0,1,0\n0,0,0\n",
        "small": "1,1\n1,1\n",
        "nan": "1,nan,1\n1,0,1\n1,1,1\n",
    }
    for key, text in files.items():
        (tmp_path / f"{key}.csv").write_text(text)
    extra = [v.format(**{k: str(tmp_path / f"{k}.csv") for k in files}) for v in extra]
    out = tmp_path / "out.csv"
    status, _, err_text = cli("plan", "--area", str(ring_csv), "--out", str(out), *extra)
    assert status == 2
    err = err_text.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not out.exists()


def test_a_split_mask_is_refused_naming_both_parts(tmp_path, cli):
    area = tmp_path / "split.csv"
    area.write_text("1,0,1\n1,0,1\n")
    out = tmp_path / "out.csv"
    status, _, err_text = cli(
        "survey", "--area", str(area), "--json", str(out), "--quiet", "--trials", "0"
    )
    assert status == 2
    err = err_text.strip().splitlines()
    assert len(err) == 1 and "(0, 0)" in err[0] and "(0, 2)" in err[0]
    assert not out.exists()


def test_plan_takes_a_prior_file_of_values_near_the_largest_float(tmp_path, cli):
    """Values of 1e308 are finite and allowed; reading them summed them to inf (an overflow
    RuntimeWarning: an internal error, exit 1, under -W error as in this suite)."""
    area, prior, out = tmp_path / "snake.csv", tmp_path / "prior.csv", tmp_path / "out.csv"
    free = snake(5, 4)
    np.savetxt(area, free, fmt="%d", delimiter=",")
    np.savetxt(prior, np.where(free, 1e308, 0.0), delimiter=",")
    status, _, err = cli(
        "plan",
        "--area",
        str(area),
        "--prior",
        str(prior),
        "--out",
        str(out),
        "--planner",
        "probabilistic",
    )
    assert (status, err) == (0, "")
    steps = np.loadtxt(out, delimiter=",", skiprows=1, usecols=(1, 2))
    assert len(steps) == free.sum() and tuple(steps[0]) == (0, 0)


def posts(rows, cols, every):
    """A field of one-cell posts (an orchard, a solar farm) every ``every`` rows and columns."""
    m = np.ones((rows, cols), dtype=bool)
    m[1::every, 1::every] = False
    return m


def ditches(rows, cols, every):
    """A comb of one-cell-wide ditches every ``every`` columns, from the top edge down to one
    row short of the bottom."""
    m = np.ones((rows, cols), dtype=bool)
    m[:-1, every - 1 :: every] = False
    return m


# the lawn mower's paths on fragmented masks, pinned before its speed-ups on such masks:
# (mask, start) -> the first 16 hex digits of the SHA-256 of the path as little-endian int64
PINNED_LAWNMOWER = {
    ("checker 61", None): "67725964a7fa0eb4",
    ("checker 61", (30, 30)): "73157288523d46c4",
    ("checker 61", "auto"): "d3d9e608dada9cce",
    ("posts 62x50 every 3", None): "374d09f5e548fc35",
    ("posts 62x50 every 3", (31, 20)): "8eaef1aa7a8bb5bb",
    ("posts 50x62 every 4", None): "496869556db3b998",
    ("posts 50x62 every 4", (48, 60)): "ed70427e244477bd",
    ("comb 41", None): "5a26261ed424bf47",
    ("comb 41", (40, 20)): "8e0178211375fb01",
    ("ditches 60 every 7", None): "5371271238ab1f5e",
    ("ditches 60 every 7", (59, 30)): "55b2d4c6623a3270",
    ("ditches 60 every 7 transposed", None): "b2401d1b5ce900ca",
    ("ponds 80", None): "4ede62833bd4dbde",
    ("ponds 80", (41, 40)): "d5590ce6026b280c",
}
FRAGMENTED = {
    "checker 61": lambda: checker(61),
    "posts 62x50 every 3": lambda: posts(62, 50, 3),
    "posts 50x62 every 4": lambda: posts(50, 62, 4),
    "comb 41": lambda: comb(41, 41),
    "ditches 60 every 7": lambda: ditches(60, 60, 7),
    "ditches 60 every 7 transposed": lambda: ditches(60, 60, 7).T.copy(),
    "ponds 80": lambda: ponds(80, 2),
}


@pytest.mark.parametrize(("mask_name", "start"), sorted(PINNED_LAWNMOWER, key=str))
def test_the_lawnmower_on_fragmented_masks_walks_its_pinned_path(mask_name, start):
    """The lawn mower's speed-ups on masks cut into many pieces (the nearest piece looked up
    around the robot, transfers remembered by the free cells around them) keep every path
    byte for byte."""
    free = FRAGMENTED[mask_name]()
    grid = Grid(rows=free.shape[0], cols=free.shape[1], cell_size=1.0, free=free)
    path = plan("lawnmower", grid, start=start)
    check_walk(path, free, start if start is not None else tuple(path[0]))
    digest = hashlib.sha256(path.astype("<i8").tobytes()).hexdigest()[:16]
    assert digest == PINNED_LAWNMOWER[mask_name, start]


def reference_runs(mask):
    """The maximal free runs of each row, cell by cell (as tuples)."""
    runs = []
    for r, row in enumerate(mask.tolist()):
        c = 0
        while c < len(row):
            if row[c]:
                first = c
                while c + 1 < len(row) and row[c + 1]:
                    c += 1
                runs.append((r, first, c))
            c += 1
    return runs


def reference_decompose(mask):
    """The boustrophedon cells by the rule written out run by run (as it was)."""
    runs = row_runs(mask)

    def overlapping(i, row):
        _, a, b = runs[i]
        return [j for j, (r, c, d) in enumerate(runs) if r == row and c <= b and a <= d]

    cell_of, cells = {}, []
    for i, (row, _, _) in enumerate(runs):
        above = overlapping(i, row - 1)
        if len(above) == 1 and len(overlapping(above[0], row)) == 1:
            cell_of[i] = cell_of[above[0]]
            cells[cell_of[i]].append(runs[i])
        else:
            cell_of[i] = len(cells)
            cells.append([runs[i]])
    return cells


def reference_components(mask):
    """4-connected components by breadth-first search, as sets of cells, largest first (ties:
    the one with the first cell in row-major order first)."""
    seen, parts = set(), []
    for cell in map(tuple, np.argwhere(mask).tolist()):
        if cell in seen:
            continue
        part, todo = set(), [cell]
        seen.add(cell)
        while todo:
            r, c = todo.pop()
            part.add((r, c))
            for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
                n = (r + dr, c + dc)
                inside = 0 <= n[0] < mask.shape[0] and 0 <= n[1] < mask.shape[1]
                if inside and mask[n] and n not in seen:
                    seen.add(n)
                    todo.append(n)
        parts.append(part)
    return sorted(parts, key=len, reverse=True)


@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 12),
    cols=st.integers(1, 12),
    density=st.sampled_from([0.3, 0.5, 0.6, 0.9]),
    seed=st.integers(0, 2**32 - 1),
)
def test_decompose_and_components_agree_with_the_rules_written_out(rows, cols, density, seed):
    """The numpy passes over the runs (the runs from the changes along each row, binary
    search for the overlapping runs, pointer jumping, hooking) give the runs, the cells and
    the components of the rules written out."""
    mask = np.random.default_rng(seed).random((rows, cols)) < density
    runs = walks.run_array(mask)
    assert runs.dtype == np.int32 and [tuple(run) for run in runs.tolist()] == reference_runs(mask)
    assert walks.row_runs(mask.T) == reference_runs(mask.T)  # on a view, not contiguous
    assert list(decompose(mask)) == reference_decompose(mask)
    ours = [{(r, c) for r, a, b in part for c in range(a, b + 1)} for part in components(mask)]
    assert ours == reference_components(mask)


@settings(max_examples=40, deadline=None)
@given(side=st.integers(2, 24), **RANDOM_PARTS)
def test_remembered_transfers_are_the_transfers_searched(side, density, seed, pick):
    """A walk that remembers its transfers by the free cells around them walks the path of
    one that searches every transfer (a window of 0 cells remembers none)."""
    free, start = random_part((side, side + 3), density, seed, pick)
    ours = Walk(free, start)
    sweep_runs(ours, decompose(free))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(walks, "WINDOW", 0)
        theirs = Walk(free, start)
        sweep_runs(theirs, decompose(free))
    assert theirs._memory == {}
    assert np.array_equal(ours.cells(), theirs.cells())


def test_a_checker_mask_needs_a_few_transfers_searched():
    """On a repeating pattern the walk searches a few transfers and remembers them for the
    hundreds that follow (the memory cannot fail to be used unnoticed)."""
    for side in (61, 121):  # 961 and 3721 cells, the same transfers remembered
        free = checker(side)
        walk = Walk(free, (0, 0))
        sweep_runs(walk, decompose(free))
        assert 0 < len(walk._memory) <= 100 < len(decompose(free)) // 9
