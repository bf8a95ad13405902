import dataclasses
import json
import math

import numpy as np
import pytest

from robosurvey.data import optiodom_runs
from robosurvey.io.optiodom import read_optiodom
from robosurvey.odometry.evaluation import (
    TrajectoryErrors,
    ape,
    final_position_error,
    rpe,
    trajectory_errors,
    umeyama,
)
from robosurvey.odometry.runs import TruthRun
from robosurvey.odometry.simulator import RobotErrors, arc, simulate, spin, straight, wait
from robosurvey.odometry.streaming import Odometry
from robosurvey.odometry.trajectory_fit import fit_trajectories
from robosurvey.odometry.validation import (
    FIT_METHODS,
    Validation,
    ValidationRow,
    clock_corrected_ape,
    clock_rate_spread,
    validate,
)
from robosurvey.robot import robot_from_toml

SPEC = robot_from_toml(
    'width = "20cm"\nwheel_diameter = "84mm"\npulses_per_revolution = 2796.8\n'
    'speed = "40rpm"\ninterval = "50ms"\nencoder = "quadrature"\n'
)
SETS = ("square-231220200045", "circular-250620202104", "free-030120210001")


def _se3(poses):
    from evo.core.trajectory import PoseTrajectory3D

    xyz = np.column_stack([poses[:, :2], np.zeros(len(poses))])
    quat = np.column_stack(
        [
            np.cos(poses[:, 2] / 2),
            np.zeros(len(poses)),
            np.zeros(len(poses)),
            np.sin(poses[:, 2] / 2),
        ]
    )  # evo: w x y z
    return PoseTrajectory3D(xyz, quat, np.arange(len(poses), dtype=float))


def test_ape_and_rpe_agree_with_evo_on_real_runs():
    from evo.core import metrics

    spec, _, runs = read_optiodom(optiodom_runs("free-030120210001"))
    for run in runs:
        est, ref = run.odometry(spec), run.truth.copy()
        ref[:, 2] = np.unwrap(ref[:, 2])
        traj_est, traj_ref = _se3(est), _se3(ref)
        traj_est.align(traj_ref, correct_scale=False)
        metric = metrics.APE(metrics.PoseRelation.translation_part)
        metric.process_data((traj_ref, traj_est))
        assert ape(est, ref) == pytest.approx(
            metric.get_statistic(metrics.StatisticsType.rmse), rel=1e-9
        )
        relative = metrics.RPE(
            metrics.PoseRelation.translation_part, delta=20, delta_unit=metrics.Unit.frames
        )
        relative.process_data((_se3(ref), _se3(est)))
        assert rpe(est, ref, 20) == pytest.approx(
            relative.get_statistic(metrics.StatisticsType.rmse), rel=1e-9
        )
        assert ape(est, ref) > 0.005  # nominal odometry is centimetres off: the check can fail


def test_measures_by_hand():
    ref = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, math.pi / 2]])
    moved = ref.copy()
    moved[:, :2] = ref[:, :2] @ np.array([[0.0, 1], [-1, 0]]) + [3, 4]  # rotated and shifted
    moved[:, 2] += math.pi / 2  # (x, y) -> (-y, x): a quarter turn left
    assert ape(moved, ref) == pytest.approx(0.0, abs=1e-12)
    assert rpe(moved, ref, 1) == pytest.approx(0.0, abs=1e-12)  # frame-free
    assert final_position_error(moved, ref) == pytest.approx(math.hypot(2 - 1, 5 - 1))
    rotation, _ = umeyama(moved[:, :2], ref[:, :2])
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    stretched = ref.copy()
    stretched[:, 0] *= 1.1  # a shape change no rigid motion undoes
    assert ape(stretched, ref) > 0.01


def test_delta_is_never_shortened_to_fit():
    """One rule for the RPE's pair distance, in the API: the CLI's --delta and validate()'s
    delta alike must be shorter than the run; validate() shortened it silently before."""
    ref = np.column_stack([np.arange(5.0), np.zeros(5), np.zeros(5)])
    assert trajectory_errors(ref, ref, delta=4).rpe == 0.0
    with pytest.raises(
        ValueError,
        match=r"delta 5 frames is as long as the trajectory or "
        r"longer \(5 poses\); give at most 4",
    ):
        trajectory_errors(ref, ref, delta=5)
    with pytest.raises(ValueError, match=r"positive whole number of frames, got 2\.0"):
        rpe(ref, ref, 2.0)  # type: ignore[arg-type]
    spec, _, runs = read_optiodom([p for name in SETS[:2] for p in optiodom_runs(name)])
    shortest = min(runs, key=lambda run: len(run.truth))
    n = len(shortest.truth)
    with pytest.raises(
        ValueError,
        match=rf"delta {n} frames is as long as the shortest run "
        rf"\({shortest.name}\) or longer \({n} poses\); give at most {n - 1}",
    ):
        validate(runs, spec, methods=("nominal",), delta=n)


