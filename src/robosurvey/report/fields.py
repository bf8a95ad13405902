"""Report section on a real field: the shipped L-shaped field with a pond and a prior."""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import NDArray

from robosurvey.coverage.field import Field, prior_from_polygons
from robosurvey.coverage.grid import Target
from robosurvey.coverage.planners import PLANNERS, Start
from robosurvey.coverage.survey import compare_planners
from robosurvey.data import FIELDS_DIR
from robosurvey.io.fields import load_field
from robosurvey.plot.fields import field_comparison_figure, field_figure
from robosurvey.report.build import Report
from robosurvey.report.html import table
from robosurvey.report.surveying import (
    DEFAULT_OBJECT,
    SURVEY_TRIALS,
    _comparison_table,
    _mc_agreement,
)

__all__ = [
    "FIELD_CELL",
    "STARTS",
    "expected_steps_by_case",
    "irregular_field",
    "lowest",
    "montecarlo_agrees",
    "prior_scenarios",
    "shipped_field",
]

FIELD_CELL = 5.0
"""Cell side [m] of the field section: the shipped field is 80 m x 60 m."""

STARTS: tuple[tuple[str, Start | None], ...] = (("from (0, 0)", None), ("own start", "auto"))
"""The two starts of every case: the corner cell, and each planner's own choice."""

AGREEMENT_SIGMAS = 4.0
"""Monte Carlo and exact curves agree when every step is within this many standard errors."""


def irregular_field(report: Report) -> None:
    """The planners on an L-shaped field with a pond and a prior higher near one edge."""
    opts = report.options
    page = report.page
    page.section("field", "Surveying a real field: an L-shape, a pond and a prior")
    field = shipped_field()
    g = field.grid
    target = Target.in_cells(*DEFAULT_OBJECT, cell_size=FIELD_CELL)
    page.text(
        "The shipped example field (<code>robosurvey/data/fields/</code>, longitude and "
        "latitude, RFC 7946): an 80 m x 60 m L with a 16 m x 10 m pond, and a prior four times "
        "as dense within 10 m of the south edge and twice as dense to 20 m. It is projected "
        "to a transverse Mercator frame centred on the field and rasterised at "
        f"{FIELD_CELL:g} m cells along its long side (a cell is free when half of it is in the "
        f"field and off the pond): {g.rows} x {g.cols} cells, {g.n_free} free. The object is "
        f"{target.dx:g} m x {target.dy:g} m, the sensor range half a cell. The planners start "
        "in cell (0, 0), the field's south-west corner, and again where each chooses "
        "(<code>--start auto</code>)."
    )
    report.figure(
        "field_l_pond_prior",
        field_figure(field, title="the shipped L-shaped field"),
        "The field in its metric frame (x east, y north, metres from its centroid): free "
        "cells shaded by the probability that the object lies in each, the pond blue, "
        "blocked cells grey, the field's outline black.",
    )
    comparison = compare_planners(
        g,
        target,
        planners=list(PLANNERS),
        trials=SURVEY_TRIALS(opts.quick),
        rng=opts.seed,
        progress=opts.progress,
    )
    report.figure(
        "field_planners",
        field_comparison_figure(comparison, field),
        "Top: the cumulative probability of detection of each planner on the field with its "
        "prior (lines exact, dots Monte Carlo, dashed Koopman's limit). Below: each path on "
        "the field, from the green start (cell (0, 0)) to the red end.",
    )
    page.raw(_comparison_table(comparison))
    agreement = _mc_agreement(comparison)
    worst = max((float(a["max_cdf_z"]) for a in agreement), default=float("nan"))
    agree = montecarlo_agrees(worst)
    # the same field with the prior along the far edge instead, and with none
    scenarios = prior_scenarios(field)
    north = scenarios["prior near the far edge"]
    far = compare_planners(north.grid, target, planners=list(PLANNERS))
    report.figure(
        "field_planners_far_prior",
        field_comparison_figure(far, north, title="the same field, the prior along its far edge"),
        "The same field with the prior mirrored: four times as dense within 10 m of the far "
        "(north-west) edge, twice as dense to 20 m; every planner from cell (0, 0).",
    )
    labels = [label for label, _ in STARTS]
    results = expected_steps_by_case(scenarios, target)
    page.raw(
        table(
            ["planner"] + [f"{name}, {label}" for name in scenarios for label in labels],
            [
                [planner] + [results[n][label][planner] for n in scenarios for label in labels]
                for planner in PLANNERS
            ],
            caption="expected detection step (exact model) on the L-field under three priors, "
            "from the corner and from each planner's own choice of start",
        )
    )
    verdicts = []
    for name in scenarios:
        for label in labels:
            best, low = lowest(results[name][label])
            verdicts.append(f"{name}, {label}: <b>{' and '.join(best)}</b> ({low:.2f})")
    page.text(
        "Lowest expected detection step in each case (rule: smallest exact E[T]; planners "
        "within 1e-12 of it tie): "
        + "; ".join(verdicts)
        + ". Koopman's limit assumes a uniform object, so under a prior a path can beat it: "
        "it is no bound there, and no search efficiency is reported. "
        "Monte Carlo against exact on the shipped "
        f"prior (rule: every step within {AGREEMENT_SIGMAS:g} standard errors): the largest "
        f"deviation is {worst:.2f} sigma, so they {'agree' if agree else 'DISAGREE'}."
    )
    report.results["field"] = {
        "field": field.to_dict(),
        "comparison": comparison.to_dict(),
        "expected_steps": results,
        "montecarlo_max_cdf_z": worst,
        "montecarlo_agrees": agree,
    }


