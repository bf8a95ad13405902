"""Report section on calibration that holds on every path, and odometry with its uncertainty.

Leave-one-set-out over the shipped OptiOdom sets (:mod:`robosurvey.odometry.validation`):
the held-out table per path type and method, the rule that says which path types a method
makes worse, the target on circles and free paths, and the 95 % ellipses checked on the
simulator and on the held-out real runs.
"""

from __future__ import annotations

from typing import Any, Final

from robosurvey.data import OPTIODOM_SETS, optiodom_runs
from robosurvey.io.optiodom import read_optiodom
from robosurvey.odometry.simulator import arc, spin, straight, wait
from robosurvey.odometry.uncertainty import run_with_covariance, simulated_coverage
from robosurvey.odometry.validation import (
    Validation,
    coverage_summary,
    held_out_coverage,
    validate,
)
from robosurvey.plot.odometry import trajectory_figure
from robosurvey.plot.validation import validation_figure
from robosurvey.report.build import Report
from robosurvey.report.html import table
from robosurvey.robot import robot_from_toml

__all__ = ["QUICK_SETS", "TARGET_APE", "held_out_section"]

QUICK_SETS: Final = ("square-231220200045", "circular-250620202104", "free-030120210001")
"""The sets of the quick report (tests): one of each of the three main path types."""
TARGET_APE: Final = 0.005
"""Issue 11's target: median held-out APE on circles and free paths at most 0.5 cm [m]."""
TARGET_TYPES: Final = ("circular", "free")

_SIMULATED = robot_from_toml(
    'name = "simulated"\nwidth = "20cm"\nwheel_diameter = "84mm"\n'
    'pulses_per_revolution = 139840\nspeed = "40rpm"\ninterval = "50ms"\n'
    'encoder = "quadrature"\nwheel_noise = "1e-5m"\n'
)
"""The OptiOdom robot's geometry with a 50x finer encoder (quantisation negligible beside the
wheel noise) and Chong-Kleeman wheel noise k = 1e-5 m."""


def _worse(validation: Validation, method: str) -> str:
    """The path types ``method`` makes worse, each with its APE increase over nominal's."""
    if method == "nominal":
        return "-"
    cells = []
    for p in validation.made_worse(method):
        before, after = validation.median("nominal", p), validation.median(method, p)
        cells.append(f"{p} (+{(after / before - 1) * 100:.2g} %)")
    return ", ".join(cells) or "none"


def _table_rows(validation: Validation, measure: str) -> list[list[object]]:
    rows: list[list[object]] = []
    for method in validation.methods:
        row: list[object] = [method]
        row += [validation.median(method, p, measure) * 100 for p in validation.path_types]
        rows.append([*row, _worse(validation, method)] if measure == "ape" else row)
    return rows