def test_trajectory_fit_recovers_simulated_geometry_with_scrub():
    t = SPEC.interval
    truth = dataclasses.replace(SPEC, scrub=-0.02)
    errors = RobotErrors(ed=1.002, eb=1.01, scale=0.997)
    programs = [
        [straight(SPEC, 2.0), wait(t), spin(SPEC, math.pi / 2), wait(t), straight(SPEC, 1.0)],
        [arc(SPEC, 0.6, 4.0)],
        [arc(SPEC, 1.2, -3.0), wait(t), spin(SPEC, -math.pi)],
    ]
    sims = [simulate(p, SPEC, errors=errors) for p in programs]
    r_left, r_right, b = errors.true_geometry(SPEC)
    # the simulator is rigid; scrub enters through the truth: integrate the true travel with it
    runs = []
    for k, sim in enumerate(sims):
        travel = sim.rotation * np.array([r_left, r_right])
        from robosurvey.odometry.methods import integrate_travel
        from robosurvey.odometry.scrub import scrubbed_travel

        poses = integrate_travel(
            *scrubbed_travel(travel[:, 0], travel[:, 1], truth.scrub), b, method="exact"
        )
        runs.append(TruthRun(name=str(k), ticks=sim.counts, truth=poses, times=sim.times))
    rigid = fit_trajectories(runs, SPEC, model="constant")
    scrub = fit_trajectories(runs, SPEC, model="scrub")
    assert scrub.rms < rigid.rms / 3
    assert scrub.corrected.scrub == pytest.approx(-0.02, abs=2e-3)
    np.testing.assert_allclose(
        scrub.corrected.wheel_diameters, (2 * r_left, 2 * r_right), rtol=1e-3
    )
    assert scrub.corrected.wheel_separation == pytest.approx(b, rel=2e-3)


def test_scrub_odometry_is_the_same_batch_and_streaming():
    spec = dataclasses.replace(SPEC, scrub=0.05)
    rng = np.random.default_rng(3)
    left, right = rng.integers(-40, 60, 3000), rng.integers(-40, 60, 3000)
    from robosurvey.odometry.methods import integrate

    batch = integrate(left, right, spec)
    odo = Odometry(spec)
    for a, b in zip(left.tolist(), right.tolist(), strict=True):
        pose = odo.update(a, b)
    np.testing.assert_allclose(pose, batch[-1], atol=1e-9)
    assert np.abs(batch[-1] - integrate(left, right, SPEC)[-1]).max() > 1e-3


