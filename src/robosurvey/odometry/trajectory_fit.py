"""Calibration from whole trajectories: wheel diameters and wheelbase (and wheel scrub) fitted
to every ground-truth pose of any runs, circles, free paths and squares together.

The idea is OptiOdom's (Sousa, Petry, Costa et al. 2022, "OptiOdom: a generic approach for
odometry calibration of wheeled mobile robots", J. Intell. Robot. Syst. 105:39): integrate the
odometry of each run from its true start with trial parameters and minimise the squared
distance between the odometry and the true positions. OptiOdom minimises the error at the
ends of path segments by resilient back-propagation; this module uses the positions at every
``step``-th sample of each run, each run weighted equally (the mean squared error of a run,
summed over runs), and Levenberg-Marquardt steps on a finite-difference Jacobian: three or
four parameters, a few iterations.

Models (:data:`MODELS`):

``constant``
    Left and right wheel diameters and one wheelbase: the rigid kinematics of the paper.
``scrub``
    The same plus the wheel-scrub constant of :mod:`robosurvey.odometry.scrub`: an effective
    wheelbase ``b (1 + scrub u)`` that depends on how tightly the robot turns.

Which model generalises is decided by held-out error, not by in-sample fit (the scrub model
always fits its training runs at least as well): :func:`robosurvey.odometry.validation.validate`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Final, Literal, get_args

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import InputError, UnknownNameError
from robosurvey.odometry.runs import TruthRun
from robosurvey.robot import RobotSpec

__all__ = ["MODELS", "FitModel", "TrajectoryFit", "fit_trajectories", "spec_with"]

FitModel = Literal["constant", "scrub"]
MODELS: Final[tuple[str, ...]] = get_args(FitModel)

Array = NDArray[np.float64]


def spec_with(spec: RobotSpec, params: Array) -> RobotSpec:
    """``spec`` with wheel diameters ``params[0:2]`` (left, right) [m], wheelbase
    ``params[2]`` [m] and, when given, scrub ``params[3]``."""
    nominal = spec.wheel_diameter
    return replace(
        spec,
        left_scale=float(params[0]) / nominal,
        right_scale=float(params[1]) / nominal,
        wheel_separation=float(params[2]),
        scrub=float(params[3]) if len(params) > 3 else spec.scrub,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class TrajectoryFit:
    """Parameters fitted to whole trajectories.

    ``corrected`` is the calibrated spec; ``rms`` the root of the run-weighted mean squared
    position error [m] before (``rms_before``, the given spec) and after; ``iterations`` the
    Levenberg-Marquardt steps taken.
    """

    model: str
    corrected: RobotSpec
    rms_before: float
    rms: float
    iterations: int
    runs: int

    def to_dict(self, nominal: RobotSpec) -> dict[str, Any]:
        """JSON-ready mapping; multipliers relative to ``nominal``."""
        c = self.corrected
        return {
            "model": self.model,
            "wheel_diameters_m": list(c.wheel_diameters),
            "wheelbase_m": c.wheel_separation,
            "scrub": c.scrub,
            "ed": c.right_scale / c.left_scale,
            "eb": c.wheel_separation / nominal.wheel_separation,
            "ros": c.ros_multipliers(nominal),
            "rms_before_m": self.rms_before,
            "rms_m": self.rms,
            "iterations": self.iterations,
            "runs": self.runs,
        }


def fit_trajectories(
    runs: Sequence[TruthRun],
    spec: RobotSpec,
    *,
    model: str = "constant",
    step: int = 5,
    method: str = "midpoint",
    max_iterations: int = 30,
) -> TrajectoryFit:
    """Fit the wheel diameters, wheelbase (and scrub) to the true positions of ``runs``.

    Parameters
    ----------
    runs
        Runs with ground truth at every interval; any paths, at least one.
    spec
        The robot; its calibration is the starting point.
    model
        One of :data:`MODELS`.
    step
        Use every ``step``-th true pose (the poses of a 20 Hz run are strongly correlated).
    method
        Odometry method used to integrate.

    Raises
    ------
    InputError
        No runs, or a fit that leaves the physical range (the runs do not determine the
        parameters: a spin-only set says nothing about the wheel diameters' sum).
    """
    if model not in MODELS:
        raise UnknownNameError(f"unknown fit model {model!r}; choose from {', '.join(MODELS)}")
    if not runs:
        raise InputError("a trajectory fit needs at least one run")
    if isinstance(step, bool) or not isinstance(step, int) or step < 1:
        raise InputError(f"step must be a positive integer, got {step!r}")
    samples = [np.arange(0, len(run.truth), step) for run in runs]
    weights = [1.0 / math.sqrt(len(s)) for s in samples]

    def residuals(params: Array) -> Array:
        trial = spec_with(spec, params)
        return np.concatenate(
            [
                (w * (run.odometry(trial, method)[idx, :2] - run.truth[idx, :2])).ravel()
                for run, idx, w in zip(runs, samples, weights, strict=True)
            ]
        )

    params = np.array([*spec.wheel_diameters, spec.wheel_separation])
    if model == "scrub":
        params = np.append(params, spec.scrub)
    scale = np.abs(params) * 1e-6 + np.array([0, 0, 0, 1e-6][: len(params)])
    r = residuals(params)
    cost = float(r @ r)
    before = cost
    damping, iterations = 1e-3, 0
    for iterations in range(1, max_iterations + 1):  # noqa: B007 - the count is reported
        jacobian = np.column_stack(
            [
                (residuals(params + h * e) - r) / h
                for h, e in zip(scale, np.eye(len(params)), strict=True)
            ]
        )
        normal = jacobian.T @ jacobian
        gradient = jacobian.T @ r
        improved = False
        for _ in range(10):
            delta = np.linalg.solve(normal + damping * np.diag(np.diag(normal)), -gradient)
            trial = params + delta
            if np.all(trial[:3] > 0) and (len(trial) < 4 or trial[3] > -1):
                r_trial = residuals(trial)
                cost_trial = float(r_trial @ r_trial)
                if cost_trial < cost:
                    params, r, improved = trial, r_trial, True
                    done = cost - cost_trial < 1e-12 * cost
                    cost, damping = cost_trial, max(damping / 10, 1e-9)
                    break
            damping *= 10
        if not improved or done:
            break
    total = len(runs)
    return TrajectoryFit(
        model=model,
        corrected=replace(spec_with(spec, params), name=f"{spec.name} (trajectory fit, {model})"),
        rms_before=math.sqrt(before / total),
        rms=math.sqrt(cost / total),
        iterations=iterations,
        runs=total,
    )
