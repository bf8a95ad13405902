"""The report classes an object by what its pieces do (spanning a cell or not), not by dx < 1."""

import pytest

from robosurvey.coverage.grid import Grid, Target
from robosurvey.report.optimum import OBJECTS, any_walk_gaps, places_every_piece

GRID = Grid(rows=5, cols=6, cell_size=1.0)


@pytest.mark.parametrize(
    ("dx", "dy", "whole"),
    [
        (0.25, 0.25, True),
        (0.9, 0.4, True),  # 0.985 cells across at most
        (0.7, 0.7, True),  # 0.990
        (0.71, 0.71, False),  # 1.004: turned by 45 degrees it spans a cell
        (0.9, 1.2, False),  # dx < 1, yet it spans a cell along y
        (1.0, 1.0, False),
        (1.2, 0.3, False),
    ],
)
def test_the_bound_places_an_object_whole_by_its_geometry(dx, dy, whole):
    assert places_every_piece(GRID, Target(dx=dx, dy=dy)) is whole


def test_the_rules_disagree_on_a_tall_object_and_the_report_follows_the_geometry():
    records = [
        {"object_cells": [0.9, 0.4], "lower_bound_any_walk": 9.0, "optimum": 10.0},
        {"object_cells": [0.9, 1.2], "lower_bound_any_walk": 5.0, "optimum": 10.0},
        {"object_cells": [0.71, 0.71], "lower_bound_any_walk": 6.0, "optimum": 10.0},
    ]
    for rec in records:
        rec["bound_places_every_piece"] = places_every_piece(
            GRID, Target(dx=rec["object_cells"][0], dy=rec["object_cells"][1])
        )
    by_size = [
        1 - r["lower_bound_any_walk"] / r["optimum"] for r in records if r["object_cells"][0] < 1
    ]
    assert by_size == pytest.approx([0.1, 0.5, 0.4])  # what dx < 1 took
    assert any_walk_gaps(records) == pytest.approx([0.1])


def test_on_the_reports_objects_the_two_rules_agree():
    """The report's own objects are classed the same either way (its figures are unchanged)."""
    for dx, dy in OBJECTS:
        assert places_every_piece(GRID, Target(dx=dx, dy=dy)) is (dx < 1)