def test_leave_one_set_out_on_real_sets():
    spec, _, runs = read_optiodom([p for name in SETS for p in optiodom_runs(name)])
    result = validate(runs, spec, methods=("nominal", "umbmark", "fit", "fit-scrub"))
    assert set(result.path_types) == {"square", "circular", "free"}
    # UMBmark cannot be trained when the only squares are held out
    assert result.specs["square-231220200045"]["umbmark"] is None
    for method in ("fit", "fit-scrub"):
        for path in ("circular", "free"):
            assert result.median(method, path) < 0.6 * result.median("nominal", path)
    assert result.best(["circular"]) == "fit-scrub"
    assert result.made_worse("fit") == []
    # the rule can come out the other way
    rows = [
        ValidationRow(
            data_set="a",
            run="r",
            path_type="free",
            method=m,
            errors=TrajectoryErrors(ape=e, rpe=e, final=e),
        )
        for m, e in (("nominal", 0.01), ("worse", 0.02))
    ]
    made_up = Validation(rows=tuple(rows), methods=("nominal", "worse"), path_types=("free",))
    assert made_up.made_worse("worse") == ["free"] and made_up.best(["free"]) == "nominal"
    assert made_up.worse_by("worse") == {"free": pytest.approx(1.0)}  # 0.02 against 0.01
    assert made_up.best(["free"], admissible=False) == "nominal"
    better = dataclasses.replace(rows[1], errors=TrajectoryErrors(ape=0.005, rpe=0.0, final=0.0))
    chosen = Validation(rows=(rows[0], better), methods=("nominal", "worse"), path_types=("free",))
    assert chosen.best(["free"]) == "worse" and chosen.worse_by("worse") == {}
    # the lowest on free paths makes Ivanjko's worse: the rule takes the next
    table = {"nominal": (0.01, 0.001), "a": (0.005, 0.0011), "b": (0.008, 0.0009)}
    rows = [
        ValidationRow(
            data_set=p,
            run="r",
            path_type=p,
            method=m,
            errors=TrajectoryErrors(ape=e, rpe=e, final=e),
        )
        for m, pair in table.items()
        for p, e in zip(("free", "ivanjko"), pair, strict=True)
    ]
    ruled = Validation(rows=tuple(rows), methods=tuple(table), path_types=("free", "ivanjko"))
    assert ruled.made_worse("a") == ["ivanjko"] and ruled.made_worse("b") == []
    assert ruled.best(["free"]) == "b" and ruled.best(["free"], admissible=False) == "a"
    assert ruled.best(["free"], among=("a",)) == "a"  # none of them qualifies: the best of them
    doc = json.loads(json.dumps(result.to_dict()))
    assert doc["median_m"]["fit"]["circular"]["runs"] == 6


