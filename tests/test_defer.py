import time

import numpy as np

from robosurvey.coverage.blocks import block_model, expected_sum
from robosurvey.coverage.exact import detection_probabilities
from robosurvey.coverage.grid import Grid, Target, check_cells
from robosurvey.coverage.planners import defer, plan
from robosurvey.coverage.planners.defer import (
    _latency_descent,
    collect_on_the_way,
    defer_hop_cells,
    left_for_the_end,
    ordered_tail,
    walk_through,
)
from robosurvey.coverage.planners.improve import first_visits
from robosurvey.coverage.planners.lawnmower import boustrophedon
from robosurvey.coverage.planners.probabilistic import strip_layout
from robosurvey.coverage.planners.walks import SharedTransfers


def expected(cells, grid, target):
    return expected_sum(block_model(grid, target).probabilities(cells))


def revisits_before(cells, step):
    """Steps before ``step`` that enter a cell already visited."""
    flat = [tuple(c) for c in cells[:step].tolist()]
    return len(flat) - len(set(flat))


def covers(cells, grid):
    seen = np.zeros(grid.shape, dtype=bool)
    seen[cells[:, 0], cells[:, 1]] = True
    return bool((seen == grid.free_mask()).all())


def test_deferring_a_strips_end_cell_shortens_each_hop_and_lowers_e_t():
    grid, target = Grid(rows=16, cols=16, cell_size=1.0), Target(dx=0.5, dy=0.5)
    strips = strip_layout(grid.free_mask(), (0, 0), parity=1, sense=1, spacing=2)
    deferred = defer_hop_cells(strips, grid.free_mask())
    check_cells(deferred, grid, start=(0, 0))
    assert covers(deferred, grid)
    # phase three's seven hops take one move through explored cells instead of two: the seven
    # end cells left out (in the columns next to the border ring) are entered last
    first = sorted(
        {tuple(c): k for k, c in reversed(list(enumerate(deferred.tolist())))}.items(),
        key=lambda item: item[1],
    )
    late = first[-7:]
    assert {col for (_, col), _ in late} == {1, 14}
    assert all(row % 2 == 0 for (row, _), _ in late)  # the strips swept last
    assert revisits_before(strips, len(strips)) == 16
    assert revisits_before(deferred, late[0][1]) == 10  # 2 + 7 hops of one, and the tour's first
    assert (
        expected(deferred, grid, target) < expected(strips, grid, target) - 0.5
    )  # 89.13 -> 88.60 (the planner goes lower still: the test below)


def test_deferring_loses_when_the_prior_sits_on_the_deferred_cells():
    prior = np.ones((16, 16))
    prior[:, [1, 14]] = 30.0  # the columns of the strips' end cells
    grid = Grid(rows=16, cols=16, cell_size=1.0, prior=prior)
    target = Target(dx=0.5, dy=0.5)
    strips = strip_layout(grid.free_mask(), (0, 0), parity=1, sense=1, spacing=2)
    deferred = defer_hop_cells(strips, grid.free_mask())
    assert (
        expected(deferred, grid, target) > expected(strips, grid, target) + 0.5
    )  # 75.75 -> 76.68
    planned = expected(plan("probabilistic", grid, target), grid, target)
    assert planned <= min(expected(deferred, grid, target), expected(strips, grid, target))


def test_a_walk_without_hops_is_returned_as_it_is():
    cells = boustrophedon(5, 7)
    assert defer_hop_cells(cells, np.ones((5, 7), dtype=bool)) is cells


def test_deferred_walks_stay_on_a_mask_and_cover_it():
    free = np.ones((14, 18), dtype=bool)
    free[5:9, 6:10] = False  # a pond
    free[0, :4] = False  # a notch in the border
    grid = Grid(rows=14, cols=18, cell_size=1.0, free=free)
    for parity in (0, 1):
        for spacing in (2, 4):
            start = (1, 0)
            strips = strip_layout(free, start, parity=parity, sense=1, spacing=spacing)
            deferred = defer_hop_cells(strips, free)
            check_cells(deferred, grid, start=start)
            assert covers(deferred, grid)


def first_step(cells, cell):
    return [tuple(c) for c in cells.tolist()].index(cell)


