"""Report sections on UMBmark: simulated and real, before and after calibration."""

from __future__ import annotations

import itertools
import math

import numpy as np

from robosurvey.data import optiodom_set
from robosurvey.errors import InputError
from robosurvey.io.optiodom import read_optiodom
from robosurvey.odometry.calibration import calibrate_lsq
from robosurvey.odometry.simulator import RobotErrors
from robosurvey.odometry.umbmark import (
    calibrate_recorded,
    calibrate_simulated,
    simulate_umbmark,
    umbmark_from_runs,
)
from robosurvey.plot.umbmark import umbmark_figure
from robosurvey.report.build import Report
from robosurvey.report.campaigns import campaign_rows, report_campaign
from robosurvey.report.html import table
from robosurvey.robot import PAPER_ROBOT

__all__ = ["REAL_SIZE", "SLIP", "umbmark_sections"]

REAL_SIZE = RobotErrors(ed=1.001, eb=0.995)
"""Systematic errors of real-robot size: a few decimetres of E_max,syst on a 4 m square."""
SLIP = 0.002
"""Each wheel's travel off by N(0, 0.2 %) every interval: a lab floor."""
DATA = optiodom_set("square-230620202317")
"""The real runs (shipped with the package); ``ReportOptions.data_dir`` overrides."""


def _label(turns: str, slip: float, iterations: int) -> str:
    kind = "one wheel" if turns == "pivot" else "on the spot"
    noise = "no noise" if slip == 0 else f"slip {slip * 100:g} %"
    return f"{kind}, {noise}" + (f", {iterations} iterations" if iterations > 1 else "")