def test_cli_fit_and_validate(cli, tmp_path, assert_figure):
    status, out, _ = cli(
        "calibrate",
        "fit",
        "--sets",
        *SETS,
        "--json",
        "-",
        "--write-spec",
        str(tmp_path / "r.toml"),
    )
    assert status == 0
    doc = json.loads(out)
    assert doc["estimate"]["model"] in ("constant", "scrub")
    assert doc["model_chosen_by"].startswith("lowest median leave-one-set-out APE")
    # the fit chosen by the stated rule: validate's fit methods, the admissible best
    spec, _, runs = read_optiodom([p for name in SETS for p in optiodom_runs(name)])
    methods = ("nominal", *FIT_METHODS)
    held = validate(runs, spec, methods=methods)
    assert doc["fit_method"] == held.best(held.path_types, among=tuple(FIT_METHODS))
    model, cost, clock = FIT_METHODS[doc["fit_method"]]
    assert (doc["estimate"]["model"], doc["estimate"]["cost"]) == (model, cost)
    assert doc["estimate"]["clock"] == clock
    assert doc["held_out_ape_median_m"] == pytest.approx(
        {m: held.pooled_median(m, held.path_types) for m in methods}, rel=1e-12
    )
    # held-out medians pinned (deterministic; cm): the APE cost with each training run's clock
    pinned = {"square": 0.96752, "circular": 0.27648, "free": 0.87989}
    for p, v in pinned.items():
        assert held.median("fit-scrub-ape-clock", p) * 100 == pytest.approx(v, rel=1e-4)
    assert held.median("fit-scrub", "free") * 100 == pytest.approx(0.95263, rel=1e-4)
    # against the truth re-timed per held-out run: its own offset, its own offset and rate,
    # the training runs' mean offset and rate
    clock = clock_corrected_ape(held, runs, "fit-scrub-ape-clock")["free"]
    assert [clock[k] * 100 for k in ("encoder_clock", "encoder_clock_rate")] == pytest.approx(
        [0.77572, 0.57324], rel=1e-4
    )
    assert clock["training_clock"] * 100 == pytest.approx(0.79333, rel=1e-4)
    # the clock rate is each run's, not the rig's: on the circles its spread between runs is
    # 9 times the rates' own standard errors
    spread = clock_rate_spread(held, runs, "fit-scrub")["circular-250620202104"]
    assert len(spread["rates"]) == 6
    assert spread["mean"] * 1e3 == pytest.approx(-0.3701, abs=1e-3)
    assert spread["sd"] * 1e3 == pytest.approx(0.6462, abs=1e-3)
    assert spread["sd"] > 8 * spread["se"]
    # the calibration's own error, from the 3 leave-one-set-out fits, goes into the spec
    from robosurvey.robot import load_robot

    written = load_robot(tmp_path / "r.toml")
    scatter = doc["calibration_scatter"]
    assert scatter["method"] == doc["fit_method"]  # named, not "given"
    assert scatter["sets"] == sorted(SETS) and all(0 < sd < 0.05 for sd in scatter["relative_sd"])
    np.testing.assert_allclose(written.calibration_covariance, scatter["covariance"], rtol=1e-15)
    status, out, _ = cli(
        "calibrate",
        "validate",
        "--sets",
        *SETS,
        "--methods",
        "fit",
        "--plot",
        str(tmp_path / "v.png"),
    )
    assert status == 0 and "median held-out APE" in out and "nominal" in out
    assert_figure(tmp_path / "v.png")
    status, out, _ = cli(
        "calibrate", "validate", "--sets", *SETS, "--methods", "fit", "--coverage", "--json", "-"
    )
    coverage = json.loads(out)["ellipse_coverage"]
    assert status == 0 and coverage["method"] in ("nominal", "fit")
    assert coverage["all"]["runs"] == sum(c["runs"] for c in coverage["by_path_type"].values())
    assert set(coverage["ape_on_encoder_clock"]) >= set(coverage["by_path_type"])
    assert all(c["encoder_clock"] > 0 for c in coverage["ape_on_encoder_clock"].values())
    assert all(c["encoder_clock_rate"] > 0 for c in coverage["ape_on_encoder_clock"].values())
    # the same numbers as the API's, which calibrates each held-out set itself
    from robosurvey.odometry.validation import coverage_summary, held_out_coverage

    spec, _, runs = read_optiodom([p for name in SETS for p in optiodom_runs(name)])
    api = coverage_summary(held_out_coverage(runs, spec, method=coverage["method"]))
    assert coverage["rule"] == api["rule"] and "3 binomial standard errors of 95 %" in api["rule"]
    runs_checked = coverage["all"]["runs"]
    for model in ("wheel_noise", "with_calibration_error", "with_truth_error"):
        c = coverage["all"][model]
        assert c["noise_factor"] == pytest.approx(api["all"][model]["noise_factor"], rel=1e-9)
        assert c["ends_inside"] == api["all"][model]["ends_inside"]
        # the verdict by the stated rule from the printed evidence
        se = math.sqrt(0.95 * 0.05 / runs_checked)
        hold = abs(c["ends_inside"] / runs_checked - 0.95) <= 3 * se
        assert c["verdict"] == ("ellipses hold" if hold else "ellipses do not hold")
    status, _, err = cli("calibrate", "fit", "--sets", SETS[2], "--clock", "drift")
    assert status == 2 and "--model auto chooses them" in err
    status, out, _ = cli(
        "calibrate",
        "fit",
        "--sets",
        SETS[2],
        "--model",
        "scrub",
        "--cost",
        "aligned",
        "--clock",
        "drift",
        "--json",
        "-",
    )
    given = json.loads(out)
    assert status == 0 and given["fit_method"] == "fit-scrub-ape-clock"
    # the free runs' clock rates, fitted with the wheels: both negative, as clock_drift finds
    assert [c["rate"] < -1e-3 for c in given["estimate"]["clocks"]] == [True, True]
    status, _, err = cli("calibrate", "validate", "--sets", SETS[0])
    assert status == 2 and "at least 2 data sets" in err
    status, _, err = cli("calibrate", "validate", "--sets", *SETS, "--methods", "magic")
    assert status == 2 and "unknown method 'magic'" in err


def _set(name):
    return read_optiodom(optiodom_runs(name))[2]


def test_repeated_paths_are_told_by_their_encoders():
    from robosurvey.odometry.runs import repeated_paths

    runs = [r for name in ("square-231220200029", "ivanjko-231220200057") for r in _set(name)]
    groups = repeated_paths(runs)
    # the December squares: 3 clockwise, 3 counter-clockwise; Ivanjko's: 3 straights of 2 m,
    # 3 turns clockwise, 3 counter-clockwise
    assert sorted(len(g) for g in groups) == [3, 3, 3, 3, 3]
    assert all(len({r.direction for r in g}) == 1 for g in groups if len(g) > 1 and g[0].side)
    # a simulated path repeated is one group, whatever its truth's scatter
    assert [len(g) for g in repeated_paths([runs[0]] * 4)] == [4]


