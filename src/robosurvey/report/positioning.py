"""Report sections on positioning: figures 8-10, Tables 1 and 2, the error bound."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from robosurvey.odometry.bounds import bound_table, interval_error_bound
from robosurvey.odometry.methods import METHODS, integrate
from robosurvey.odometry.simulator import pivot, simulate
from robosurvey.odometry.square import run_square
from robosurvey.plot.odometry import (
    bound_figure,
    chassis_figure,
    flowchart_figure,
    left_turn_figure,
    square_figure,
)
from robosurvey.report.build import Report
from robosurvey.report.html import table
from robosurvey.robot import PAPER_ROBOT

__all__ = ["odometry_sections"]


def _pose_rows(
    labels: tuple[str, ...], truth: NDArray[np.float64], poses: NDArray[np.float64]
) -> list[list[object]]:
    rows: list[list[object]] = []
    for label, t, p in zip(labels, truth, poses, strict=True):
        rows.append(
            [
                label,
                t[0] * 100,
                t[1] * 100,
                math.degrees(t[2]),
                p[0] * 100,
                p[1] * 100,
                math.degrees(p[2]),
                math.hypot(p[0] - t[0], p[1] - t[1]) * 100,
            ]
        )
    return rows


def odometry_sections(report: Report) -> None:
    """The robot, its movements, the coordinate computation, the square path, the bound."""
    page = report.page
    spec = PAPER_ROBOT
    page.section("positioning", "Positioning: the paper's odometry (figures 8-10, eq. 1-17)")
    report.figure(
        "fig8_chassis",
        chassis_figure(spec),
        "Figure 8 (regenerated): the paper's robot, two driven wheels and a castor; the "
        "reference point C is the middle of the wheel axle.",
    )
    page.raw(
        table(
            ["quantity", "paper", "correct", "unit"],
            [
                ["D_max (eq. 2)", spec.d_max * 100, spec.d_max * 100, "cm per interval"],
                ["A_max (eq. 3)", math.degrees(spec.a_max), math.degrees(spec.a_max), "degrees"],
                [
                    "A_max (eq. 4, simplified)",
                    math.degrees(spec.a_max_paper),
                    math.degrees(spec.a_max),
                    "degrees",
                ],
                ["P_max (eq. 5)", spec.p_max, spec.p_max, "pulses per interval"],
            ],
            caption="derived quantities of the paper's robot (T = 0.25 s, S = 60 rpm, W = 15 cm, "
            "D_w = 5 cm, R = 0.544 cm/pulse): eq. 4 simplifies eq. 3 with a factor 6 where 3 is "
            "right",
        )
    )
    report.results["robot"] = {
        "d_max_m": spec.d_max,
        "a_max_rad": spec.a_max,
        "a_max_paper_rad": spec.a_max_paper,
        "p_max": spec.p_max,
    }
    sim = simulate([pivot(spec, 3 * spec.a_max)], spec)
    report.figure(
        "fig9_left_turn",
        left_turn_figure(spec, sim.times, sim.poses, sim.counts),
        "Figure 9 (regenerated): three estimation intervals of a left turn on one wheel, "
        "from the ground-truth simulator, with the pulses counted in each. A full "
        "interval turns 15 degrees (eq. 3), not the 30 of eq. 4.",
    )
    report.figure(
        "fig10_flowchart",
        flowchart_figure(),
        "Figure 10 (regenerated): the coordinate computation every T, as the project "
        "implements the paper's method.",
    )
    # paper = midpoint
    rng = np.random.default_rng(report.options.seed)
    left, right = rng.integers(0, 9, 10_000), rng.integers(0, 9, 10_000)
    same = rng.random(10_000) < 0.3
    right[same] = left[same]
    difference = float(
        np.max(
            np.abs(
                integrate(left, right, spec, method="paper")
                - integrate(left, right, spec, method="midpoint")
            )
        )
    )
    report.results["paper_vs_midpoint_max_m"] = difference
    page.text(
        "<b>The paper's method is the midpoint method.</b> With phi(0) = theta(0), eq. 9 gives "
        "phi(k) = (theta(k) + theta(k-1)) / 2 by induction, the heading halfway through the "
        "interval, which is Crowley and Reignier's second-order method as it is usually read; in "
        "movement 1 (P_diff = 0) theta(k) = phi(k), so the choice of Q never changes a pose. On "
        f"10,000 random intervals the two differ by at most {difference:.1e} m (rounding). The "
        "error the paper finds in 'Crowley's algorithm' appears only when the average "
        "orientation itself is accumulated, phi(k) = phi(k-1) + dtheta(k)/2 (the "
        "<code>recursive-half</code> method below)."
    )
    # Tables 1 and 2
    page.heading("Tables 1 and 2: the unidirectional square path (section III.E)")
    result = run_square(spec, side=1.0)
    report.results["square"] = result.to_dict()
    header = [
        "reading after",
        "true x (cm)",
        "true y (cm)",
        "true theta (deg)",
        "x (cm)",
        "y (cm)",
        "theta (deg)",
        "error (cm)",
    ]
    page.raw(
        table(
            header,
            _pose_rows(result.labels, result.truth, result.corners["paper"]),
            caption="Table 1 (regenerated): the paper's method (identical to midpoint), "
            "1 m square in the fourth quadrant, turns on one wheel, no error but encoder "
            "quantization; readings at the first estimation instant after each change of "
            "movement",
        )
    )
    page.raw(
        table(
            header,
            _pose_rows(result.labels, result.truth, result.corners["recursive-half"]),
            caption="Table 2 (regenerated): the accumulated half heading "
            "(recursive-half), the error the paper attributes to Crowley's algorithm",
        )
    )
    page.raw(
        table(
            ["method", "final position error (cm)"],
            [[name, result.final_errors[name] * 100] for name in METHODS],
            caption="return to the start",
        )
    )
    report.figure(
        "square_path",
        square_figure(result),
        "The square path: every method's trajectory over the simulator's truth.",
    )
    # eq. 12-17
    page.heading("The error inside one interval (eq. 12-17)")
    paper = interval_error_bound(spec, kinematics="paper")
    correct = interval_error_bound(spec, kinematics="correct")
    rows = bound_table(spec)
    corner = bound_table(spec, rpms=(99.999,), intervals=(0.99999,))[0]
    report.results["bound"] = {
        "paper_constants": {"emax_m": paper.emax, "emax_mid_m": paper.emax_mid},
        "corrected": {"emax_m": correct.emax, "emax_mid_m": correct.emax_mid},
        "table": [
            {
                "rpm": r.rpm,
                "T": r.interval,
                "emax_m": r.correct.emax,
                "emax_mid_m": r.correct.emax_mid,
                "emax_paper_m": r.paper.emax,
                "emax_mid_paper_m": r.paper.emax_mid,
            }
            for r in rows
        ],
        "sup_below_100rpm_1s": {
            "emax_paper_m": corner.paper.emax,
            "emax_mid_paper_m": corner.paper.emax_mid,
            "emax_m": corner.correct.emax,
            "emax_mid_m": corner.correct.emax_mid,
        },
    }
    page.text(
        f"For the paper's robot: E_max = {paper.emax * 100:.3f} cm with the paper's constants "
        f"(eq. 16), {paper.emax_mid * 100:.3f} cm taking the midpoint (eq. 17); with the correct "
        f"kinematics {correct.emax * 100:.3f} and {correct.emax_mid * 100:.3f} cm. Both cases "
        "share the turn's displacement, so eq. 16 is 2 v (T - x) sin(A(x)/2), largest near "
        "x = T/2. Near S = 100 rpm and T = 1 s the bound reaches "
        f"{corner.correct.emax_mid * 100:.1f}"
        f" cm (eq. 17, correct kinematics), {corner.paper.emax_mid * 100:.1f} cm with the paper's "
        f"constant, and {corner.correct.emax * 100:.1f} / {corner.paper.emax * 100:.1f} cm for "
        "eq. 16."
    )
    page.raw(
        table(
            [
                "S (rpm)",
                "T (s)",
                "E_max eq. 16 (cm)",
                "eq. 17 (cm)",
                "paper's constants eq. 16 (cm)",
                "eq. 17 (cm)",
            ],
            [
                [
                    r.rpm,
                    r.interval,
                    r.correct.emax * 100,
                    r.correct.emax_mid * 100,
                    r.paper.emax * 100,
                    r.paper.emax_mid * 100,
                ]
                for r in rows
            ],
            caption="the bound over wheel speed and interval",
        )
    )
    report.figure(
        "bound",
        bound_figure(rows),
        "The worst-case position uncertainty in one interval, eq. 16 (lines) and eq. 17 "
        "(dotted), with the paper's constant and with the correct kinematics; the grey "
        "lines mark 1 cm and 10 cm.",
    )
