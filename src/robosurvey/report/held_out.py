"""Report section on calibration that holds on every path, and odometry with its uncertainty.

Leave-one-set-out over the shipped OptiOdom sets (:mod:`robosurvey.odometry.validation`):
the held-out table per path type and method, the rule that says which path types a method
makes worse, the target on circles and free paths, and the 95 % ellipses checked on the
simulator and on the held-out real runs, against the truth as if exact and with the truth's
own error (:mod:`robosurvey.odometry.truth_error`) added to the check.
"""

from __future__ import annotations

from typing import Any, Final

import numpy as np

from robosurvey.data import OPTIODOM_SETS, optiodom_runs
from robosurvey.io.optiodom import read_optiodom
from robosurvey.io.text import counted
from robosurvey.odometry.simulator import Segment, arc, spin, straight, wait
from robosurvey.odometry.uncertainty import (
    EllipseCoverage,
    run_with_covariance,
    simulated_coverage,
)
from robosurvey.odometry.validation import (
    COVERAGE_LABELS,
    RIG_RATE_RULE,
    CalibrationScatter,
    Validation,
    calibration_scatter,
    clock_corrected_ape,
    clock_rate_spread,
    coverage_summary,
    held_out_coverage,
    rate_is_the_rigs,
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


def _program() -> list[Segment]:
    return [
        straight(_SIMULATED, 1.0),
        wait(_SIMULATED.needed("interval", "simulating")),
        arc(_SIMULATED, 0.5, 2.5),
        wait(_SIMULATED.needed("interval", "simulating")),
        spin(_SIMULATED, -1.5),
        straight(_SIMULATED, 0.8),
    ]


def _simulated(
    trials: int, seed: int | None, scatter: CalibrationScatter | None
) -> dict[str, EllipseCoverage]:
    """The simulator's cases by label: the wheel noise alone (the ellipses right, and a third
    of the noise assumed), then, with ``scatter``, wheel and wheelbase errors drawn from its
    covariance, the ellipses with and without the systematic term (the same draws)."""
    program = _program()
    cases = {
        "wheel noise": simulated_coverage(program, _SIMULATED, trials=trials, rng=seed),
        "a third of the noise": simulated_coverage(
            program,
            _SIMULATED,
            trials=trials,
            assumed_noise=_SIMULATED.wheel_noise / 3,
            rng=seed,
        ),
    }
    if scatter is not None:
        for label, assumed in (
            ("parameter errors, ellipses with the systematic term", None),
            ("parameter errors, ellipses of the wheel noise alone", np.zeros((3, 3))),
        ):
            cases[label] = simulated_coverage(
                program,
                _SIMULATED,
                trials=trials,
                parameter_covariance=scatter.covariance,
                assumed_parameter_covariance=assumed,
                rng=seed,
            )
    return cases


def _worse(validation: Validation, method: str) -> str:
    """The path types ``method`` makes worse, each with its APE increase over nominal's."""
    if method == "nominal":
        return "-"
    cells = [f"{p} (+{v * 100:.2g} %)" for p, v in validation.worse_by(method).items()]
    return ", ".join(cells) or "none"


def _table_rows(validation: Validation, measure: str) -> list[list[object]]:
    rows: list[list[object]] = []
    for method in validation.methods:
        row: list[object] = [method]
        row += [validation.median(method, p, measure) * 100 for p in validation.path_types]
        rows.append([*row, _worse(validation, method)] if measure == "ape" else row)
    return rows


def _clock_tables(
    report: Report,
    validation: Validation,
    clock: dict[str, dict[str, dict[str, float]]],
    rates: dict[str, dict[str, Any]],
    chosen: str,
) -> None:
    """The held-out APE against the truth re-timed four ways, per method; the clock rate's
    spread per data set and the rule's verdict on whether it is the rig's."""
    page = report.page
    types = validation.path_types
    page.raw(
        table(
            ["method", *types],
            [
                [m]
                + [
                    " / ".join(
                        f"{clock[m][p][k] * 100:.2f}"
                        for k in ("recorded", "encoder_clock", "encoder_clock_rate")
                    )
                    + f" / {clock[m][p]['training_clock'] * 100:.2f}"
                    if p in clock[m]
                    else "-"
                    for p in types
                ]
                for m in validation.methods
            ],
            caption="median held-out APE (cm) against the truth as recorded / moved onto the "
            "encoders' clock by each held-out run's own offset / by its own offset and rate / "
            "by the training runs' mean offset and rate (a time base learned without the set)",
        )
    )
    spread = ("mean", "sd", "se")
    page.raw(
        table(
            ["data set", "runs with a rate", "mean (ms/s)", "sd between runs", "own se"],
            [
                [name, f"{len(r['rates'])} of {r['runs']}", *(r[k] * 1e3 for k in spread)]
                for name, r in rates.items()
            ],
            caption=f"the truth's clock rate against the encoders' per held-out run ({chosen}, "
            "trained without the set; clock_drift, the rate used when it fixes the lag at the "
            "run's ends to 10 ms)",
        )
    )
    rig = rate_is_the_rigs(rates)
    page.text(
        f"Is the clock rate the recording rig's? Rule: {RIG_RATE_RULE}. Verdict: "
        + (
            "<b>yes</b>: a rate learned on the training sets may be carried to a new set."
            if rig
            else "<b>no</b>: each run has its own rate, so a time base learned on training sets "
            "cannot be carried to a new one, and it is not part of the calibration."
        )
    )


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
        "wheelbase b (1 + scrub u) that grows with the share of turning u; "
        "<em>fit-scrub-clock</em> the same with each training run's truth clock offset and "
        "rate fitted beside the wheel constants as nuisance parameters (the motion capture's "
        "clock runs at its own rate); <em>fit-scrub-ape</em> fitted to the positions after "
        "the rigid alignment the APE applies, not from the true start; "
        "<em>fit-scrub-ape-clock</em> both."
    )
    header = ["method", *(f"{p} ({counted(counts[p], 'run')})" for p in types)]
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
    unruled = validation.best(present, admissible=False)
    page.text(
        "Rules, computed from the table: a method makes a path type worse when its median "
        "held-out APE there exceeds the nominal spec's; the best method is the one with the "
        f"lowest median held-out APE over the {' and '.join(present)} runs together, among "
        f"those that make no path type worse: <b>{best}</b>"
        + (f" (which makes {', '.join(worse)} worse: no method qualifies)." if worse else ".")
        + f" Target (median held-out APE at most {TARGET_APE * 100:g} cm with the best method): "
        + "; ".join(
            f"{p} {target[p] * 100:.2f} cm, {'met' if met[p] else 'missed'}" for p in present
        )
        + "."
        + (
            ""
            if unruled == best
            else f" Without the rule the lowest is {unruled} ("
            + ", ".join(f"{p} {validation.median(unruled, p) * 100:.2f} cm" for p in present)
            + f"), which makes {_worse(validation, unruled)} worse."
        )
    )
    report.figure(
        "held_out_validation",
        validation_figure(validation),
        "Leave-one-set-out: median held-out APE (left) and final-position error (right) per "
        "path type and method (log scale); dots are the held-out runs.",
    )
    # ellipses: the simulator, then the held-out real runs
    chosen = validation.best(types)  # over every path type, as calibrate validate --coverage
    scatter = calibration_scatter(
        runs,
        spec,
        method=chosen,
        left_out={held: by_method.get(chosen) for held, by_method in validation.specs.items()},
    )
    trials = 300 if opts.quick else 1000
    simulated = _simulated(trials, opts.seed, scatter)
    rows = held_out_coverage(runs, spec, method=chosen, validation=validation)
    coverage = coverage_summary(rows)
    clock_by_method = {m: clock_corrected_ape(validation, runs, m) for m in validation.methods}
    clock = clock_by_method[chosen]
    rates = clock_rate_spread(validation, runs, chosen)
    _clock_tables(report, validation, clock_by_method, rates, chosen)
    page.heading("The 95 % position ellipses: wheel noise and the calibration's own error")
    first, small = simulated["wheel noise"], simulated["a third of the noise"]
    page.text(
        "Each wheel's travel in an interval is off by a zero-mean error of variance k times "
        "that travel (Chong and Kleeman); the pose covariance is propagated beside the "
        "odometry. What a calibration leaves is not random: its parameters (each wheel's "
        "travel per pulse, the wheelbase) are off by the same relative errors in every "
        "interval, which move the pose by J eps, J a sum over the run of the same terms; with "
        "their covariance C the pose covariance gains J C J<sup>T</sup>. C comes from the "
        "scatter of the leave-one-set-out calibrations (the weighted jackknife: how far a data "
        "set's own parameters lie from the calibration without it). Rule for every verdict "
        f"below: {first.rule}."
    )
    sim_rows = [[label, c.fraction, c.standard_error, c.verdict] for label, c in simulated.items()]
    page.raw(
        table(
            ["simulated case", "fraction of ends inside", "binomial standard error", "verdict"],
            sim_rows,
            caption=f"The simulator (a straight, an arc, a turn on the spot and a straight; k = "
            f"{_SIMULATED.wheel_noise:g} m; {trials} runs per case): "
            + (
                "wheel-scale and wheelbase errors drawn from the C estimated over the shipped "
                f"sets ({chosen}; relative sd "
                + ", ".join(f"{v * 100:.2f} %" for v in np.sqrt(np.diag(scatter.covariance)))
                + " for the left wheel, right wheel, wheelbase)"
                if scatter is not None
                else "no parameter covariance could be estimated"
            ),
        )
    )
    header = ["held-out runs", "runs"]
    for label in COVERAGE_LABELS.values():
        header += [f"ends inside ({label})", "fraction", "positions sampled inside", "verdict"]
    body = []
    for label, c in [*coverage["by_path_type"].items(), ("all", coverage["all"])]:
        row: list[object] = [label, c["runs"]]
        for model in COVERAGE_LABELS:
            m = c[model]
            row += [m["ends_inside"], m["end_fraction"], m["sampled_fraction"], m["verdict"]]
        body.append(row)
    page.raw(
        table(
            header,
            body,
            caption=f"95 % ellipses on the held-out real runs, before and after the systematic "
            f"term, then with the truth's own error in the check ({chosen}-calibrated, the best "
            "method over every path type; k from the training sets' repeated runs, C from the "
            "scatter of their own leave-one-set-out calibrations, the truth's error from their "
            "truth)",
        )
    )
    noise = sorted(coverage["wheel_noise_m"].values())
    before, after = coverage["all"]["wheel_noise"], coverage["all"]["with_calibration_error"]
    checked = coverage["all"]["with_truth_error"]
    page.text(
        f"The wheel noise estimated from the training sets' repeated runs is k = "
        f"{noise[0]:.2g}-{noise[-1]:.2g} m. With it alone the ellipses hold "
        f"{before['end_fraction'] * 100:.0f} % of the held-out end positions; with the "
        f"calibration's own error {after['end_fraction'] * 100:.0f} %. "
        f"On the simulator the random model alone holds {first.fraction * 100:.1f} % and a "
        f"third of the noise {small.fraction * 100:.1f} %."
    )
    models = list(coverage["truth_error"].values())
    marker = [float(np.hypot(*m["marker_offset_m"])) * 1e3 for m in models]
    marker_sd = [max(m["marker_sd_m"]) * 1e3 for m in models]
    page.text(
        "The truth has errors of its own, and the difference truth - odometry has the "
        "covariance of both: the check adds the truth's (not the odometry's ellipses, which "
        "stay the robot's). Estimated from the training sets alone: the motion capture "
        "follows a marker off the rotation centre, which the truth, referred to each run's "
        "start, carries as (R(theta) - R(theta_0)) o (measured on every turn on the spot; "
        f"{min(marker):.1f}-{max(marker):.1f} mm, scatter between sets up to "
        f"{max(marker_sd):.1f} mm); on every straight the robot drives "
        f"{np.mean([m['yaw_offset_rad'] for m in models]) * 1e3:.1f} mrad (sd "
        f"{np.mean([m['yaw_sd_rad'] for m in models]) * 1e3:.1f} mrad between sets) to the left "
        "of the truth's heading, a rigid body turned from the robot's axes, so the truth's "
        "positions are the robot's turned by that angle about the start; "
        "the truth's clock is off the encoders' by a per-run offset "
        "d, which shifts a moving robot's truth by v d (measured by regressing the high-passed "
        "position error on the high-passed velocity: mean "
        f"{np.mean([m['clock_offset_s'] for m in models]) * 1e3:.0f} ms, sd "
        f"{np.mean([m['clock_sd_s'] for m in models]) * 1e3:.0f} ms over the runs); and it "
        "jitters about a standing robot (sd "
        f"{np.mean([m['position_sd_m'] for m in models]) * 1e3:.2f} mm, "
        f"{np.mean([m['heading_sd_rad'] for m in models]) * 1e3:.1f} mrad; the start's heading "
        "turns the whole odometry). With them the ellipses hold "
        f"{checked['ends_inside']} of {coverage['all']['runs']} ends "
        f"({checked['end_fraction'] * 100:.0f} %, {checked['verdict']}) and "
        f"{checked['sampled_fraction'] * 100:.0f} % of the positions sampled along the runs. "
        "Moving each run's truth onto the encoders' clock by its own offset changes the median "
        "held-out APE per path type from "
        + ", ".join(
            f"{c['recorded'] * 100:.2f} to {c['encoder_clock'] * 100:.2f} cm ({p})"
            for p, c in clock.items()
        )
        + "; by its offset and its clock rate (the two clocks drift apart, median rate "
        + ", ".join(f"{c['rate'] * 1e3:.2f} ms/s ({p})" for p, c in clock.items())
        + ") to "
        + ", ".join(f"{c['encoder_clock_rate'] * 100:.2f} cm ({p})" for p, c in clock.items())
        + "."
    )
    example = next((r for r in runs if r.path_type == "free"), runs[0])
    trained = validation.specs[example.data_set][chosen] or spec
    k = coverage["wheel_noise_m"].get(example.data_set, trained.wheel_noise)
    held_row = next((r for r in rows if r.data_set == example.data_set), None)
    if held_row is not None:  # held_out_coverage estimated the scatter without the example's set
        held_covariance = held_row.parameter_covariance
    else:
        training = [r for r in runs if r.data_set != example.data_set]
        held_scatter = calibration_scatter(training, spec, method=chosen, pooled=trained)
        held_covariance = None if held_scatter is None else held_scatter.covariance.tolist()
    poses, covs = run_with_covariance(example, trained, k, parameter_covariance=held_covariance)
    report.figure(
        "held_out_ellipses",
        trajectory_figure(
            poses,
            covs,
            truth=example.truth,
            title=f"held-out {example.path_type} run {example.name} ({chosen}, k = {k:.2g} m, "
            "with the calibration's error)",
        ),
        f"A held-out {example.path_type} run: the {chosen}-calibrated odometry from the true "
        "start, its 95 % position ellipses (wheel noise and the calibration's own error) and "
        "the truth at the same instants.",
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
                "cases": {
                    label: {"fraction": c.fraction, "consistent": c.consistent}
                    for label, c in simulated.items()
                },
            },
            "calibration_scatter": None if scatter is None else scatter.to_dict(),
            "real_coverage": {"method": chosen, **coverage},
            "ape_on_encoder_clock": clock,
            "best_without_rule": unruled,
            "ape_on_encoder_clock_by_method": clock_by_method,
            "clock_rates": {"method": chosen, "sets": rates, "rig": rate_is_the_rigs(rates)},
        }
    )