def test_held_out_ellipse_coverage_on_real_runs():
    from robosurvey.odometry.validation import coverage_summary, held_out_coverage

    names = ("square-231220200029", "circular-231220200121", "square-231220200045")
    runs = [r for name in names[:2] for r in _set(name)]
    spec, _, _ = read_optiodom([optiodom_runs("square-231220200029")[0]])
    rows = held_out_coverage(runs, spec, method="fit")
    assert len(rows) == 12 and {r.path_type for r in rows} == {"square", "circular"}
    assert all(1e-8 < r.wheel_noise < 1e-5 for r in rows)  # from the other set's repeats
    # one training set: no leave-one-set-out scatter, so no systematic term, whatever the
    # given spec states
    assert all(r.parameter_sd is None for r in rows)
    assert all(r.end_nees["wheel_noise"] == r.end_nees["with_calibration_error"] for r in rows)
    stated = dataclasses.replace(
        spec, calibration_covariance=((1e-4, 0, 0), (0, 1e-4, 0), (0, 0, 1e-4))
    )
    assert held_out_coverage(runs, stated, method="fit") == rows
    for model in ("wheel_noise", "with_calibration_error"):
        assert all(r.inside(model) == (r.end_nees[model] <= 5.991464547107979) for r in rows)
        assert all(0 <= r.sampled_inside[model] <= 1 for r in rows)
    # two training sets: the systematic term adds a covariance, so no NEES grows
    rows = held_out_coverage([*runs, *_set(names[2])], spec, method="fit")
    assert len(rows) == 14 and all(r.parameter_sd is not None for r in rows)
    assert all(0 < sd < 0.05 for r in rows for sd in r.parameter_sd or ())
    assert all(r.end_nees["with_calibration_error"] <= r.end_nees["wheel_noise"] for r in rows)
    assert any(
        r.end_nees["with_calibration_error"] < 0.5 * r.end_nees["wheel_noise"] for r in rows
    )
    # the truth's error, from the training sets: the two square sets' turns on the spot give
    # the marker offset of the held-out circles, every set's runs the clock offset's scatter
    circles = next(r.truth_error for r in rows if r.path_type == "circular")
    assert 0 < np.hypot(*circles.marker_offset) < 5e-3
    assert 0 < circles.marker_covariance[0][0] < 1e-5
    assert 0.005 < circles.clock_sd < 0.1
    assert circles.heading_sd == 0  # the December squares stop for under 10 intervals
    # its mean and covariance enter the check, not the odometry: the ends of turns on the
    # spot move, and the NEES of some end changes
    assert all(set(r.end_nees) == set(r.sampled_inside) for r in rows)
    assert any(
        r.end_nees["with_truth_error"] != r.end_nees["with_calibration_error"] for r in rows
    )
    summary = coverage_summary(rows)["all"]
    assert summary["runs"] == 14
    assert (
        summary["with_calibration_error"]["ends_inside"] >= summary["wheel_noise"]["ends_inside"]
    )