def held_out_section(report: Report) -> None:
    """Held-out APE and final error per path type and method; ellipse coverage."""
    page = report.page
    opts = report.options
    page.section("held-out", "Calibration on every path, and odometry with its uncertainty")
    names = QUICK_SETS if opts.quick else OPTIODOM_SETS
    spec, _, runs = read_optiodom([p for name in names for p in optiodom_runs(name)])
    validation = validate(runs, spec)
    types = validation.path_types
    counts = {p: sum(1 for r in runs if r.path_type == p) for p in types}
    page.text(
        f"Each of the {len(names)} OptiOdom data sets ({len(runs)} runs with motion-capture "
        "truth) is held out in turn; every method calibrates the robot on the other sets and "
        "is judged on the held-out runs: APE (positions aligned by Umeyama's method, RMS, as "
        "evo computes it) and the final-position error from the true start. "
        "<em>nominal</em> is the robot's stated geometry; <em>umbmark</em> Borenstein and "
        "Feng on the training squares; <em>lsq</em> least squares on the runs cut at their "
        "motion breaks; <em>fit</em> and <em>fit-scrub</em> the wheel diameters and wheelbase "
        "fitted to whole trajectories (OptiOdom's idea), the second with an effective "
        "wheelbase b (1 + scrub u) that grows with the share of turning u."
    )
    header = ["method", *(f"{p} ({counts[p]} runs)" for p in types)]
    rule = "path types made worse (median above nominal's)"
    page.raw(
        table(
            [*header, rule],
            _table_rows(validation, "ape"),
            caption="median held-out APE (cm), before (nominal) and after each calibration",
        )
    )
    page.raw(
        table(
            header,
            _table_rows(validation, "final"),
            caption="median held-out final-position error (cm)",
        )
    )
    present = [p for p in TARGET_TYPES if p in types]
    best = validation.best(present)
    target = {p: validation.median(best, p) for p in present}
    met = {p: v <= TARGET_APE for p, v in target.items()}
    worse = validation.made_worse(best)
    page.text(
        "Rules, computed from the table: a method makes a path type worse when its median "
        "held-out APE there exceeds the nominal spec's; the best method is the one with the "
        f"lowest median held-out APE over the {' and '.join(present)} runs together: "
        f"<b>{best}</b>, which makes "
        + (f"{', '.join(worse)} worse." if worse else "no path type worse.")
        + f" Target (median held-out APE at most {TARGET_APE * 100:g} cm with the best method): "
        + "; ".join(
            f"{p} {target[p] * 100:.2f} cm, {'met' if met[p] else 'missed'}" for p in present
        )
        + "."
    )
    report.figure(
        "held_out_validation",
        validation_figure(validation),
        "Leave-one-set-out: median held-out APE (left) and final-position error (right) per "
        "path type and method (log scale); dots are the held-out runs.",
    )
    # ellipses: the simulator, then the held-out real runs
    trials = 300 if opts.quick else 1000
    program = [
        straight(_SIMULATED, 1.0),
        wait(_SIMULATED.interval),
        arc(_SIMULATED, 0.5, 2.5),
        wait(_SIMULATED.interval),
        spin(_SIMULATED, -1.5),
        straight(_SIMULATED, 0.8),
    ]
    simulated = simulated_coverage(program, _SIMULATED, trials=trials, rng=opts.seed)
    small = simulated_coverage(
        program,
        _SIMULATED,
        trials=trials,
        assumed_noise=_SIMULATED.wheel_noise / 3,
        rng=opts.seed,
    )
    chosen = validation.best(types)  # over every path type, as calibrate validate --coverage
    rows = held_out_coverage(runs, spec, method=chosen, validation=validation)
    coverage = coverage_summary(rows)
    page.heading("The 95 % position ellipses (Chong and Kleeman's wheel noise)")
    page.text(
        "Each wheel's travel in an interval is off by a zero-mean error of variance k times "
        "that travel; the pose covariance is propagated beside the odometry. On the simulator "
        f"(a straight, an arc, a turn on the spot and a straight; k = "
        f"{_SIMULATED.wheel_noise:g} m; {trials} runs) the 95 % ellipse of the end holds the "
        f"true end in {simulated.fraction * 100:.1f} % of the runs ("
        + ("consistent" if simulated.consistent else "not consistent")
        + " with 95 % by the rule: within 3 binomial standard errors, "
        f"{simulated.standard_error * 100:.1f} %); the same check with a covariance for a "
        f"third of the noise holds {small.fraction * 100:.1f} % ("
        + ("consistent" if small.consistent else "not consistent")
        + ")."
    )
    page.raw(
        table(
            [
                "held-out runs",
                "runs",
                "ends inside",
                "fraction of ends",
                "fraction of positions sampled every second",
                "wheel noise factor for 95 % of ends",
            ],
            [
                [
                    label,
                    c["runs"],
                    c["ends_inside"],
                    c["end_fraction"],
                    c["sampled_fraction"],
                    c["noise_factor"],
                ]
                for label, c in [*coverage["by_path_type"].items(), ("all", coverage["all"])]
            ],
            caption=f"95 % ellipses on the held-out real runs ({chosen}-calibrated, the best "
            "method over every path type; k from the "
            "training sets' repeated runs)",
        )
    )
    noise = sorted(coverage["wheel_noise_m"].values())
    page.text(
        f"The wheel noise estimated from the training sets' repeated runs is k = "
        f"{noise[0]:.2g}-{noise[-1]:.2g} m. Real ellipses from it hold "
        f"{coverage['all']['end_fraction'] * 100:.0f} % of the held-out end positions: what "
        "is left of a real robot's error after calibration is mostly systematic (slip in fast "
        "turns, the truth's marker offset and clock), which a random wheel-noise model does "
        "not describe; the last column is how many times larger k would have to be for 95 % "
        "of the ends."
    )
    example = next((r for r in runs if r.path_type == "free"), runs[0])
    trained = validation.specs[example.data_set][chosen] or spec
    k = coverage["wheel_noise_m"].get(example.data_set, trained.wheel_noise)
    poses, covs = run_with_covariance(example, trained, k)
    report.figure(
        "held_out_ellipses",
        trajectory_figure(
            poses,
            covs,
            truth=example.truth,
            title=f"held-out {example.path_type} run {example.name} ({chosen}, k = {k:.2g} m)",
        ),
        f"A held-out {example.path_type} run: the {chosen}-calibrated odometry from the true "
        "start, its 95 % position ellipses and the truth at the same instants.",
    )
    results: dict[str, Any] = report.results.setdefault("held_out", {})
    results.update(
        {
            "sets": list(names),
            "median_ape_m": {
                m: {p: validation.median(m, p) for p in types} for m in validation.methods
            },
            "median_final_m": {
                m: {p: validation.median(m, p, "final") for p in types} for m in validation.methods
            },
            "made_worse": {m: validation.made_worse(m) for m in validation.methods},
            "best": best,
            "target_m": TARGET_APE,
            "target": {p: {"median_ape_m": target[p], "met": met[p]} for p in present},
            "simulated_coverage": {
                "trials": trials,
                "fraction": simulated.fraction,
                "consistent": simulated.consistent,
                "third_noise_fraction": small.fraction,
                "third_noise_consistent": small.consistent,
            },
            "real_coverage": {"method": chosen, **coverage},
        }
    )
