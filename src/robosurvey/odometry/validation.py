"""Leave-one-set-out validation of odometry calibrations on runs with ground truth.

Each data set in turn is held out; every calibration method is trained on the runs of the
other sets and judged on the held-out runs by APE, RPE and final-position error
(:mod:`robosurvey.odometry.evaluation`), beside the uncalibrated ("nominal") spec. Held-out
error is what a calibration is for: in-sample fit always favours the method with more
freedom (or, for UMBmark's E_max,syst, the one whose objective it is).

Methods (:data:`VALIDATION_METHODS`):

``nominal``     the spec as given, no calibration;
``umbmark``     Borenstein and Feng on the training squares (those of the most common side);
``lsq``         least squares (Antonelli et al. 2005) on the training runs cut at their
                motion breaks;
``fit``         the whole-trajectory fit, constant wheelbase (OptiOdom's idea);
``fit-scrub``   the whole-trajectory fit with wheel scrub;
``fit-scrub-clock``      the same with each training run's clock offset and rate as
                         nuisance parameters, fitted jointly;
``fit-scrub-ape``        wheel scrub fitted to the aligned positions (the APE's own cost);
``fit-scrub-ape-clock``  both: aligned positions and each run's clock
                         (:data:`FIT_METHODS`; :mod:`~robosurvey.odometry.trajectory_fit`).

The verdicts are computed by stated rules (:class:`Validation`): a calibration makes a path
type worse when its median held-out APE there exceeds the nominal spec's; the best method is
the one with the lowest median held-out APE over the path types asked for, among those that
make no path type worse (or among all, asked so).

:func:`held_out_coverage` checks the odometry's uncertainty the same way: the wheel noise is
estimated from the training sets' repeated runs (:func:`~robosurvey.odometry.uncertainty.
estimate_wheel_noise`, with the spec trained on them), the calibration's own error from the
scatter of the training sets' leave-one-set-out calibrations (:func:`calibration_scatter`),
and each held-out run's 95 % position ellipses are tested against its truth, with the wheel
noise alone and with the systematic term added; then with the truth's own error added to the
check (:mod:`robosurvey.odometry.truth_error`, estimated from the training sets: the marker's
offset from the rotation centre, the yaw offset between its heading and the direction the
robot drives, the truth's clock offset and its jitter), not to the odometry's ellipses.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.choices import FIT_METHODS, VALIDATION_NAMES
from robosurvey.errors import InputError, UnknownNameError
from robosurvey.odometry.calibration import calibrate_lsq
from robosurvey.odometry.evaluation import TrajectoryErrors, ape, check_delta, trajectory_errors
from robosurvey.odometry.runs import TruthRun
from robosurvey.odometry.trajectory_fit import fit_trajectories
from robosurvey.odometry.truth_error import (
    CLOCK_SE_LIMIT,
    TruthError,
    clock_drift,
    clock_offset,
    estimate_truth_error,
    retimed,
)
from robosurvey.odometry.umbmark import calibrate_recorded
from robosurvey.odometry.uncertainty import (
    CHI2_2D_95,
    EllipseCoverage,
    estimate_wheel_noise,
    nees,
    position_blocks,
    run_with_covariance,
)
from robosurvey.robot import RobotSpec

__all__ = [
    "COVERAGE_LABELS",
    "COVERAGE_MODELS",
    "FIT_METHODS",
    "RIG_RATE_FACTOR",
    "RIG_RATE_RULE",
    "VALIDATION_METHODS",
    "CalibrationScatter",
    "CoverageRow",
    "Validation",
    "ValidationRow",
    "calibration_parameters",
    "calibration_scatter",
    "clock_corrected_ape",
    "clock_rate_spread",
    "coverage_summary",
    "held_out_coverage",
    "measured_clock",
    "rate_is_the_rigs",
    "train",
    "validate",
]


def _umbmark(runs: Sequence[TruthRun], spec: RobotSpec) -> RobotSpec | None:
    squares = [r for r in runs if r.side is not None]
    if not squares:
        return None
    side = Counter(float(r.side) for r in squares if r.side is not None).most_common(1)[0][0]
    chosen = [r for r in squares if r.side == side]
    if {r.direction for r in chosen} != {"cw", "ccw"}:
        return None
    return calibrate_recorded(chosen, spec, side=side).corrected


def _lsq(runs: Sequence[TruthRun], spec: RobotSpec) -> RobotSpec | None:
    pieces = [piece for run in runs for piece in run.motion_pieces()]
    return calibrate_lsq(pieces, spec).corrected if len(pieces) >= 2 else None


Array = NDArray[np.float64]

Trainer = Callable[[Sequence[TruthRun], RobotSpec], RobotSpec | None]


def fit_trainer(model: str, cost: str, clock: str) -> Trainer:
    """The trainer of :func:`~robosurvey.odometry.trajectory_fit.fit_trajectories` with this
    model, cost and clock (those of :data:`FIT_METHODS`, or any other combination)."""

    def trainer(runs: Sequence[TruthRun], spec: RobotSpec) -> RobotSpec:
        return fit_trajectories(runs, spec, model=model, cost=cost, clock=clock).corrected

    return trainer


VALIDATION_METHODS: Final[dict[str, Trainer]] = {
    "nominal": lambda runs, spec: spec,
    "umbmark": _umbmark,
    "lsq": _lsq,
    **{name: fit_trainer(*choice) for name, choice in FIT_METHODS.items()},
}
"""Calibration methods by name: each trains a spec on runs (None when it cannot)."""

assert tuple(VALIDATION_METHODS) == VALIDATION_NAMES


def train(name: str, runs: Sequence[TruthRun], spec: RobotSpec) -> RobotSpec | None:
    """The spec method ``name`` calibrates from ``runs`` (None when the runs do not allow it:
    UMBmark without squares of both directions)."""
    if name not in VALIDATION_METHODS:
        raise UnknownNameError(
            f"unknown calibration method {name!r}; choose from {', '.join(VALIDATION_METHODS)}"
        )
    return VALIDATION_METHODS[name](runs, spec)


@dataclass(frozen=True, slots=True, kw_only=True)
class ValidationRow:
    """The held-out errors of one run under one method."""

    data_set: str
    run: str
    path_type: str
    method: str
    errors: TrajectoryErrors


@dataclass(frozen=True, slots=True, kw_only=True)
class Validation:
    """Every held-out run under every method, and the rules' verdicts.

    ``specs`` holds, per held-out set and method, the spec trained without that set.
    """

    rows: tuple[ValidationRow, ...]
    methods: tuple[str, ...]
    path_types: tuple[str, ...]
    specs: dict[str, dict[str, RobotSpec | None]] = field(default_factory=dict)

    def median(self, method: str, path_type: str, measure: str = "ape") -> float:
        """Median over the held-out runs of ``path_type`` of ``measure`` (ape, rpe, final)
        [m]; NaN when the method could not be trained for them."""
        values = [
            getattr(r.errors, measure)
            for r in self.rows
            if r.method == method and r.path_type == path_type
        ]
        return float(np.median(values)) if values else float("nan")

    def best(
        self,
        path_types: Sequence[str],
        *,
        admissible: bool = True,
        among: Sequence[str] | None = None,
    ) -> str:
        """The method (of ``among``, default all) with the lowest median held-out APE over the
        runs of ``path_types``; with ``admissible`` (the default) among the methods that make
        no path type worse (:meth:`made_worse`; the nominal spec always qualifies), since a
        calibration chosen for some paths must not cost the others. When none of ``among``
        qualifies, the best of them all."""

        def score(method: str) -> float:
            values = [
                r.errors.ape for r in self.rows if r.method == method and r.path_type in path_types
            ]
            return float(np.median(values)) if values else float("inf")

        pool = [m for m in self.methods if among is None or m in among]
        candidates = [
            m for m in pool if not admissible or m == "nominal" or not self.made_worse(m)
        ]
        return min(candidates or pool, key=score)

    def made_worse(self, method: str) -> list[str]:
        """Path types whose median held-out APE under ``method`` exceeds the nominal spec's
        (none when the nominal spec was not validated)."""
        return [p for p in self.path_types if self.median(method, p) > self.median("nominal", p)]

    def worse_by(self, method: str) -> dict[str, float]:
        """Each path type :meth:`made_worse` by ``method`` with its median held-out APE's
        relative increase over the nominal spec's (0.001: 0.1 % higher)."""
        return {
            p: self.median(method, p) / self.median("nominal", p) - 1
            for p in self.made_worse(method)
        }

    def pooled_median(self, method: str, path_types: Sequence[str]) -> float:
        """Median held-out APE over the runs of all of ``path_types`` together [m]."""
        values = [
            r.errors.ape for r in self.rows if r.method == method and r.path_type in path_types
        ]
        return float(np.median(values)) if values else float("nan")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping: the per-path-type table, the verdicts and every row."""
        table = {
            method: {
                p: {m: self.median(method, p, m) for m in ("ape", "rpe", "final")}
                | {"runs": sum(1 for r in self.rows if r.method == method and r.path_type == p)}
                for p in self.path_types
            }
            for method in self.methods
        }
        return {
            "methods": list(self.methods),
            "path_types": list(self.path_types),
            "median_m": table,
            "made_worse": {m: self.made_worse(m) for m in self.methods if m != "nominal"},
            "rows": [
                {
                    "data_set": r.data_set,
                    "run": r.run,
                    "path_type": r.path_type,
                    "method": r.method,
                    **r.errors.to_dict(),
                }
                for r in self.rows
            ],
        }


def validate(
    runs: Sequence[TruthRun],
    spec: RobotSpec,
    *,
    methods: Sequence[str] = tuple(VALIDATION_METHODS),
    delta: int = 20,
) -> Validation:
    """Leave-one-set-out validation of ``methods`` on ``runs`` (grouped by their data set).

    Raises
    ------
    InputError
        Fewer than two data sets, an unknown method, or a ``delta`` not shorter than every
        run (:func:`~robosurvey.odometry.evaluation.check_delta`), checked before any training.
    """
    for name in methods:
        if name not in VALIDATION_METHODS:
            raise UnknownNameError(
                f"unknown calibration method {name!r}; choose from {', '.join(VALIDATION_METHODS)}"
            )
    sets = sorted({run.data_set for run in runs})
    if len(sets) < 2:
        raise InputError(
            f"leave-one-set-out validation needs runs of at least 2 data sets, got {len(sets)}"
        )
    if runs:
        shortest = min(runs, key=lambda run: len(run.truth))
        check_delta(delta, len(shortest.truth), f"the shortest run ({shortest.name})")
    rows: list[ValidationRow] = []
    specs: dict[str, dict[str, RobotSpec | None]] = {}
    for held in sets:
        training = [r for r in runs if r.data_set != held]
        test = [r for r in runs if r.data_set == held]
        specs[held] = {}
        for name in methods:
            trained = train(name, training, spec)
            specs[held][name] = trained
            if trained is None:
                continue
            for run in test:
                rows.append(
                    ValidationRow(
                        data_set=held,
                        run=run.name,
                        path_type=run.path_type or "unknown",
                        method=name,
                        errors=trajectory_errors(run.odometry(trained), run.truth, delta=delta),
                    )
                )
    path_types = tuple(dict.fromkeys(r.path_type or "unknown" for r in runs))
    return Validation(rows=tuple(rows), methods=tuple(methods), path_types=path_types, specs=specs)


def calibration_parameters(spec: RobotSpec) -> Array:
    """The parameters whose errors the systematic term models: the left and right wheels'
    travel per pulse and the wheelbase [m]."""
    return np.array([*spec.meters_per_pulse, spec.wheel_separation])


@dataclass(frozen=True, slots=True, kw_only=True)
class CalibrationScatter:
    """How far a new data set's robot lies from a calibration: the covariance of the relative
    errors of (left wheel, right wheel, wheelbase), from the leave-one-set-out calibrations.

    ``sets`` the training sets and ``weights`` their shares of the runs; ``deviations`` (n, 3)
    each set's own parameters relative to the pooled calibration, estimated from the
    calibration without it (:func:`calibration_scatter`); ``between`` the covariance of a
    set's parameters about the robot's mean; ``covariance`` the covariance of a new set's
    parameters about the calibration, ``between (1 + sum w^2)`` (the new set's own deviation
    plus the calibration's error).
    """

    method: str
    sets: tuple[str, ...]
    weights: tuple[float, ...]
    deviations: Array
    between: Array
    covariance: Array

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping; standard deviations and correlations of the relative errors."""
        sd = np.sqrt(np.diag(self.covariance))
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = self.covariance / np.outer(sd, sd)
        return {
            "method": self.method,
            "sets": list(self.sets),
            "parameters": ["left wheel", "right wheel", "wheelbase"],
            "relative_sd": sd.tolist(),
            "correlation": np.nan_to_num(corr).tolist(),
            "covariance": self.covariance.tolist(),
        }


def calibration_scatter(
    runs: Sequence[TruthRun],
    spec: RobotSpec,
    *,
    method: str | Trainer = "fit-scrub",
    pooled: RobotSpec | None = None,
    left_out: dict[str, RobotSpec | None] | None = None,
) -> CalibrationScatter | None:
    """The covariance of a calibration's parameter errors on a new data set, from the scatter
    of the leave-one-set-out calibrations over the sets of ``runs`` (the weighted jackknife).

    ``method`` (a name of :data:`VALIDATION_METHODS`, or a trainer) calibrates on all the sets
    (``pooled``, when already computed) and on all but each set j in turn (``left_out[j]``,
    when already computed). The pooled calibration weights each run alike, so to first order
    it is the runs-weighted mean of the sets' own
    parameters, ``theta = sum w_j theta_j`` (``w_j`` set j's share of the runs), and the
    calibration without set j is ``(theta - w_j theta_j) / (1 - w_j)``; hence set j's
    deviation ``theta_j - theta = (1 - w_j) / w_j (theta - theta_(-j))``: Tukey's jackknife
    pseudo-values, weighted as Hinkley (1977) does for unbalanced data. Taking the sets'
    parameters as independent draws about the robot's mean, ``sum w_j r_j r_j^T / (1 - sum
    w_j^2)`` estimates their covariance without bias, and a new set lies from the calibration
    with that covariance times ``1 + sum w_j^2``. Relative errors: each parameter divided by
    the pooled one.

    This source, rather than the least-squares fit's own covariance ``s^2 (J^T J)^-1``: the
    fit's residuals are correlated along each run (20 Hz samples of one slowly drifting
    error), and the errors that matter on a new data set are the differences between sets
    (the heading gain differs by motion: turns on the spot, circles, free paths), which no
    within-fit covariance sees.

    Returns None with fewer than 2 sets or when a calibration is impossible (None, or an
    :class:`~robosurvey.errors.InputError`: runs that do not determine the parameters).

    References
    ----------
    Tukey, J. W. (1958), "Bias and confidence in not-quite large samples", Ann. Math. Statist.
    29:614. Hinkley, D. V. (1977), "Jackknifing in unbalanced situations", Technometrics
    19(3):285-292.
    """
    sets = sorted({run.data_set for run in runs})
    if len(sets) < 2:
        return None

    def calibrate(chosen: Sequence[TruthRun]) -> RobotSpec | None:
        try:
            return train(method, chosen, spec) if isinstance(method, str) else method(chosen, spec)
        except InputError:  # the runs do not determine the parameters
            return None

    centre = pooled if pooled is not None else calibrate(runs)
    if centre is None:
        return None
    theta = calibration_parameters(centre)
    counts = np.array([sum(1 for r in runs if r.data_set == name) for name in sets], float)
    weights = counts / counts.sum()
    deviations = np.empty((len(sets), 3))
    for j, name in enumerate(sets):
        without = (left_out or {}).get(name)
        if without is None:
            without = calibrate([r for r in runs if r.data_set != name])
        if without is None:
            return None
        w = weights[j]
        deviations[j] = (1 - w) / w * (theta - calibration_parameters(without)) / theta
    spread = (weights[:, None] * deviations).T @ deviations
    square = float(np.sum(weights**2))
    between = spread / (1 - square)
    return CalibrationScatter(
        method=method if isinstance(method, str) else "given",
        sets=tuple(sets),
        weights=tuple(weights.tolist()),
        deviations=deviations,
        between=between,
        covariance=between * (1 + square),
    )


COVERAGE_LABELS: Final = {
    "wheel_noise": "wheel noise alone",
    "with_calibration_error": "+ the calibration's error",
    "with_truth_error": "+ the truth's own error",
}
"""Each check of :data:`COVERAGE_MODELS` as the CLI and the report name it."""
COVERAGE_MODELS: Final = tuple(COVERAGE_LABELS)
"""The checks the held-out coverage compares: the odometry's ellipses from Chong and Kleeman's
random wheel noise alone and with the calibration's own error (the systematic term), each
against the truth as if exact; and the second against the truth with its own error (the
difference's mean and covariance, :class:`~robosurvey.odometry.truth_error.TruthError`)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class CoverageRow:
    """One held-out run's 95 % ellipses against its truth, under each check.

    ``wheel_noise`` the k estimated without the run's set [m]; ``parameter_covariance`` the
    covariance of the relative errors of the left wheel, right wheel and wheelbase from the
    scatter of the calibrations without the run's set (:attr:`CalibrationScatter.covariance`,
    rows as tuples; None when it could not be estimated: the systematic term is then 0), and
    :attr:`parameter_sd` their standard deviations; ``truth_error`` the truth's error model
    estimated without the run's set;
    ``end_nees`` the normalised estimation error squared of the end position and
    ``sampled_inside`` the fraction of the positions sampled every ``every`` intervals that
    lie inside their ellipse, each per check (:data:`COVERAGE_MODELS`).
    """

    data_set: str
    run: str
    path_type: str
    wheel_noise: float
    parameter_covariance: tuple[tuple[float, ...], ...] | None
    truth_error: TruthError
    end_nees: dict[str, float]
    sampled_inside: dict[str, float]

    @property
    def parameter_sd(self) -> tuple[float, float, float] | None:
        """The relative standard deviations of the left wheel, right wheel and wheelbase
        (:attr:`parameter_covariance`'s diagonal's roots), None when it is."""
        if self.parameter_covariance is None:
            return None
        sd = np.sqrt(np.diag(self.parameter_covariance)).tolist()
        return (sd[0], sd[1], sd[2])

    def inside(self, model: str = "with_truth_error") -> bool:
        """Whether the true end position lies inside its 95 % ellipse under ``model``."""
        return self.end_nees[model] <= CHI2_2D_95


def held_out_coverage(
    runs: Sequence[TruthRun],
    spec: RobotSpec,
    *,
    method: str = "fit-scrub",
    every: int = 20,
    validation: Validation | None = None,
) -> tuple[CoverageRow, ...]:
    """Leave-one-set-out coverage of the 95 % position ellipses on real runs.

    For each held-out set, ``method`` calibrates the spec on the other sets (taken from
    ``validation`` when given); from those sets alone the wheel noise is estimated from their
    repeated runs with that spec (:func:`~robosurvey.odometry.uncertainty.estimate_wheel_noise`)
    and the parameters' covariance from the scatter of their own leave-one-set-out
    calibrations (:func:`calibration_scatter`), and the truth's own error
    (:func:`~robosurvey.odometry.truth_error.estimate_truth_error`). The held-out runs are
    integrated with their covariance from the true start, with the wheel noise alone and with
    the systematic term added; the last check subtracts the truth's error's mean from the
    difference ``truth - odometry`` and adds its covariance to the odometry's (the NEES of
    the difference, the two errors independent). Sets for which the calibration or the wheel
    noise is impossible are left out.
    """
    rows: list[CoverageRow] = []
    for held in sorted({run.data_set for run in runs}):
        training = [r for r in runs if r.data_set != held]
        trained = (
            validation.specs.get(held, {}).get(method)
            if validation is not None and method in validation.methods
            else train(method, training, spec)
        )
        if trained is None:
            continue
        try:
            k = estimate_wheel_noise(training, trained)
        except InputError:
            continue
        scatter = calibration_scatter(training, spec, method=method, pooled=trained)
        # explicit zero: a spec's own calibration_covariance is not used
        no_systematic = np.zeros((3, 3))
        covariance = no_systematic if scatter is None else scatter.covariance
        stated = None if scatter is None else tuple(map(tuple, scatter.covariance.tolist()))
        reference = estimate_truth_error(training, trained)
        for run in (r for r in runs if r.data_set == held):
            end: dict[str, float] = {}
            sampled_inside: dict[str, float] = {}
            random = run_with_covariance(run, trained, k, parameter_covariance=no_systematic)
            both = run_with_covariance(run, trained, k, parameter_covariance=covariance)
            checks = ((random, TruthError()), (both, TruthError()), (both, reference))
            for model, ((poses, covs), truth) in zip(COVERAGE_MODELS, checks, strict=True):
                bias, spread = truth.moments(poses, run.times)
                errors = run.truth[:, :2] - poses[:, :2] - bias
                total = position_blocks(covs) + spread
                sampled = np.arange(every, len(poses), every)
                inside = nees(errors[sampled], total[sampled]) <= CHI2_2D_95
                end[model] = float(nees(errors[-1:], total[-1:])[0])
                sampled_inside[model] = float(np.mean(inside)) if sampled.size else float("nan")
            rows.append(
                CoverageRow(
                    data_set=held,
                    run=run.name,
                    path_type=run.path_type or "unknown",
                    wheel_noise=k,
                    parameter_covariance=stated,
                    truth_error=reference,
                    end_nees=end,
                    sampled_inside=sampled_inside,
                )
            )
    return tuple(rows)


def coverage_summary(rows: Sequence[CoverageRow]) -> dict[str, Any]:
    """Per path type and over all, for each model (:data:`COVERAGE_MODELS`): the end positions
    inside their 95 % ellipse, the mean fraction of sampled positions inside, the verdict by
    :class:`~robosurvey.odometry.uncertainty.EllipseCoverage`'s rule (its words under
    ``"rule"``) and ``noise_factor``: how many times
    larger the covariance would have to be for 95 % of the end positions to lie inside (the
    NEES scales as its inverse; the 95th percentile of the end NEES over the chi-square
    quantile)."""

    rules: set[str] = set()

    def summary(selected: Sequence[CoverageRow]) -> dict[str, Any]:
        out: dict[str, Any] = {"runs": len(selected)}
        for model in COVERAGE_MODELS:
            ends = np.array([r.end_nees[model] for r in selected])
            coverage = EllipseCoverage(inside=int(np.sum(ends <= CHI2_2D_95)), trials=len(ends))
            rules.add(coverage.rule)
            out[model] = {
                "ends_inside": coverage.inside,
                "end_fraction": coverage.fraction,
                "sampled_fraction": float(np.nanmean([r.sampled_inside[model] for r in selected])),
                "noise_factor": float(np.quantile(ends, 0.95) / CHI2_2D_95),
                "ellipses_hold": coverage.consistent,
                "verdict": coverage.verdict,
            }
        return out

    if not rows:
        raise InputError("no held-out run to check the ellipses on")
    types = dict.fromkeys(r.path_type for r in rows)
    every = summary(rows)
    by_path_type = {p: summary([r for r in rows if r.path_type == p]) for p in types}
    (rule,) = rules  # every verdict by the same rule
    return {
        "rule": rule,
        "all": every,
        "by_path_type": by_path_type,
        "wheel_noise_m": {r.data_set: r.wheel_noise for r in rows},
        "parameter_relative_sd": {r.data_set: r.parameter_sd for r in rows},
        "truth_error": {r.data_set: r.truth_error.to_dict() for r in rows},
    }


def measured_clock(run: TruthRun, spec: RobotSpec) -> tuple[float, float, float] | None:
    """The run's clock by :func:`~robosurvey.odometry.truth_error.clock_drift` with ``spec``:
    ``(offset at mid-time [s], rate [s/s], rate's standard error)`` when the lag it implies
    at the run's ends is known to :data:`CLOCK_SE_LIMIT` (``se_d`` and ``se_r T / 2`` at most
    the limit), else None."""
    d, rate, se_d, se_rate = clock_drift(run, spec)
    half = 0.5 * float(run.times[-1] - run.times[0])
    if se_d <= CLOCK_SE_LIMIT and se_rate * half <= CLOCK_SE_LIMIT:
        return d, rate, se_rate
    return None


@dataclass(frozen=True, slots=True, kw_only=True)
class _ClockRow:
    data_set: str
    path_type: str
    recorded: float
    offset: float
    drift: float
    training: float
    rate: float  # NaN when the run's rate is not determined
    rate_se: float


def _clock_rows(validation: Validation, runs: Sequence[TruthRun], method: str) -> list[_ClockRow]:
    """Each held-out run's APE under ``method`` against its truth as recorded, moved by its own
    offset, by its own offset and rate, and by the training runs' mean offset and rate."""
    rows: list[_ClockRow] = []
    learned: dict[str, tuple[float, float]] = {}
    for run in runs:
        trained = validation.specs.get(run.data_set, {}).get(method)
        if trained is None:
            continue
        if run.data_set not in learned:
            clocks = [
                c
                for c in (measured_clock(r, trained) for r in runs if r.data_set != run.data_set)
                if c is not None
            ]
            learned[run.data_set] = (
                (float(np.mean([c[0] for c in clocks])), float(np.mean([c[1] for c in clocks])))
                if clocks
                else (0.0, 0.0)
            )
        odometry = run.odometry(trained)
        recorded = ape(odometry, run.truth)
        d, se = clock_offset(run, trained)
        moved = recorded if se > CLOCK_SE_LIMIT else ape(odometry, retimed(run, d).truth)
        own = measured_clock(run, trained)
        drifted = moved if own is None else ape(odometry, retimed(run, own[0], own[1]).truth)
        training = ape(odometry, retimed(run, *learned[run.data_set]).truth)
        rows.append(
            _ClockRow(
                data_set=run.data_set,
                path_type=run.path_type or "unknown",
                recorded=recorded,
                offset=moved,
                drift=drifted,
                training=training,
                rate=math.nan if own is None else own[1],
                rate_se=math.nan if own is None else own[2],
            )
        )
    return rows


