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
``fit-scrub``   the whole-trajectory fit with wheel scrub.

The verdicts are computed by stated rules (:class:`Validation`): the best method is the one
with the lowest median held-out APE over the path types asked for; a calibration makes a path
type worse when its median held-out APE there exceeds the nominal spec's.

:func:`held_out_coverage` checks the odometry's uncertainty the same way: the wheel noise is
estimated from the training sets' repeated runs (:func:`~robosurvey.odometry.uncertainty.
estimate_wheel_noise`, with the spec trained on them), and each held-out run's 95 % position
ellipses are tested against its truth.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Final

import numpy as np

from robosurvey.errors import InputError, UnknownNameError
from robosurvey.odometry.calibration import calibrate_lsq
from robosurvey.odometry.evaluation import TrajectoryErrors, trajectory_errors
from robosurvey.odometry.runs import TruthRun
from robosurvey.odometry.trajectory_fit import fit_trajectories
from robosurvey.odometry.umbmark import calibrate_recorded
from robosurvey.odometry.uncertainty import (
    CHI2_2D_95,
    estimate_wheel_noise,
    nees,
    run_with_covariance,
)
from robosurvey.robot import RobotSpec

__all__ = [
    "VALIDATION_METHODS",
    "CoverageRow",
    "Validation",
    "ValidationRow",
    "coverage_summary",
    "held_out_coverage",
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


Trainer = Callable[[Sequence[TruthRun], RobotSpec], RobotSpec | None]

VALIDATION_METHODS: Final[dict[str, Trainer]] = {
    "nominal": lambda runs, spec: spec,
    "umbmark": _umbmark,
    "lsq": _lsq,
    "fit": lambda runs, spec: fit_trajectories(runs, spec, model="constant").corrected,
    "fit-scrub": lambda runs, spec: fit_trajectories(runs, spec, model="scrub").corrected,
}
"""Calibration methods by name: each trains a spec on runs (None when it cannot)."""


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

    def best(self, path_types: Sequence[str]) -> str:
        """The method with the lowest median held-out APE over the runs of ``path_types``."""

        def score(method: str) -> float:
            values = [
                r.errors.ape for r in self.rows if r.method == method and r.path_type in path_types
            ]
            return float(np.median(values)) if values else float("inf")

        return min(self.methods, key=score)

    def made_worse(self, method: str) -> list[str]:
        """Path types whose median held-out APE under ``method`` exceeds the nominal spec's."""
        return [p for p in self.path_types if self.median(method, p) > self.median("nominal", p)]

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
        Fewer than two data sets, or an unknown method.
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


@dataclass(frozen=True, slots=True, kw_only=True)
class CoverageRow:
    """One held-out run's 95 % ellipses against its truth.

    ``wheel_noise`` the k estimated without the run's set [m]; ``end_nees`` the normalised
    estimation error squared of the end position; ``sampled_inside`` the fraction of the
    positions sampled every ``every`` intervals that lie inside their ellipse.
    """

    data_set: str
    run: str
    path_type: str
    wheel_noise: float
    end_nees: float
    sampled_inside: float

    @property
    def inside(self) -> bool:
        """Whether the true end position lies inside its 95 % ellipse."""
        return self.end_nees <= CHI2_2D_95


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
    ``validation`` when given), the wheel noise is estimated from the other sets' repeated
    runs with that spec, and the held-out runs are integrated with their covariance from the
    true start. Sets for which either is impossible are left out.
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
        for run in (r for r in runs if r.data_set == held):
            poses, covs = run_with_covariance(run, trained, k)
            sampled = np.arange(every, len(poses), every)
            errors = run.truth[:, :2] - poses[:, :2]
            inside = nees(errors[sampled], covs[sampled]) <= CHI2_2D_95
            rows.append(
                CoverageRow(
                    data_set=held,
                    run=run.name,
                    path_type=run.path_type or "unknown",
                    wheel_noise=k,
                    end_nees=float(nees(errors[-1:], covs[-1:])[0]),
                    sampled_inside=float(np.mean(inside)) if sampled.size else float("nan"),
                )
            )
    return tuple(rows)


def coverage_summary(rows: Sequence[CoverageRow]) -> dict[str, Any]:
    """Per path type and over all: runs, end positions inside their 95 % ellipse, the mean
    fraction of sampled positions inside, and ``noise_factor``: how many times larger the
    wheel noise would have to be for 95 % of the end positions to lie inside (the NEES scales
    as 1/k; the 95th percentile of the end NEES over the chi-square quantile)."""

    def summary(selected: Sequence[CoverageRow]) -> dict[str, Any]:
        ends = np.array([r.end_nees for r in selected])
        return {
            "runs": len(selected),
            "ends_inside": int(np.sum(ends <= CHI2_2D_95)),
            "end_fraction": float(np.mean(ends <= CHI2_2D_95)),
            "sampled_fraction": float(np.nanmean([r.sampled_inside for r in selected])),
            "noise_factor": float(np.quantile(ends, 0.95) / CHI2_2D_95),
        }

    if not rows:
        raise InputError("no held-out run to check the ellipses on")
    types = dict.fromkeys(r.path_type for r in rows)
    return {
        "all": summary(rows),
        "by_path_type": {p: summary([r for r in rows if r.path_type == p]) for p in types},
        "wheel_noise_m": {r.data_set: r.wheel_noise for r in rows},
    }