def test_coverage_summary_verdicts_and_noise_factors_by_hand():
    # hand-made held-out rows whose end NEES are multiples of the chi-square 95 % quantile q:
    # each verdict comes out both ways from the counts, and noise_factor is the 95th
    # percentile of the end NEES over q (numpy's linear interpolation, position 0.95 (n - 1))
    from robosurvey.odometry.truth_error import TruthError
    from robosurvey.odometry.uncertainty import EllipseCoverage
    from robosurvey.odometry.validation import CoverageRow, coverage_summary

    q = 5.991464547107979
    rows = [
        CoverageRow(
            data_set="a" if i < 10 else "b",
            run=f"r{i}",
            path_type="circular" if i < 10 else "square",
            wheel_noise=1e-6,
            parameter_covariance=None,
            truth_error=TruthError(),
            end_nees={
                "wheel_noise": 2 * q,  # every end outside
                "with_calibration_error": q * (i + 1) / 20,  # every end inside (the last on it)
                "with_truth_error": 3 * q if i >= 16 else 0.5 * q,  # the squares: 6 of 10
            },
            sampled_inside={
                "wheel_noise": 0.0,
                "with_calibration_error": 1.0,
                "with_truth_error": i / 20,
            },
        )
        for i in range(20)
    ]
    summary = coverage_summary(rows)
    every, circles, squares = (
        summary["all"],
        summary["by_path_type"]["circular"],
        summary["by_path_type"]["square"],
    )
    # 3 binomial standard errors of 95 %: 0.1462 over 20 runs, 0.2068 over 10
    assert every["wheel_noise"]["ends_inside"] == 0
    assert every["wheel_noise"]["verdict"] == "ellipses do not hold"  # |0 - 0.95| > 0.146
    assert every["wheel_noise"]["noise_factor"] == pytest.approx(2.0, rel=1e-12)
    assert every["with_calibration_error"]["ends_inside"] == 20
    assert every["with_calibration_error"]["verdict"] == "ellipses hold"  # 0.05 <= 0.146
    # between the sorted 19th (0.95 q) and 20th (q) at 0.05 of the way
    assert every["with_calibration_error"]["noise_factor"] == pytest.approx(0.9525, rel=1e-12)
    assert every["with_truth_error"]["ends_inside"] == 16
    assert every["with_truth_error"]["verdict"] == "ellipses do not hold"  # 0.15 > 0.146
    assert every["with_truth_error"]["noise_factor"] == pytest.approx(3.0, rel=1e-12)
    assert every["with_truth_error"]["sampled_fraction"] == pytest.approx(0.475)  # mean i / 20
    assert circles["with_truth_error"]["verdict"] == "ellipses hold"  # 10 of 10: 0.05 <= 0.207
    assert circles["with_truth_error"]["noise_factor"] == pytest.approx(0.5, rel=1e-12)
    assert squares["with_truth_error"]["ends_inside"] == 6
    assert squares["with_truth_error"]["verdict"] == "ellipses do not hold"  # 0.35 > 0.207
    assert summary["rule"] == EllipseCoverage(inside=1, trials=1).rule
    # one run fewer outside turns the verdict on all runs: 17 of 20, 0.10 <= 0.146
    rows[16] = dataclasses.replace(
        rows[16], end_nees={**rows[16].end_nees, "with_truth_error": 0.5 * q}
    )
    assert coverage_summary(rows)["all"]["with_truth_error"]["verdict"] == "ellipses hold"


def test_calibration_scatter_is_the_weighted_jackknife():
    # the pooled calibration a runs-weighted mean of the sets' own parameters: the weighted
    # jackknife recovers each set's parameters from the calibrations without it
    from robosurvey.odometry.validation import calibration_parameters, calibration_scatter

    base = _set("square-231220200045")[0]
    sizes = {"a": 1, "b": 2, "c": 3, "d": 4}
    runs = [
        dataclasses.replace(base, data_set=name, name=f"{name}{i}")
        for name, n in sizes.items()
        for i in range(n)
    ]
    spec = read_optiodom([optiodom_runs("square-231220200045")[0]])[0]
    rng = np.random.default_rng(0)
    own = {name: 1 + 0.01 * rng.standard_normal(3) for name in sizes}  # relative to spec
    w = {name: n / 10 for name, n in sizes.items()}

    def spec_at(relative):  # the parameters of calibration_parameters times relative
        return dataclasses.replace(
            spec,
            left_scale=spec.left_scale * relative[0],
            right_scale=spec.right_scale * relative[1],
            wheel_separation=spec.wheel_separation * relative[2],
        )

    theta = sum(w[n] * own[n] for n in sizes)
    without = {n: spec_at((theta - w[n] * own[n]) / (1 - w[n])) for n in sizes}
    scatter = calibration_scatter(
        runs, spec, method="fit", pooled=spec_at(theta), left_out=without
    )
    assert scatter is not None and scatter.sets == tuple(sizes)
    base_params = calibration_parameters(spec)
    pooled = theta * base_params
    expected = [(own[n] * base_params - pooled) / pooled for n in sizes]
    for j, e in enumerate(expected):
        np.testing.assert_allclose(scatter.deviations[j], e, rtol=1e-6, atol=1e-12)
    # the sets' own relative parameters about the pooled, weighted by the sets' shares of the
    # runs (the weighted variance, unbiased: over 1 - sum w^2)
    weights = np.array(list(w.values()))
    between = sum(wj * np.outer(e, e) for wj, e in zip(weights, expected, strict=True))
    between = between / (1 - np.sum(weights**2))
    np.testing.assert_allclose(scatter.between, between, rtol=1e-12)
    np.testing.assert_allclose(scatter.covariance, between * (1 + np.sum(weights**2)), rtol=1e-12)
    assert scatter.to_dict()["relative_sd"] == pytest.approx(np.sqrt(np.diag(scatter.covariance)))
    assert calibration_scatter(runs[:1], spec, method="fit") is None  # one set
    # squares of one direction only: UMBmark cannot calibrate, so no scatter
    assert calibration_scatter(runs, spec, method="umbmark") is None