def clock_corrected_ape(
    validation: Validation, runs: Sequence[TruthRun], method: str
) -> dict[str, dict[str, float]]:
    """Median held-out APE [m] per path type under ``method``: against the truth as recorded
    (``recorded``); against the truth moved onto the encoders' clock by each run's own clock
    offset (``encoder_clock``; :func:`~robosurvey.odometry.truth_error.clock_offset`, measured
    with the spec trained without the run's set; a run whose offset it cannot determine keeps
    its truth); by its offset and clock rate (``encoder_clock_rate``; :func:`measured_clock`,
    else the offset alone); and by the mean offset and rate of the training runs
    (``training_clock``: a time base learned without the held-out set, as a calibration
    would carry it; the training runs' clocks measured with the same spec). ``rate`` is the
    median of the held-out runs' own rates used [s/s] (0 when none). How much of the held-out
    error is the truth's clock, not the odometry."""
    found: dict[str, list[_ClockRow]] = {}
    for row in _clock_rows(validation, runs, method):
        found.setdefault(row.path_type, []).append(row)
    out: dict[str, dict[str, float]] = {}
    for p, rows in found.items():
        rates = [r.rate for r in rows if math.isfinite(r.rate)]
        out[p] = {
            "runs": len(rows),
            "recorded": float(np.median([r.recorded for r in rows])),
            "encoder_clock": float(np.median([r.offset for r in rows])),
            "encoder_clock_rate": float(np.median([r.drift for r in rows])),
            "training_clock": float(np.median([r.training for r in rows])),
            "rate": float(np.median(rates)) if rates else 0.0,
            "rate_runs": len(rates),
        }
    return out