def test_a_deferred_cell_beside_the_rings_way_back_is_collected_there():
    grid, target = Grid(rows=16, cols=16, cell_size=1.0), Target(dx=0.5, dy=0.5)
    free = grid.free_mask()
    deferred = defer_hop_cells(strip_layout(free, (0, 0), parity=1, sense=1, spacing=2), free)
    collected = collect_on_the_way(deferred, free, lambda c: expected(c, grid, target))
    check_cells(collected, grid, start=(0, 0))
    assert covers(collected, grid)
    # the ring comes down the last column to (12, 15) and crossed (13, 15), (14, 15), both
    # explored, to the first strip of phase three; now it enters (12, 14), left for the tour
    # at the end, and crosses one explored cell, (13, 14)
    assert [tuple(c) for c in deferred[164:168].tolist()] == [
        (11, 15),
        (12, 15),
        (13, 15),
        (14, 15),
    ]
    assert first_step(deferred, (12, 14)) == 286
    assert [tuple(c) for c in collected[164:169].tolist()] == [
        (11, 15),
        (12, 15),
        (12, 14),
        (13, 14),
        (14, 14),
    ]
    # both reach (14, 14) at step 168, with one move through explored cells fewer
    assert first_step(collected, (14, 14)) == first_step(deferred, (14, 14)) == 168
    assert revisits_before(collected, 168) == revisits_before(deferred, 168) - 1
    assert (
        expected(collected, grid, target) < expected(deferred, grid, target) - 0.05
    )  # 88.602 -> 88.514
    # the planner keeps it: at or below both
    planned = expected(plan("probabilistic", grid, target), grid, target)
    assert planned <= expected(collected, grid, target) + 1e-9


def test_collecting_on_the_way_never_scores_above_the_walk_it_started_from():
    free = np.ones((14, 18), dtype=bool)
    free[5:9, 6:10] = False  # a pond
    free[0, :4] = False  # a notch in the border
    prior = np.ones((14, 18))
    prior[:, [1, 16]] = 40.0  # heavy where the strips' end cells are deferred
    for p in (None, prior):
        grid = Grid(rows=14, cols=18, cell_size=1.0, free=free, prior=p)
        for target in (Target(dx=0.5, dy=0.5), Target(dx=0.9, dy=0.4)):
            for parity in (0, 1):
                strips = strip_layout(free, (1, 0), parity=parity, sense=1, spacing=2)
                walk = defer_hop_cells(strips, free)
                collected = collect_on_the_way(
                    walk, free, lambda c, g=grid, t=target: expected(c, g, t)
                )
                check_cells(collected, grid, start=(1, 0))
                assert covers(collected, grid)
                assert expected(collected, grid, target) <= expected(walk, grid, target)


def test_only_a_strictly_lower_score_replaces_the_walk():
    grid = Grid(rows=16, cols=16, cell_size=1.0)
    free = grid.free_mask()
    deferred = defer_hop_cells(strip_layout(free, (0, 0), parity=1, sense=1, spacing=2), free)
    assert collect_on_the_way(deferred, free, lambda c: 1.0) is deferred  # every try ties


def collected_16x16(target, prior=None):
    """The 16 x 16 strip layout with its hops shortened and its lone first visits collected
    on the way (the planner's walk before its dead ends are left for the end)."""
    grid = Grid(rows=16, cols=16, cell_size=1.0, prior=prior)
    free = grid.free_mask()
    deferred = defer_hop_cells(strip_layout(free, (0, 0), parity=1, sense=1, spacing=2), free)
    return grid, collect_on_the_way(deferred, free, lambda c: expected(c, grid, target))


def exact_expected(cells, grid, target):
    """E[T] by the polygon-clipping model (not the block table the step scores with)."""
    p = detection_probabilities(cells, grid, target)
    return float(np.dot(np.arange(len(p)), p))


