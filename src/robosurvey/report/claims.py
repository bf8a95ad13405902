"""The paper's claims, each with the project's verdict and the number behind it."""

from __future__ import annotations

import itertools
from typing import Any

from robosurvey.report.build import Report
from robosurvey.report.html import table
from robosurvey.report.mission import CALIBRATED

__all__ = ["claims_section"]


def _verdict(holds: bool | None) -> str:
    return {True: "holds", False: "fails", None: "partly"}[holds]


def _claims(r: dict[str, Any]) -> list[dict[str, Any]]:
    out = []

    def claim(text: str, where: str, holds: bool | None, evidence: str, number: Any) -> None:
        out.append(
            {
                "claim": text,
                "paper": where,
                "verdict": _verdict(holds),
                "evidence": evidence,
                "number": number,
            }
        )

    sweep = r["sweep"]
    extended = [s for s in sweep if s["object_cells"] != [0.0, 0.0]]
    wins = sum(
        s["probabilistic"]["expected_steps"]
        < min(s["lawnmower"]["expected_steps"], s["floodfill"]["expected_steps"])
        for s in extended
    )
    wins_s = sum(
        s["probabilistic"]["expected_s"]
        < min(s["lawnmower"]["expected_s"], s["floodfill"]["expected_s"])
        for s in extended
    )
    full = "".join(
        f"; {f['grids'] - f['not_better']} of {f['grids']} grids from 5 x 5 to 64 x 64 for "
        f"{f['object_cells'][0]:g} x {f['object_cells'][1]:g}-cell objects"
        for f in r.get("full_sweep", [])
    )
    claim(
        "The probabilistic algorithm performs better than lawn mower and flood fill for a vast "
        "majority of cases.",
        "abstract, VI",
        True,
        f"lower expected detection step on {wins} of {len(extended)} (area, object) cases of the "
        f"square sweep{full}; in seconds on {wins_s} of {len(extended)} (revisits and turns cost "
        "time). For a point object no order can be better: all paths entering each cell once tie.",
        {
            "steps": [wins, len(extended)],
            "seconds": [wins_s, len(extended)],
            "full_sweep": r.get("full_sweep"),
        },
    )
    trends: dict[str, list[tuple[int, float]]] = {}
    for s in extended:
        best = min(s["lawnmower"]["expected_steps"], s["floodfill"]["expected_steps"])
        key = f"{s['object_cells'][0]:g} x {s['object_cells'][1]:g}"
        trends.setdefault(key, []).append(
            (s["side"], 1 - s["probabilistic"]["expected_steps"] / best)
        )
    dips = [
        f"{key} from {a[0]} x {a[0]} to {b[0]} x {b[0]} ({a[1] * 100:.1f} to {b[1] * 100:.1f} %)"
        for key, values in trends.items()
        for a, b in itertools.pairwise(values)
        if b[1] < a[1] - 1e-9
    ]
    default = trends["0.5 x 0.25"]
    claim(
        "As the size of the area increases, the probabilistic algorithm proves to be better.",
        "V",
        True if not dips else None,
        "advantage over the best baseline, object 0.5 x 0.25 cells: "
        + ", ".join(f"{n} x {n}: {m * 100:.1f} %" for n, m in default)
        + (f"; it shrinks only for {'; '.join(dips)}" if dips else "; it grows for every object"),
        {"advantage": trends, "exceptions": dips},
    )
    prob = r["surveying"]["8x8"]["planners"][2]
    claim(
        "The number of steps is the same in all three algorithms, S^2 - 1.",
        "III.A",
        None,
        f"lawn mower and flood fill take A B - 1 steps (63 on 8 x 8; S in the paper's formula "
        f"is the cell size, a slip for A B); the probabilistic path needs revisits to sweep the "
        f"strips worth most first: {prob['steps']} steps, {prob['revisits']} revisits",
        {"steps_8x8": prob["steps"], "revisits": prob["revisits"]},
    )
    pn = [p["paper_pn"] for p in r["surveying"]["8x8"]["planners"]]
    outside = any(v < 0 or v > 1 for curve in pn for v in curve)
    claim(
        "P_n, the probability of finding the object in the n-th cell, approaches unity as the "
        "robot traverses the area.",
        "III.A, V",
        False,
        "the formula, computed verbatim, leaves [0, 1] (its denominator changes sign); the true "
        "conditional probability is what the exact CDF gives, and its numerator S should be "
        "2R + 2dz by the paper's own strip argument",
        {"leaves_unit_interval": outside},
    )
    strips = r["strip_widths_cells"][1]
    claim(
        "A strip with unexplored neighbours covers 2R + 2dz, one with one explored neighbour "
        "2R, one between explored strips 2R - 2dz.",
        "III.A",
        True,
        f"exact for dz = (dx + dy) / pi, half the mean width: 0.5 x 0.25 objects give "
        f"{strips['both_unexplored']:.4f}, {strips['one_explored']:.4f}, "
        f"{strips['both_explored']:.4f} cells (formula {strips['formula_both_unexplored']:.4f}, "
        f"1, {strips['formula_both_explored']:.4f})",
        strips,
    )
    eff = prob["efficiency"]
    claim(
        "The probabilistic algorithm detects the object in the minimum time.",
        "III.A",
        None,
        f"lowest of the three, but not minimal: its search efficiency against Koopman's "
        f"exhaustive-search limit is {eff:.2f} on 8 x 8",
        {"efficiency_8x8": eff},
    )
    robot = r["robot"]
    claim(
        "A_max = 6 S D_w T / W degrees (eq. 4).",
        "III.B",
        False,
        f"eq. 3 simplifies to 3 S D_w T / W: {robot['a_max_rad'] * 57.29578:.1f} degrees for the "
        f"paper's robot, not {robot['a_max_paper_rad'] * 57.29578:.1f}",
        robot,
    )
    bound = r["bound"]
    sup = bound["sup_below_100rpm_1s"]
    claim(
        "An error in cm scale is observed with S < 100 rpm and T < 1 s.",
        "III.D",
        None,
        f"eq. 17 with the correct kinematics stays below {sup['emax_mid_m'] * 100:.1f} cm (cm "
        f"scale), but eq. 16 reaches {sup['emax_m'] * 100:.0f} cm and, with the paper's own "
        f"constant, {sup['emax_paper_m'] * 100:.0f} cm near 100 rpm and 1 s; at the paper's "
        f"60 rpm and 0.25 s it is {bound['corrected']['emax_mid_m'] * 1000:.1f} mm",
        sup,
    )
    claim(
        "The maximum error can be halved by taking the midpoint of the two cases (eq. 17).",
        "III.D",
        True,
        "by construction: the midpoint is equidistant from both end points",
        bound["corrected"],
    )
    sq = {m["name"]: m["final_error_m"] for m in r["square"]["methods"]}
    claim(
        "Crowley's algorithm errs at turns while the paper's algorithm gives the desired "
        "coordinates accurately.",
        "III.E, V",
        False,
        f"the paper's eq. 9 is Crowley & Reignier's midpoint method: both end the 1 m square "
        f"{sq['paper'] * 100:.2f} cm from the truth (quantization); the error shown only comes "
        f"from accumulating the average orientation ({sq['recursive-half']:.2f} m), a "
        f"misreading of Crowley",
        sq,
    )
    floor = r["umbmark"]["quantization_floor_m"]
    claim(
        "The accuracy of the algorithm is proportional to the accuracy of the robot's "
        "kinematics; the encoder's 0.544 cm limits it.",
        "VI",
        True,
        f"UMBmark with no error but quantization: E_max,syst = {floor * 1000:.1f} mm; "
        f"real-size wheel errors (E_d = 1.001, E_b = 0.995) give "
        f"{r['umbmark']['one wheel, no noise']['before']['emax_syst_m'] * 100:.0f} cm, one "
        f"calibration {r['umbmark']['one wheel, no noise']['after']['emax_syst_m'] * 100:.1f} cm",
        floor,
    )
    m = r["mission"]
    claim(
        "The surveying algorithm coupled with the coordinate mapping gives higher accuracy and "
        "object detection in minimal time.",
        "VI",
        None,
        f"without wheel errors objects are reported within "
        f"{m['no error']['reporting_error_m']['max'] * 100:.1f} cm; with real-size wheel errors "
        f"within {m['E_d = 1.001, E_b = 0.995']['reporting_error_m']['max'] * 100:.0f} cm, and "
        f"{m[CALIBRATED]['reporting_error_m']['max'] * 100:.1f} cm once "
        "calibrated: the coupling needs the calibration the paper omits",
        {k: v["reporting_error_m"] for k, v in m.items()},
    )
    return out


def claims_section(report: Report) -> None:
    """Fill the claims section (placed first on the page) from the numbers of the others."""
    claims = _claims(report.results)
    report.results["claims"] = claims
    page = report.page
    page.section("claims", "The paper's claims", first=True)
    rows = [
        [
            c["claim"],
            c["paper"],
            f'<span class="verdict-{c["verdict"]}">{c["verdict"]}</span>',
            c["evidence"],
        ]
        for c in claims
    ]
    page.text(
        "Each claim of the paper, with the project's verdict and the number behind it; the "
        "sections below show how each number was made."
    )
    page.raw(table(["claim", "paper", "verdict", "evidence"], rows, raw_columns=(2,)))