def umbmark_sections(report: Report) -> None:
    """UMBmark in simulation (with the cancelling robot), on real runs, and least squares."""
    page = report.page
    opts = report.options
    page.section("umbmark", "UMBmark and calibration (beyond the paper)")
    page.text(
        "The paper runs only the unidirectional square path. Borenstein and Feng's UMBmark runs "
        "it clockwise and counter-clockwise and derives the wheel-diameter ratio E_d and the "
        "wheelbase error E_b from the two centres of gravity of the return errors. The "
        "simulated robot drives by its own odometry (each move ends at the encoder pulse "
        "nearest its goal), so a calibrated robot really drives a better square."
    )
    results = report.results.setdefault("umbmark", {})
    # the table: the campaign umbmark-simulated (turn kind x slip x iterations), seeded from
    # its cases' keys and the report's seed; the figure's case in full, as the command runs it
    first = calibrate_simulated(PAPER_ROBOT, errors=REAL_SIZE, turns="pivot", rng=opts.seed)
    results["one wheel, no noise"] = first.to_dict()
    campaign = report_campaign("umbmark-simulated").replaced(fixed={"replicate": opts.seed})
    frame = campaign_rows(report, campaign).set_index(["turns", "slip", "iterations"])
    axes = dict(campaign.axes)
    simulated = []
    for turns, slip, iterations in itertools.product(
        axes["turns"], axes["slip"], axes["iterations"]
    ):
        row = frame.loc[(turns, slip, iterations)]
        simulated.append(
            {
                "case": _label(turns, slip, iterations),
                "turns": turns,
                "slip": slip,
                "iterations": iterations,
                "seed": int(row["seed"]),
                **{
                    m: float(row[m])
                    for m in (
                        "emax_syst_before_m",
                        "emax_syst_after_m",
                        "improvement",
                        "ed_found",
                        "eb_found",
                    )
                },
            }
        )
    results["simulated"] = simulated
    floor = simulate_umbmark(PAPER_ROBOT, errors=RobotErrors(), turns="pivot")
    results["quantization_floor_m"] = floor.emax_syst
    page.raw(
        table(
            [
                "simulation (paper's robot, E_d = 1.001, E_b = 0.995, 4 m, 5 runs each way)",
                "E_max,syst before (cm)",
                "after (cm)",
                "improvement",
                "E_d found",
                "E_b found",
            ],
            [
                [
                    c["case"],
                    c["emax_syst_before_m"] * 100,
                    c["emax_syst_after_m"] * 100,
                    c["improvement"],
                    c["ed_found"],
                    c["eb_found"],
                ]
                for c in simulated
            ],
            caption="the campaign umbmark-simulated (robosurvey campaign run on "
            "src/robosurvey/report/campaigns/umbmark-simulated.toml)",
        )
    )
    page.text(
        "The encoder quantization of the paper's robot (0.544 cm per pulse, a heading step of "
        f"R/W = {math.degrees(PAPER_ROBOT.resolution / PAPER_ROBOT.wheel_separation):.1f} "
        f"degrees) quantizes every move, but the odometry sees it: each move ends just past a "
        "pulse, so at every stop the counts are exact, and with no error at all E_max,syst = "
        f"{floor.emax_syst * 1000:.2f} mm. Turning on the spot with wheels the calibration "
        "made unequal, a turn ends at a pulse of one wheel while the other is midway through "
        "one, a heading error of up to that step that changes from turn to turn, as large as "
        "the errors under test; turning on one wheel keeps the stopped wheel exact."
    )
    report.figure(
        "umbmark_simulated",
        umbmark_figure(
            [("before calibration", first.before), ("after one calibration", first.after)]
        ),
        "UMBmark in simulation (the classic figure): return errors of five clockwise "
        "and five counter-clockwise runs, their centres of gravity marked, before and "
        "after one calibration.",
    )
    # the robot whose errors cancel clockwise
    side, b, ed = 4.0, PAPER_ROBOT.wheel_separation, 1.001
    beta = 2 * side * (ed - 1) / ((ed + 1) * b)
    eb = (math.pi / 2) / (math.pi / 2 + beta)
    hidden = simulate_umbmark(PAPER_ROBOT, errors=RobotErrors(ed=ed, eb=eb), turns="pivot")
    r_cw, r_ccw = float(np.hypot(*hidden.cg_cw)), float(np.hypot(*hidden.cg_ccw))
    results["cancelling_robot"] = {
        "ed": ed,
        "eb": eb,
        "r_cw_m": r_cw,
        "r_ccw_m": r_ccw,
        "emax_syst_m": hidden.emax_syst,
    }
    report.figure(
        "umbmark_cancelling",
        umbmark_figure([(f"E_d = 1.001, E_b = {eb:.4f}", hidden)]),
        f"Why the unidirectional test is not enough: with E_d = 1.001 and E_b = {eb:.4f} "
        "the turn error cancels the leg curvature clockwise: the paper's test "
        f"returns within {r_cw * 100:.1f} cm, while counter-clockwise the robot misses "
        f"by {r_ccw * 100:.0f} cm.",
    )
    # real runs
    page.heading("Real runs: OptiOdom (Sousa et al. 2022)")
    paths = sorted((opts.data_dir or DATA).glob("*_run-*.csv"))
    if not paths:
        page.text(
            f"The real runs were not found in {opts.data_dir or DATA} (they ship in the "
            "package's data folder); this part is left out."
        )
        results["real"] = None
        return
    spec, side_real, recorded = read_optiodom(paths)
    if side_real is None:
        raise InputError("the OptiOdom metadata of the report's data set has no side L")
    real = calibrate_recorded(recorded, spec, side=side_real)
    pieces = [piece for run in recorded for piece in run.pieces(4)]
    lsq = calibrate_lsq(pieces, spec)
    lsq_after = umbmark_from_runs(recorded, lsq.corrected, side=side_real)
    results["real"] = {
        **real.to_dict(),
        "side_m": side_real,
        "lsq": {**lsq.to_dict(spec), "emax_syst_after_m": lsq_after.emax_syst},
    }
    report.figure(
        "umbmark_real",
        umbmark_figure([("nominal parameters", real.before), ("UMBmark-corrected", real.after)]),
        "Ten real runs (0.75 m square, motion-capture truth) of a differential-drive "
        "robot: the recorded ticks integrated with the nominal parameters and again "
        "with UMBmark's corrections (in sample).",
    )
    umbmark_doc, lsq_doc = results["real"]["estimate"], results["real"]["lsq"]
    rows = [
        ("nominal", 1.0, 1.0, spec, real.before),
        (
            "UMBmark (Borenstein & Feng)",
            umbmark_doc["ed"],
            umbmark_doc["eb"],
            real.corrected,
            real.after,
        ),
        (
            f"least squares (Antonelli et al.), {len(pieces)} pieces",
            lsq_doc["ed"],
            lsq_doc["eb"],
            lsq.corrected,
            lsq_after,
        ),
    ]
    page.raw(
        table(
            [
                "method",
                "E_d",
                "E_b",
                "left D (mm)",
                "right D (mm)",
                "wheelbase (mm)",
                "E_max,syst after (cm)",
            ],
            [
                [
                    label,
                    ed,
                    eb,
                    *(d * 1000 for d in corrected.wheel_diameters),
                    corrected.wheel_separation * 1000,
                    after.emax_syst * 100,
                ]
                for label, ed, eb, corrected, after in rows
            ],
            caption="calibration of the real robot from its ten runs",
        )
    )