def test_the_rings_closing_cell_is_left_for_the_end_and_e_t_drops():
    target = Target(dx=0.5, dy=0.5)
    grid, walk = collected_16x16(target)
    free = grid.free_mask()
    before = [tuple(c) for c in walk.tolist()]
    # the ring closes beside the start: (1, 0) entered, then back through (0, 0) and (0, 1)
    k = before.index((1, 0))
    assert before[k - 1 : k + 4] == [(2, 0), (1, 0), (0, 0), (0, 1), (0, 2)]
    result, score = left_for_the_end(
        walk, free, lambda c: expected(c, grid, target), expected(walk, grid, target)
    )
    check_cells(result, grid, start=(0, 0))
    assert covers(result, grid)
    after = [tuple(c) for c in result.tolist()]
    # now the ring turns into the strip beside it and crosses one explored cell, (1, 2)
    assert after[k - 1 : k + 5] == [(2, 0), (2, 1), (2, 2), (1, 2), (0, 2), (0, 3)]
    assert revisits_before(result, k + 5) == revisits_before(walk, k + 5) - 1
    # entered once, at the end: only cells left out at hops (below) are entered after it
    assert after.count((1, 0)) == 1
    firsts = list(dict.fromkeys(after))
    assert firsts.index((1, 0)) >= len(firsts) - 8
    # the score it returns is the walk's, and both models agree on the drop
    assert score == expected(result, grid, target)
    assert abs(exact_expected(result, grid, target) - score) < 1e-9
    assert exact_expected(result, grid, target) < exact_expected(walk, grid, target) - 0.2
    # 88.514 -> 88.283 (88.344 with the dead end alone); the planner keeps it
    planned = expected(plan("probabilistic", grid, target), grid, target)
    assert planned <= score + 1e-9


def test_a_hop_of_phase_three_crosses_one_cell_further_in():
    target = Target(dx=0.5, dy=0.5)
    grid, walk = collected_16x16(target)
    result, _ = left_for_the_end(
        walk, grid.free_mask(), lambda c: expected(c, grid, target), expected(walk, grid, target)
    )
    before = [tuple(c) for c in walk.tolist()]
    after = [tuple(c) for c in result.tolist()]
    # the strip of row 12 ended at (12, 13), which sees only its own pieces (every neighbour
    # explored), and the hop entered row 10 at (10, 13), one fresh edge
    k = before.index((12, 12))
    assert before[k : k + 4] == [(12, 12), (12, 13), (11, 13), (10, 13)]
    # now both wait for the end, and the hop enters row 10 at (10, 12), two fresh edges
    k = after.index((12, 12))
    assert after[k : k + 4] == [(12, 12), (11, 12), (10, 12), (10, 11)]
    assert revisits_before(result, k + 3) == revisits_before(walk, k + 4) - 1  # the dead end
    late = set(after[first_step(result, (1, 0)) :])
    assert {(12, 13), (10, 13)} <= late
    check_cells(result, grid, start=(0, 0))
    assert covers(result, grid)


def test_a_dead_end_where_the_prior_is_heavy_stays_where_it_is():
    target = Target(dx=0.5, dy=0.5)
    prior = np.ones((16, 16))
    prior[1, 0] = 100.0  # the cell where the ring closes
    grid, walk = collected_16x16(target, prior)
    tries = []

    def score(cells):
        tries.append(1)
        return expected(cells, grid, target)

    result, value = left_for_the_end(walk, grid.free_mask(), score, expected(walk, grid, target))
    assert tries
    assert value <= expected(walk, grid, target)
    # the ring still closes through (1, 0) (the hops of phase three may still change)
    k = [tuple(c) for c in walk.tolist()].index((1, 0))
    assert [tuple(c) for c in result[k - 1 : k + 4].tolist()] == [
        (2, 0),
        (1, 0),
        (0, 0),
        (0, 1),
        (0, 2),
    ]


def test_a_dead_end_whose_blocking_splits_the_free_space_is_not_tried():
    # two rooms joined by (0, 2): the walk enters it, backs out, and crosses it later; leaving
    # out (0, 2), or (0, 2) and (0, 3), would cut (0, 3) or (0, 4) off
    free = np.zeros((2, 5), dtype=bool)
    free[:, :2] = True
    free[0, 2:] = True
    walk = np.array(
        [(0, 0), (1, 0), (1, 1), (0, 1), (0, 2), (0, 1), (1, 1), (0, 1), (0, 2), (0, 3), (0, 4)]
    )
    result, value = left_for_the_end(walk, free, lambda c: 0.0, 5.0)
    assert result is walk and value == 5.0  # a score of 0 would have been taken


