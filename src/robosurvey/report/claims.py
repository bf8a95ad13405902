"""The paper's claims, each judged from the numbers of the other sections by a stated rule.

Every claim is a function from the report's results to a :class:`Claim`: it picks its evidence
(looking planners and methods up by name), and a rule, written out in :attr:`Claim.rule` and
shown beside the verdict on the page, turns the evidence into ``holds``, ``partly`` or
``fails``. No verdict is typed in: feed evidence that contradicts a claim and its verdict
changes (``tests/test_report.py`` does exactly that for every claim).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any, Literal

from robosurvey.report.build import Report
from robosurvey.report.html import table
from robosurvey.report.mission import CALIBRATED

__all__ = ["CLAIMS", "Claim", "Verdict", "claims_section", "evaluate_claims"]

Verdict = Literal["holds", "partly", "fails"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Claim:
    """One claim of the paper with the verdict its evidence gives under ``rule``."""

    claim: str
    paper: str
    rule: str
    verdict: Verdict
    evidence: str
    number: Any


def _judge(holds: bool, partly: bool = False) -> Verdict:
    return "holds" if holds else "partly" if partly else "fails"


def _planner(r: dict[str, Any], grid: str, name: str) -> dict[str, Any]:
    for planner in r["surveying"][grid]["planners"]:
        if planner["name"] == name:
            return dict(planner)
    raise KeyError(f"no planner {name!r} in the {grid} results")


VAST_MAJORITY = 0.9
"""Share of cases that makes "a vast majority"."""


def _majority(r: dict[str, Any]) -> Claim:
    extended = [s for s in r["sweep"] if s["object_cells"] != [0.0, 0.0]]

    def wins(unit: str) -> int:
        return sum(
            s["probabilistic"][unit] < min(s["lawnmower"][unit], s["floodfill"][unit])
            for s in extended
        )

    steps, seconds, cases = wins("expected_steps"), wins("expected_s"), len(extended)
    full = "".join(
        f"; {f['grids'] - f['not_better']} of {f['grids']} grids from 5 x 5 to 64 x 64 for "
        f"{f['object_cells'][0]:g} x {f['object_cells'][1]:g}-cell objects"
        for f in r.get("full_sweep") or []
    )
    share = steps / cases if cases else 0.0
    return Claim(
        claim="The probabilistic algorithm performs better than lawn mower and flood fill for "
        "a vast majority of cases.",
        paper="abstract, VI",
        rule=f"holds if its expected detection step is the lowest in at least "
        f"{VAST_MAJORITY:.0%} of the (area, object) cases of the sweep; partly if in more "
        "than half; fails otherwise",
        verdict=_judge(share >= VAST_MAJORITY, share > 0.5),
        evidence=f"lowest expected detection step on {steps} of {cases} cases of the square "
        f"sweep{full}; in seconds on {seconds} of {cases} (revisits and turns cost time). For a "
        "point object no order can be better: all paths entering each cell once tie.",
        number={"steps": [steps, cases], "seconds": [seconds, cases], "share": share},
    )


def _area_size(r: dict[str, Any]) -> Claim:
    trends: dict[str, list[tuple[int, float]]] = {}
    for s in r["sweep"]:
        if s["object_cells"] == [0.0, 0.0]:
            continue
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
    overall = all(values[-1][1] > values[0][1] for values in trends.values() if values)
    shown = trends.get("0.5 x 0.25") or next(iter(trends.values()), [])
    return Claim(
        claim="As the size of the area increases, the probabilistic algorithm proves to be "
        "better.",
        paper="V",
        rule="holds if its advantage over the best baseline grows with every step up in area, "
        "for every object; partly if it is larger on the largest area than on the smallest "
        "for every object; fails otherwise",
        verdict=_judge(not dips and overall, overall),
        evidence="advantage over the best baseline, object 0.5 x 0.25 cells: "
        + ", ".join(f"{n} x {n}: {m * 100:.1f} %" for n, m in shown)
        + (f"; it shrinks for {'; '.join(dips)}" if dips else "; it grows for every object"),
        number={"advantage": trends, "exceptions": dips},
    )


def _same_steps(r: dict[str, Any]) -> Claim:
    grid = r["surveying"]["8x8"]["grid"]
    cells = grid["rows"] * grid["cols"]
    steps = {
        name: _planner(r, "8x8", name)["steps"]
        for name in ("lawnmower", "floodfill", "probabilistic")
    }
    equal = sum(n == cells - 1 for n in steps.values())
    return Claim(
        claim="The number of steps is the same in all three algorithms, S^2 - 1.",
        paper="III.A",
        rule="holds if all three paths take A B - 1 steps on 8 x 8 (S in the paper's formula is "
        "the cell size, a slip for A B); partly if two do; fails otherwise",
        verdict=_judge(equal == 3, equal == 2),
        evidence=", ".join(f"{name} {n}" for name, n in steps.items())
        + f" steps, against A B - 1 = {cells - 1}; "
        f"{_planner(r, '8x8', 'probabilistic')['revisits']} revisits by the probabilistic path",
        number=steps,
    )


def _pn_unity(r: dict[str, Any]) -> Claim:
    curves = {p["name"]: p["paper_pn"] for p in r["surveying"]["8x8"]["planners"]}
    outside = sorted(name for name, c in curves.items() if min(c) < 0 or max(c) > 1)
    ends = {name: c[-1] for name, c in curves.items()}
    at_one = all(abs(v - 1) < 1e-9 for v in ends.values())
    return Claim(
        claim="P_n, the probability of finding the object in the n-th cell, approaches unity "
        "as the robot traverses the area.",
        paper="III.A, V",
        rule="holds if every planner's P_n (the paper's formula, computed verbatim) stays in "
        "[0, 1] and ends at 1; partly if it stays in [0, 1]; fails otherwise",
        verdict=_judge(not outside and at_one, not outside),
        evidence=(
            f"P_n leaves [0, 1] for {', '.join(outside)} (its denominator changes sign)"
            if outside
            else "P_n stays in [0, 1]"
        )
        + "; last values "
        + ", ".join(f"{name} {v:.3g}" for name, v in ends.items())
        + ". Its numerator S should be 2R + 2dz by the paper's own strip argument; the exact "
        "CDF gives the true probabilities",
        number={"leaves_unit_interval": outside, "last": ends},
    )


STRIP_TOLERANCE = 1e-3
"""Relative agreement that makes the strip-width formula "exact"."""


def _strips(r: dict[str, Any]) -> Claim:
    worst = 0.0
    for s in r["strip_widths_cells"]:
        pairs = [
            (s["both_unexplored"], s["formula_both_unexplored"]),
            (s["one_explored"], 1.0),
            (s["both_explored"], s["formula_both_explored"]),
        ]
        worst = max(worst, *(abs(a - b) / max(abs(b), 1.0) for a, b in pairs))
    shown = next(
        (s for s in r["strip_widths_cells"] if s["object"] == "0.5 x 0.25"),
        r["strip_widths_cells"][0],
    )
    return Claim(
        claim="A strip with unexplored neighbours covers 2R + 2dz, one with one explored "
        "neighbour 2R, one between explored strips 2R - 2dz.",
        paper="III.A",
        rule=f"holds if the exact widths agree with the formulas (dz = (dx + dy) / pi, half the "
        f"mean width) within {STRIP_TOLERANCE:.1%} for every object; fails otherwise",
        verdict=_judge(worst <= STRIP_TOLERANCE),
        evidence=f"{shown['object']} objects: {shown['both_unexplored']:.4f}, "
        f"{shown['one_explored']:.4f}, {shown['both_explored']:.4f} cells (formulas "
        f"{shown['formula_both_unexplored']:.4f}, 1, {shown['formula_both_explored']:.4f}); "
        f"largest relative difference over all objects {worst:.1e}",
        number={"largest_relative_difference": worst, "widths": r["strip_widths_cells"]},
    )


MINIMUM_EFFICIENCY = 0.99
"""Search efficiency (Koopman's limit over the planner's E[T]) that counts as "minimum time"."""


def _minimum_time(r: dict[str, Any]) -> Claim:
    expected = {
        name: _planner(r, "8x8", name)["expected_detection_steps"]
        for name in ("lawnmower", "floodfill", "probabilistic")
    }
    lowest = expected["probabilistic"] < min(expected["lawnmower"], expected["floodfill"])
    eff = _planner(r, "8x8", "probabilistic")["efficiency"]
    efficient = eff is not None and eff >= MINIMUM_EFFICIENCY
    return Claim(
        claim="The probabilistic algorithm detects the object in the minimum time.",
        paper="III.A",
        rule=f"holds if its expected detection step on 8 x 8 is the lowest of the three and "
        f"its search efficiency is at least {MINIMUM_EFFICIENCY} (within 1 % of Koopman's "
        "exhaustive-search limit); partly if only the lowest; fails otherwise",
        verdict=_judge(lowest and efficient, lowest),
        evidence="expected detection steps on 8 x 8: "
        + ", ".join(f"{name} {v:.2f}" for name, v in expected.items())
        + (f"; search efficiency {eff:.2f}" if eff is not None else ""),
        number={"expected_steps": expected, "efficiency_8x8": eff},
    )


def _eq4(r: dict[str, Any]) -> Claim:
    robot = r["robot"]
    eq3, eq4 = robot["a_max_rad"], robot["a_max_paper_rad"]
    return Claim(
        claim="A_max = 6 S D_w T / W degrees (eq. 4).",
        paper="III.B",
        rule="holds if eq. 4 gives the turn of eq. 3 (one wheel driving D_max, the other "
        "stopped) to 1e-9; fails otherwise",
        verdict=_judge(abs(eq4 - eq3) <= 1e-9 * abs(eq3)),
        evidence=f"eq. 3 gives {eq3 * 57.29578:.1f} degrees for the paper's robot, eq. 4 "
        f"{eq4 * 57.29578:.1f}: eq. 3 simplifies to 3 S D_w T / W",
        number=robot,
    )


CM_SCALE = 0.1
"""Errors below this [m] are "in cm scale" (under a decimetre)."""


def _cm_scale(r: dict[str, Any]) -> Claim:
    bound = r["bound"]
    sup = bound["sup_below_100rpm_1s"]
    return Claim(
        claim="An error in cm scale is observed with S < 100 rpm and T < 1 s.",
        paper="III.D",
        rule=f"holds if the worst-case error inside one interval (eq. 16, correct kinematics) "
        f"stays below {CM_SCALE * 100:.0f} cm for every S < 100 rpm and T < 1 s; partly if only "
        "the midpoint's (eq. 17) does; fails otherwise",
        verdict=_judge(sup["emax_m"] < CM_SCALE, sup["emax_mid_m"] < CM_SCALE),
        evidence=f"largest over the range: eq. 16 {sup['emax_m'] * 100:.1f} cm, eq. 17 "
        f"{sup['emax_mid_m'] * 100:.1f} cm (with the paper's own constant "
        f"{sup['emax_paper_m'] * 100:.0f} cm); at the paper's 60 rpm and 0.25 s eq. 17 gives "
        f"{bound['corrected']['emax_mid_m'] * 1000:.1f} mm",
        number=sup,
    )


def _halving(r: dict[str, Any]) -> Claim:
    corrected = r["bound"]["corrected"]
    ratio = corrected["emax_mid_m"] / corrected["emax_m"]
    return Claim(
        claim="The maximum error can be halved by taking the midpoint of the two cases (eq. 17).",
        paper="III.D",
        rule="holds if the midpoint's worst case is at most half the worst case (to 1e-9); "
        "partly if it is smaller; fails otherwise",
        verdict=_judge(ratio <= 0.5 + 1e-9, ratio < 1),
        evidence=f"E_max {corrected['emax_m'] * 1000:.3f} mm, midpoint "
        f"{corrected['emax_mid_m'] * 1000:.3f} mm (ratio {ratio:.3f}) for the paper's robot",
        number=corrected,
    )


def _crowley(r: dict[str, Any]) -> Claim:
    errors = {m["name"]: m["final_error_m"] for m in r["square"]["methods"]}
    paper, crowley = errors["paper"], errors["midpoint"]
    return Claim(
        claim="Crowley's algorithm errs at turns while the paper's algorithm gives the desired "
        "coordinates accurately.",
        paper="III.E, V",
        rule="Crowley and Reignier's method is the midpoint method; holds if it ends the "
        "square more than twice as far from the truth as the paper's method; partly if "
        "farther; fails otherwise",
        verdict=_judge(crowley > 2 * paper, crowley > paper + 1e-12),
        evidence=f"the paper's method ends the 1 m square {paper * 100:.2f} cm from the truth, "
        f"the midpoint method {crowley * 100:.2f} cm (the paper's eq. 9 is the midpoint "
        f"method); the error the paper shows comes from accumulating the average orientation "
        f"({errors['recursive-half']:.2f} m), a misreading of Crowley",
        number=errors,
    )


KINEMATICS_FACTOR = 10.0
"""How far above the quantization floor wheel errors must lift E_max,syst for the kinematics
to govern the accuracy."""


def _kinematics(r: dict[str, Any]) -> Claim:
    floor = r["umbmark"]["quantization_floor_m"]
    run = r["umbmark"]["one wheel, no noise"]
    before, after = run["before"]["emax_syst_m"], run["after"]["emax_syst_m"]
    resolution = 0.00544
    governed = before >= KINEMATICS_FACTOR * floor and after < before
    return Claim(
        claim="The accuracy of the algorithm is proportional to the accuracy of the robot's "
        "kinematics; the encoder's 0.544 cm limits it.",
        paper="VI",
        rule=f"holds if real-size wheel errors raise UMBmark's E_max,syst at least "
        f"{KINEMATICS_FACTOR:g}x above the quantization-only floor, calibrating them lowers "
        "it, and the floor is at most one encoder step (0.544 cm); partly if only the first "
        "two; fails otherwise",
        verdict=_judge(governed and floor <= resolution, governed),
        evidence=f"quantization only: {floor * 1000:.2f} mm; with E_d = 1.001, E_b = 0.995: "
        f"{before * 100:.1f} cm; after one calibration {after * 100:.1f} cm",
        number={"floor_m": floor, "before_m": before, "after_m": after},
    )


def _mission(r: dict[str, Any]) -> Claim:
    m = r["mission"]
    half_cell = m["no error"]["grid"]["cell_size_m"] / 2
    raw = m["E_d = 1.001, E_b = 0.995"]["reporting_error_m"]["max"]
    calibrated = m[CALIBRATED]["reporting_error_m"]["max"]
    return Claim(
        claim="The surveying algorithm coupled with the coordinate mapping gives higher "
        "accuracy and object detection in minimal time.",
        paper="VI",
        rule=f"holds if, with real-size wheel errors, every object is reported within half a "
        f"cell ({half_cell * 100:.0f} cm) of where it is; partly if only once the odometry is "
        "calibrated; fails otherwise",
        verdict=_judge(raw <= half_cell, calibrated <= half_cell),
        evidence=f"without wheel errors objects are reported within "
        f"{m['no error']['reporting_error_m']['max'] * 100:.1f} cm; with E_d = 1.001, "
        f"E_b = 0.995 within {raw * 100:.1f} cm; calibrated {calibrated * 100:.1f} cm (the "
        "coupling needs the calibration the paper omits)",
        number={k: v["reporting_error_m"] for k, v in m.items()},
    )


CLAIMS: tuple[Callable[[dict[str, Any]], Claim], ...] = (
    _majority,
    _area_size,
    _same_steps,
    _pn_unity,
    _strips,
    _minimum_time,
    _eq4,
    _cm_scale,
    _halving,
    _crowley,
    _kinematics,
    _mission,
)
"""The claims, in the order of the page; each is judged from the report's results."""


def evaluate_claims(results: dict[str, Any]) -> list[Claim]:
    """Every claim of :data:`CLAIMS` judged from ``results`` (the report's results.json)."""
    return [judge(results) for judge in CLAIMS]


def claims_section(report: Report) -> None:
    """Fill the claims section (placed first on the page) from the numbers of the others."""
    claims = evaluate_claims(report.results)
    report.results["claims"] = [asdict(c) for c in claims]
    page = report.page
    page.section("claims", "The paper's claims", first=True)
    rows = [
        [
            c.claim,
            c.paper,
            f'<span class="verdict-{c.verdict}">{c.verdict}</span>',
            c.rule,
            c.evidence,
        ]
        for c in claims
    ]
    counts = {v: sum(c.verdict == v for c in claims) for v in ("holds", "partly", "fails")}
    page.text(
        "Each claim of the paper, the rule that judges it, the verdict the rule gives and the "
        "numbers behind it; the sections below show how each number was made. Verdicts are "
        f"computed, never typed in: {counts['holds']} hold, {counts['partly']} partly, "
        f"{counts['fails']} fail."
    )
    page.raw(table(["claim", "paper", "verdict", "rule", "evidence"], rows, raw_columns=(2,)))