def test_the_docs_coverage_table_names_the_checks_and_path_types_as_printed():
    # docs/calibration.md's table of the real held-out coverage: its columns are the checks
    # under the labels the CLI and the report print, its rows the path types as printed
    from pathlib import Path

    from robosurvey.io.optiodom import PATH_TYPES
    from robosurvey.odometry.validation import COVERAGE_LABELS

    text = (Path(__file__).resolve().parents[1] / "docs/calibration.md").read_text()
    lines = [line for line in text.splitlines() if line.startswith("| held-out runs |")]
    assert len(lines) == 1
    after = text.split(lines[0], 1)[1].splitlines()[2:]  # below the header and its rule
    rows = after[: next((i for i, r in enumerate(after) if not r.startswith("|")), len(after))]
    header = [cell.strip() for cell in lines[0].strip("|").split("|")]
    assert header[1:] == list(COVERAGE_LABELS.values())
    names = [r.strip("|").split("|")[0].strip().split(" (")[0] for r in rows]
    assert sorted(names) == sorted([*PATH_TYPES, "all"])


def _clocked_runs(spec, errors, scrub, clocks):
    """Simulated runs of three paths, each starting and ending at rest, whose truth is the
    exact pose of a robot with wheel scrub recorded on a clock off the encoders' by the run's
    (offset, rate): the recorded truth at t is the true pose at t + d + r (t - t_mid)."""
    from robosurvey.odometry.methods import integrate_travel
    from robosurvey.odometry.scrub import scrubbed_travel

    t = spec.interval
    rest, pause = wait(0.5), wait(t)
    programs = [
        [rest, straight(spec, 1.5), pause, spin(spec, math.pi / 2), pause, straight(spec, 1.0)],
        [rest, arc(spec, 0.6, 4.0), pause, straight(spec, 1.0), pause, arc(spec, 0.3, -3.0)],
        [rest, straight(spec, 1.2), pause, arc(spec, 1.2, -3.0), pause, spin(spec, -math.pi)],
    ]
    programs[0] += [pause, spin(spec, -math.pi), pause, straight(spec, 0.8)]
    programs[2] += [pause, straight(spec, 1.2)]
    for program in programs:
        program.append(rest)
    r_left, r_right, b = errors.true_geometry(spec)
    runs = []
    for k, (program, (d, r)) in enumerate(zip(programs, clocks, strict=True)):
        sim = simulate(program, spec, errors=errors)
        travel = sim.rotation * np.array([r_left, r_right])
        poses = integrate_travel(
            *scrubbed_travel(travel[:, 0], travel[:, 1], scrub), b, method="exact"
        )
        q = sim.times + d + r * (sim.times - sim.times.mean())
        recorded = np.column_stack([np.interp(q, sim.times, poses[:, j]) for j in range(3)])
        runs.append(TruthRun(name=str(k), ticks=sim.counts, truth=recorded, times=sim.times))
    return runs, np.array([2 * r_left, 2 * r_right, b])


def test_trajectory_fit_recovers_the_wheels_and_each_runs_clock():
    # 20-50 ms offsets and rates of 1-2 ms/s, as measured on the OptiOdom runs
    clocks = [(0.03, -0.002), (-0.02, 0.0015), (0.05, -0.001)]
    errors = RobotErrors(ed=1.002, eb=1.01, scale=0.997)
    runs, true = _clocked_runs(SPEC, errors, -0.02, clocks)

    def geometry(fit):
        return np.array([*fit.corrected.wheel_diameters, fit.corrected.wheel_separation])

    for cost, rel, offset_tol, rate_tol in (
        ("start", 1e-4, 1e-3, 1e-4),
        ("aligned", 5e-4, 3e-3, 3e-4),
    ):
        blind = fit_trajectories(runs, SPEC, model="scrub", cost=cost)
        aware = fit_trajectories(runs, SPEC, model="scrub", cost=cost, clock="drift")
        # the clock, left out, biases the wheel constants by 1-2e-3; fitted, it is recovered
        assert np.max(np.abs(geometry(blind) / true - 1)) > 1e-3
        np.testing.assert_allclose(geometry(aware), true, rtol=rel)
        assert aware.corrected.scrub == pytest.approx(-0.02, abs=5e-4)
        assert aware.rms < blind.rms / 5
        found = np.array(aware.clocks)
        np.testing.assert_allclose(found[:, 0], [c[0] for c in clocks], atol=offset_tol)
        np.testing.assert_allclose(found[:, 1], [c[1] for c in clocks], atol=rate_tol)
        assert blind.clocks == ((0.0, 0.0),) * 3
    # an offset alone takes up part of it
    offset = fit_trajectories(runs, SPEC, model="scrub", clock="offset")
    assert np.array(offset.clocks)[:, 1].tolist() == [0.0] * 3
    assert aware.rms < offset.rms < blind.rms
    with pytest.raises(ValueError, match="unknown clock model 'rate'"):
        fit_trajectories(runs, SPEC, clock="rate")
    with pytest.raises(ValueError, match="unknown fit cost 'end'"):
        fit_trajectories(runs, SPEC, cost="end")