def test_walk_through_enters_the_cells_in_the_order_given():
    free = np.ones((4, 5), dtype=bool)
    order = [(0, 0), (0, 1), (1, 1), (3, 4), (2, 4), (0, 4)]
    cells = walk_through(order, free)
    assert [tuple(c) for c in cells[:3].tolist()] == order[:3]
    steps = [first_step(cells, c) for c in order]
    assert steps == sorted(steps)
    assert (np.abs(np.diff(cells, axis=0)).sum(axis=1) == 1).all()
    # shortest transfers: (1, 1) -> (3, 4) takes 5 moves, (2, 4) -> (0, 4) two
    assert len(cells) == 3 + 5 + 1 + 2


def arrival_sum(distance, perm):
    legs = distance[np.concatenate([[0], perm[:-1]]), perm]
    return float(legs @ np.arange(len(perm), 0, -1))


def test_the_latency_descent_leaves_no_reversal_or_move_that_lowers_the_sum():
    rng = np.random.default_rng(7)
    for _ in range(60):
        n = int(rng.integers(3, 11))
        points = rng.integers(0, 9, (n, 2))
        distance = np.abs(points[:, None] - points[None]).sum(axis=2).astype(float)
        perm = _latency_descent(distance)
        assert sorted(perm.tolist()) == list(range(1, n))
        best = arrival_sum(distance, perm)
        assert best <= arrival_sum(distance, np.arange(1, n)) + 1e-9
        m = n - 1
        for i in range(m):  # by brute force, against the scores it computes from prefix sums
            for j in range(i + 2, m + 1):
                reversed_ = np.concatenate([perm[:i], perm[i:j][::-1], perm[j:]])
                assert arrival_sum(distance, reversed_) >= best - 1e-9
            for b in range(m):
                moved = np.insert(np.delete(perm, i), b, perm[i])
                assert arrival_sum(distance, moved) >= best - 1e-9


def test_points_on_a_line_are_collected_from_the_nearest_out():
    # from 0 the points at 3, 1, 4, 2 along a line: the sum of arrival times is least going
    # out once, 1 + 2 + 3 + 4 = 10 (the order given costs 3 + 5 + 8 + 10 = 26)
    at = np.array([0, 3, 1, 4, 2])
    distance = np.abs(at[:, None] - at[None]).astype(float)
    perm = _latency_descent(distance)
    assert at[perm].tolist() == [1, 2, 3, 4]
    assert arrival_sum(distance, perm) == 10.0


def tail_moves(cells, tail):
    """Moves of the walk from its last first visit outside ``tail`` to its end."""
    firsts = list(dict.fromkeys(tuple(c) for c in cells.tolist()))
    last = next(c for c in reversed(firsts) if c not in tail)
    return len(cells) - 1 - [tuple(c) for c in cells.tolist()].index(last)


def left_unordered_16x16(monkeypatch, target):
    """:func:`collected_16x16` with its cells left for the end, collected in the order they
    were left (``left_for_the_end`` without its last step), and its score."""
    grid, walk = collected_16x16(target)
    with monkeypatch.context() as m:
        m.setattr(defer, "ordered_tail", lambda cells, free, score, value: (cells, value))
        left, value = left_for_the_end(
            walk,
            grid.free_mask(),
            lambda c: expected(c, grid, target),
            expected(walk, grid, target),
        )
    return grid, walk, left, value


def test_the_cells_left_for_the_end_are_collected_in_a_shorter_order_and_e_t_drops(
    monkeypatch,
):
    target = Target(dx=0.5, dy=0.5)
    grid, walk, left, left_score = left_unordered_16x16(monkeypatch, target)
    free = grid.free_mask()

    def score(c):
        return expected(c, grid, target)

    result, value = ordered_tail(left, free, score, left_score)
    check_cells(result, grid, start=(0, 0))
    assert covers(result, grid)
    assert value == score(result)
    # 88.283 -> 88.234, by both models
    assert exact_expected(result, grid, target) < exact_expected(left, grid, target) - 0.04
    assert abs(exact_expected(result, grid, target) - value) < 1e-9
    # the same walk up to the tail, the same cells in it, reached in fewer moves
    firsts = list(dict.fromkeys(tuple(c) for c in left.tolist()))
    after = list(dict.fromkeys(tuple(c) for c in result.tolist()))
    k = next(q for q in range(len(firsts)) if firsts[q] != after[q])
    assert set(firsts[k:]) == set(after[k:]) and len(firsts) - k >= 3
    tail = set(firsts[k:])
    assert tail_moves(result, tail) < tail_moves(left, tail)
    # the planner's walk is this one
    assert left_for_the_end(walk, free, score, score(walk))[1] == value