def clock_rate_spread(
    validation: Validation, runs: Sequence[TruthRun], method: str
) -> dict[str, dict[str, Any]]:
    """Per data set, the clock rates of its runs (:func:`measured_clock`, with the spec
    ``method`` trained without the set) [s/s]: ``rates``, their ``mean`` and standard deviation
    ``sd`` (NaN with fewer than 2), and ``se`` the root mean square of their own standard
    errors. A rate that belongs to the recording rig has ``sd`` near ``se`` in every set and
    one mean across the sets; ``sd`` many times ``se`` means each run has its own."""
    found: dict[str, list[_ClockRow]] = {}
    for row in _clock_rows(validation, runs, method):
        found.setdefault(row.data_set, []).append(row)
    out: dict[str, dict[str, Any]] = {}
    for name, rows in sorted(found.items()):
        used = [r for r in rows if math.isfinite(r.rate)]
        rates = [r.rate for r in used]
        out[name] = {
            "path_type": rows[0].path_type,
            "runs": len(rows),
            "rates": rates,
            "mean": float(np.mean(rates)) if rates else math.nan,
            "sd": float(np.std(rates, ddof=1)) if len(rates) >= 2 else math.nan,
            "se": float(np.sqrt(np.mean([r.rate_se**2 for r in used]))) if used else math.nan,
        }
    return out