def shipped_field() -> Field:
    """The shipped L-field with its pond and prior, at :data:`FIELD_CELL` cells along its
    long side."""
    return load_field(
        cell_size=FIELD_CELL,
        area=FIELDS_DIR / "l-field.geojson",
        obstacles=FIELDS_DIR / "l-field-pond.geojson",
        prior=FIELDS_DIR / "l-field-prior.geojson",
        angle="auto",
    )


def prior_scenarios(field: Field) -> dict[str, Field]:
    """The field under its own prior, under that prior mirrored to the far edge, and uniform
    (the three cases of the section's table and of ``docs/fields.md``)."""
    return {
        "prior near the start's edge": field,
        "prior near the far edge": field.with_prior(_far_edge_prior(field)),
        "uniform": field.with_prior(None),
    }


def expected_steps_by_case(
    scenarios: dict[str, Field], target: Target
) -> dict[str, dict[str, dict[str, float]]]:
    """Exact expected detection step of every planner in each scenario from each of
    :data:`STARTS`: ``[scenario][start label][planner]``."""
    results: dict[str, dict[str, dict[str, float]]] = {}
    for name, case in scenarios.items():
        results[name] = {}
        for label, start in STARTS:
            c = compare_planners(case.grid, target, planners=list(PLANNERS), start=start)
            results[name][label] = {e.name: e.expected_steps for e in c.evaluations}
    return results


def lowest(expected: dict[str, float]) -> tuple[list[str], float]:
    """The planners with the smallest expected detection step (those within a relative
    1e-12 of it tie) and that step.

    >>> lowest({"a": 3.0, "b": 2.0, "c": 2.0})
    (['b', 'c'], 2.0)
    """
    low = min(expected.values())
    return [n for n, v in expected.items() if v <= low * (1 + 1e-12)], low


def montecarlo_agrees(max_sigmas: float) -> bool:
    """The rule of the Monte Carlo check: agreement when the largest deviation of any step of
    any curve is at most :data:`AGREEMENT_SIGMAS` standard errors (NaN, no Monte Carlo: no).

    >>> montecarlo_agrees(3.9), montecarlo_agrees(4.1), montecarlo_agrees(float("nan"))
    (True, False, False)
    """
    return bool(max_sigmas <= AGREEMENT_SIGMAS)


def _far_edge_prior(field: Field) -> NDArray[np.float64]:
    """The shipped prior's bands mirrored to the grid's far edge (its last rows): weight 1
    everywhere, 1 more within 20 m of the far edge, 2 more within 10 m (weighted polygons in
    the grid frame, taken to the metric frame)."""
    g = field.grid
    top = g.rows * g.cell_size
    width = g.cols * g.cell_size
    bands = [(shapely.box(0, 0, width, top), 1.0)]
    bands += [(shapely.box(0, top - depth, width, top), w) for depth, w in ((20, 1.0), (10, 2.0))]
    return prior_from_polygons(
        field, [(field.placement.geometry_to_metric(b), w) for b, w in bands]
    )