def test_aligned_cost_ignores_a_truth_turned_about_its_start():
    # the truth's frame turned by a yaw offset of 6 mrad about the start and shifted by 2 mm
    # (a rigid body set up by hand): fitted from the start, the wheel constants bend the
    # path to follow it; aligned, the rigid motion costs nothing
    errors = RobotErrors(ed=1.002, eb=1.01, scale=0.997)
    runs, true = _clocked_runs(SPEC, errors, 0.0, [(0.0, 0.0)] * 3)
    a = 0.006
    turn = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    turned = []
    for run in runs:
        truth = run.truth.copy()
        truth[:, :2] = (truth[:, :2] - truth[0, :2]) @ turn.T + truth[0, :2] + [0.002, -0.001]
        turned.append(dataclasses.replace(run, truth=truth))
    start = fit_trajectories(turned, SPEC, model="constant")
    aligned = fit_trajectories(turned, SPEC, model="constant", cost="aligned")
    found = np.array([*aligned.corrected.wheel_diameters, aligned.corrected.wheel_separation])
    np.testing.assert_allclose(found, true, rtol=2e-4)
    biased = np.array([*start.corrected.wheel_diameters, start.corrected.wheel_separation])
    assert np.max(np.abs(biased / true - 1)) > 1e-3
    assert aligned.rms < 1e-3 < start.rms
    # the aligned cost is the APE: on these runs (the nominal spec's errors of up to 1 % turn
    # them by a few degrees) the RMS of its residual is evo's aligned error to 1e-4 (the
    # first-order rotation's error, of second order, removed by a second pass)
    from robosurvey.odometry.trajectory_fit import run_residual

    for run in turned:
        odometry = run.odometry(SPEC)
        every = np.arange(len(run.truth))
        residual = run_residual(run, odometry, every, "aligned", "none")
        rms = math.sqrt(np.mean(np.sum(residual**2, axis=1)))
        assert rms == pytest.approx(ape(odometry, run.truth), rel=1e-4)
        assert ape(odometry, run.truth) > 2e-3  # nominal spec: millimetres off


def test_rate_is_the_rigs_by_its_rule():
    from robosurvey.odometry.validation import rate_is_the_rigs

    def spread(rates, se):
        return {
            "path_type": "square",
            "runs": len(rates),
            "rates": rates,
            "mean": float(np.mean(rates)),
            "sd": float(np.std(rates, ddof=1)) if len(rates) > 1 else math.nan,
            "se": se,
        }

    rig = {
        "a": spread([-1.0e-3, -1.05e-3, -0.95e-3], 5e-5),
        "b": spread([-1.02e-3, -0.98e-3], 5e-5),
    }
    assert rate_is_the_rigs(rig)
    # one set scatters 10 times its rates' own error (the shipped circles: sd 0.65, se 0.07)
    runs = {**rig, "c": spread([-1.5e-3, -0.5e-3, -1.0e-3], 5e-5)}
    assert not rate_is_the_rigs(runs)
    # each set consistent, but their means apart by 20 standard errors
    apart = {**rig, "d": spread([-2.0e-3, -2.05e-3], 5e-5)}
    assert not rate_is_the_rigs(apart)
    # a set of one rate says nothing; no set of two: no evidence for the rig
    assert rate_is_the_rigs({**rig, "e": spread([-3e-3], 5e-5)})
    assert not rate_is_the_rigs({"e": spread([-3e-3], 5e-5)})