def test_a_tail_order_that_does_not_score_strictly_lower_is_not_taken(monkeypatch):
    target = Target(dx=0.5, dy=0.5)
    grid, _, left, _ = left_unordered_16x16(monkeypatch, target)
    tries = []

    def tie(cells):
        tries.append(cells)
        return 1.0

    result, value = ordered_tail(left, grid.free_mask(), tie, 1.0)
    assert len(tries) == 1 and not np.array_equal(tries[0], left)  # a new order was tried
    assert result is left and value == 1.0


def test_left_for_the_end_scores_a_bounded_number_of_sets():
    """On a checker of one-cell holes almost every first visit is a dead end (300 sets
    scored on 32 x 32 without a cap; 1080 on 64 x 64, 43 s): the default cap scores 256
    there, ``tries`` fewer, and each result is still never above the walk's score."""
    free = np.ones((32, 32), dtype=bool)
    free[1::2, 1::2] = False
    grid, target = Grid(rows=32, cols=32, cell_size=1.0, free=free), Target(dx=0.5, dy=0.5)
    walk = plan("probabilistic", grid, target, beam=0)
    calls = []

    def score(cells):
        calls.append(len(cells))
        return expected(cells, grid, target)

    base = expected(walk, grid, target)
    for tries, scored in ((None, 256), (5, 5), (0, 0)):
        calls.clear()
        cells, cells_score = left_for_the_end(walk, free, score, base, tries=tries)
        assert scored <= len(calls) <= scored + 1  # + 1: the tail's order, scored once
        assert cells_score <= base
        np.testing.assert_allclose(cells_score, expected(cells, grid, target), rtol=1e-12)


def test_a_deadline_bounds_left_for_the_end_by_time_instead_of_by_count():
    """On a 16 x 16 checker of one-cell holes: without a deadline the cap bounds the sets
    scored; a deadline that has passed scores nothing (not even the tail's order) and gives
    the walk back; one far off scores every set, past the cap, as many as no cap does, with
    the same result."""
    free = np.ones((16, 16), dtype=bool)
    free[1::2, 1::2] = False
    grid, target = Grid(rows=16, cols=16, cell_size=1.0, free=free), Target(dx=0.5, dy=0.5)
    walk = plan("probabilistic", grid, target, budget=0)
    base = expected(walk, grid, target)
    counts, results = {}, {}
    for label, tries, deadline in (
        ("cap", 5, None),
        ("passed", 5, time.perf_counter() - 1),
        ("far off", 5, time.perf_counter() + 3600),
        ("no cap", 10**6, None),
    ):
        calls = []

        def score(cells, calls=calls):
            calls.append(1)
            return expected(cells, grid, target)

        results[label] = left_for_the_end(walk, free, score, base, tries=tries, deadline=deadline)
        counts[label] = len(calls)
    assert 5 <= counts["cap"] <= 6  # + 1: the tail's order, scored once
    assert counts["passed"] == 0
    assert results["passed"][0] is walk and results["passed"][1] == base
    assert counts["far off"] == counts["no cap"] > 20
    np.testing.assert_array_equal(results["far off"][0], results["no cap"][0])
    assert results["far off"][1] < results["cap"][1] <= base


def test_collected_starts_no_try_after_its_deadline():
    grid, target = Grid(rows=16, cols=16, cell_size=1.0), Target(dx=0.5, dy=0.5)
    free = grid.free_mask()
    walk = defer_hop_cells(strip_layout(free, (0, 0), parity=1, sense=1, spacing=2), free)
    base = expected(walk, grid, target)
    counts, results = {}, {}
    for label, deadline in (("passed", time.perf_counter() - 1), ("none", None)):
        calls = []

        def score(cells, calls=calls):
            calls.append(1)
            return expected(cells, grid, target)

        results[label] = defer.collected(walk, free, score, base, deadline)
        counts[label] = len(calls)
    assert counts["passed"] == 0 and results["passed"][0] is walk
    assert counts["none"] > 0 and results["none"][1] < base  # it has tries that gain here