RIG_RATE_FACTOR: Final = 3.0
""":func:`rate_is_the_rigs`: how many times their own standard error the runs' rates of one
data set may scatter (standard deviation) for one rate to describe the rig."""
RIG_RATE_RULE: Final = (
    f"in every data set with 2 or more runs' rates, their standard deviation at most "
    f"{RIG_RATE_FACTOR:g} times their own standard error and their mean within "
    f"{RIG_RATE_FACTOR:g} standard errors of the sets' pooled mean"
)
""":func:`rate_is_the_rigs`'s rule in words, as the CLI and the report print it."""


def rate_is_the_rigs(spread: dict[str, dict[str, Any]], factor: float = RIG_RATE_FACTOR) -> bool:
    """Whether the clock rate is the recording rig's rather than each run's, by a stated rule
    on :func:`clock_rate_spread`'s figures: in every data set with 2 or more rates their
    standard deviation between runs is at most ``factor`` times their own standard error
    (what measurement alone would scatter them by), and every such set's mean lies within
    ``factor`` standard errors of the mean (``se / sqrt(n)``) from the sets' pooled mean. Only
    then can a rate learned on training sets be carried to a new one as part of a calibration
    (a time base, like Kalibr's camera-IMU time offset; Furgale, Rehder and Siegwart 2013).
    False when no set has 2 rates."""
    judged = [r for r in spread.values() if len(r["rates"]) >= 2]
    if not judged:
        return False
    pooled = float(np.mean([v for r in judged for v in r["rates"]]))
    return all(
        r["sd"] <= factor * r["se"]
        and abs(r["mean"] - pooled) <= factor * r["se"] / math.sqrt(len(r["rates"]))
        for r in judged
    )