def test_shared_transfers_give_each_try_the_walk_it_builds_alone():
    grid = Grid(rows=20, cols=20, cell_size=1.0)
    free = grid.free_mask()
    strips = strip_layout(free, (0, 0), parity=1, sense=1, spacing=2)
    order = [tuple(c) for c in first_visits(strips)[0].tolist()]
    shared = SharedTransfers()
    base = walk_through(order, free, shared=(shared, ()))
    assert np.array_equal(base, walk_through(order, free))
    kept = len(shared.paths)
    assert kept > 0
    told_wrong = 0
    for x in order[5::7]:
        blocked = free.copy()
        blocked[x] = False
        rest = [cell for cell in order if cell != x]
        alone = walk_through(rest, blocked)
        assert np.array_equal(walk_through(rest, blocked, shared=(shared, [x])), alone)
        # told the masks are the same, the walk takes transfers through the blocked cell
        misled = SharedTransfers()
        misled.paths.update(shared.paths)
        wrong = walk_through(rest, blocked, shared=(misled, ()))
        told_wrong += not np.array_equal(wrong, alone)
    assert told_wrong > 0


def test_a_long_chain_of_kept_walks_is_rebuilt_without_recursion():
    # each walk kept from the one before (as the steps keep tries); a budget lets the chain
    # grow past Python's recursion limit, so the rebuild walks it in a loop
    import sys

    free = np.ones((2, 3), dtype=bool)
    cells = np.array([[0, 0], [0, 1], [0, 2], [1, 2], [1, 1], [1, 0]], dtype=np.int64)
    root = defer._Walked(cells, 0.0, free, shared=SharedTransfers())
    chain = [root]
    for _ in range(sys.getrecursionlimit() + 100):
        chain.append(defer._Walked(cells, 0.0, free, chain[-1]))
    rebuilt, length = chain[-1].rebuilt_to(len(chain[-1].order))
    np.testing.assert_array_equal(rebuilt, cells)
    assert length == len(cells)
    fresh = defer._Walked(cells, 0.0, free, chain[-1])
    fresh._same = len(cells) - 1  # a try that leaves the last cell: rebuilt from the chain
    np.testing.assert_array_equal(fresh._whole()[0], cells)


def test_the_planners_budget_bounds_its_tries(monkeypatch):
    """With a clock that reads 1 ms later each time it is read, the tries of the steps after
    the layouts are a function of the budget: none for 0, more for a larger budget, and for
    a long one every try, which on an open square is the default's fixed number (its cap,
    one set per eight free cells, is not reached there), with the default's walk. E[T] is
    never higher for more tries (they are made in the same order, each kept only if it
    scores lower)."""
    from types import SimpleNamespace

    from robosurvey.coverage.planners import improve, probabilistic

    grid, target = Grid(rows=24, cols=24, cell_size=1.0), Target(dx=0.5, dy=0.5)
    tick = iter(range(10**9))
    clock = SimpleNamespace(perf_counter=lambda: next(tick) * 1e-3)
    for module in (defer, probabilistic, improve):
        monkeypatch.setattr(module, "time", clock)
    scored = defer.scored
    counts, walks = {}, {}
    for budget in (0.0, 0.004, 0.02, 60.0, None):
        calls = []

        def counted(*args, calls=calls):
            calls.append(1)
            return scored(*args)

        monkeypatch.setattr(defer, "scored", counted)
        walks[budget] = plan("probabilistic", grid, target, budget=budget)
        counts[budget] = len(calls)
    assert counts[0.0] == 0 < counts[0.004] < counts[0.02] < counts[60.0] == counts[None]
    np.testing.assert_array_equal(walks[60.0], walks[None])
    scores = [expected(walks[b], grid, target) for b in (0.0, 0.004, 0.02, 60.0)]
    assert scores == sorted(scores, reverse=True) and scores[-1] < scores[0]
