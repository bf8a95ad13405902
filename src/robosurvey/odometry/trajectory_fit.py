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

Costs (:data:`COSTS`):

``start``
    Each run's odometry from its true start against the true positions, as OptiOdom does.
``aligned``
    The positions after the rigid motion that best fits them to the truth: the cost of the
    APE the calibration is judged by (``evo_ape --align``; Grupp 2017), so a start heading
    that the truth's jitter or yaw offset turns, or a start position off by the marker, costs
    nothing. The alignment is Umeyama's by Gauss-Newton: a translation and a small rotation
    about the positions' mean solved by linear least squares with the other nuisance
    parameters, the positions turned by that angle exactly, and solved again (the second
    rotation is then of second order, so the cost is the APE to its square: within 1.4 % on
    every shipped run). It is smooth in the parameters where Umeyama's SVD is not (a turn on
    the spot, whose positions barely spread, has a best rotation that jumps with them, which a
    finite-difference Jacobian cannot follow).

Clocks (:data:`CLOCKS`): the motion capture's truth and the encoders run on different clocks
(:func:`robosurvey.odometry.truth_error.clock_drift`: an offset and a rate per run), which a
fit against the recorded truth absorbs into the wheel constants. With ``offset`` or ``drift``
each run's offset (and rate) are nuisance parameters of the fit, solved per run by linear
least squares on the odometry's velocity ``v`` and ``(t - t_mid) v`` for every trial of the
wheel constants (variable projection: Golub and Pereyra 1973), the way Kalibr estimates a
camera-IMU time offset jointly with the calibration (Furgale, Rehder and Siegwart 2013).
They are fitted to the whole error, not its high-passed steps as ``clock_drift`` does, so on
a circle, where a clock rate and a heading-gain error both move the odometry along the path
in proportion to time, they also take up what no geometry explains; the spec carries only
the wheel constants.

Which model, cost and clock generalise is decided by held-out error, not by in-sample fit
(the scrub model and the nuisance parameters always fit their training runs at least as
well): :func:`robosurvey.odometry.validation.validate`.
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

__all__ = [
    "CLOCKS",
    "COSTS",
    "MODELS",
    "FitClock",
    "FitCost",
    "FitModel",
    "TrajectoryFit",
    "fit_trajectories",
    "run_clock",
    "run_residual",
    "spec_with",
]

FitModel = Literal["constant", "scrub"]
MODELS: Final[tuple[str, ...]] = get_args(FitModel)
FitCost = Literal["start", "aligned"]
COSTS: Final[tuple[str, ...]] = get_args(FitCost)
FitClock = Literal["none", "offset", "drift"]
CLOCKS: Final[tuple[str, ...]] = get_args(FitClock)

Array = NDArray[np.float64]


def _clock_design(run: TruthRun, odometry: Array, idx: NDArray[np.int64], clock: str) -> Array:
    """``(len(idx), 2, k)``: the columns by which the truth's clock moves the odometry's
    positions at ``idx``: the velocity ``v`` (an offset ``d``) and, for ``drift``, ``(t -
    t_mid) v`` (a rate ``r``); the truth at t is the true pose at ``t + d + r (t - t_mid)``,
    to first order ``v (d + r (t - t_mid))`` off it (:func:`~robosurvey.odometry.truth_error.
    clock_drift`)."""
    if clock == "none":
        return np.zeros((len(idx), 2, 0))
    velocity = np.gradient(odometry[:, :2], run.times, axis=0)[idx]
    columns = [velocity]
    if clock == "drift":
        columns.append(velocity * (run.times[idx] - run.times.mean())[:, None])
    return np.stack(columns, axis=-1)


def run_clock(
    run: TruthRun, odometry: Array, idx: NDArray[np.int64], cost: str, clock: str
) -> tuple[Array, Array]:
    """The run's nuisance parameters fitted to its truth at ``idx``, and the odometry's
    positions there moved by them ``(len(idx), 2)``.

    Least squares of ``truth - odometry`` on the clock's columns (:func:`_clock_design`) and,
    for the ``aligned`` cost, on a translation and a small rotation about the positions' mean:
    Umeyama's alignment, which the APE applies, by two Gauss-Newton passes (the positions and
    the clock's columns turned by the first pass's angle exactly, then solved again; module
    docstring). The first value is the clock's offset [s] and rate [s/s] (0 where ``clock``
    leaves them out)."""
    design = _clock_design(run, odometry, idx, clock)
    moved = odometry[idx, :2]
    found = np.zeros(2)
    clocks = CLOCKS.index(clock)  # none 0, offset 1, drift 2
    passes = 2 if cost == "aligned" else 1
    for k in range(passes):
        full = design
        if cost == "aligned":
            centred = moved - moved.mean(axis=0)
            rigid = np.stack(
                [
                    np.broadcast_to([1.0, 0.0], moved.shape),
                    np.broadcast_to([0.0, 1.0], moved.shape),
                    np.column_stack([-centred[:, 1], centred[:, 0]]),
                ],
                axis=-1,
            )
            full = np.concatenate([design, rigid], axis=-1)
        if full.shape[-1] == 0:
            return found, moved
        flat = full.reshape(-1, full.shape[-1])
        coefficients = np.linalg.lstsq(flat, (run.truth[idx, :2] - moved).ravel(), rcond=None)[0]
        if k + 1 < passes:  # turn by the angle found, exactly, and solve again
            c, s_ = math.cos(coefficients[-1]), math.sin(coefficients[-1])
            turn = np.array([[c, -s_], [s_, c]])
            mean = moved.mean(axis=0)
            moved = (moved - mean) @ turn.T + mean
            design = np.einsum("ij,njk->nik", turn, design)
    found[:clocks] = coefficients[:clocks]
    shifted: Array = moved + full @ coefficients
    return found, shifted


def run_residual(
    run: TruthRun, odometry: Array, idx: NDArray[np.int64], cost: str, clock: str
) -> Array:
    """``(len(idx), 2)``: the odometry's positions at ``idx`` minus the truth's, after the
    run's nuisance parameters (:func:`run_clock`: its clock, and for the ``aligned`` cost
    the rigid motion that best fits them to the truth)."""
    residual: Array = run_clock(run, odometry, idx, cost, clock)[1] - run.truth[idx, :2]
    return residual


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
    position error [m] (of the ``cost``, after the nuisance parameters) before (``rms_before``,
    the given spec) and after; ``iterations`` the Levenberg-Marquardt steps taken; ``clocks``
    each run's fitted clock offset [s] and rate [s/s] (zeros where ``clock`` leaves them out).
    """

    model: str
    corrected: RobotSpec
    cost: str = "start"
    clock: str = "none"
    clocks: tuple[tuple[float, ...], ...] = ()
    rms_before: float
    rms: float
    iterations: int
    runs: int

    def to_dict(self, nominal: RobotSpec) -> dict[str, Any]:
        """JSON-ready mapping; multipliers relative to ``nominal``."""
        c = self.corrected
        return {
            "model": self.model,
            "cost": self.cost,
            "clock": self.clock,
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
            "clocks": [{"offset_s": c[0], "rate": c[1]} for c in self.clocks]
            if self.clock != "none"
            else None,
        }


def fit_trajectories(
    runs: Sequence[TruthRun],
    spec: RobotSpec,
    *,
    model: str = "constant",
    cost: str = "start",
    clock: str = "none",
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
    cost
        One of :data:`COSTS`: positions from the true start, or aligned (module docstring).
    clock
        One of :data:`CLOCKS`: each run's clock offset (and rate) as nuisance parameters.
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
    if cost not in COSTS:
        raise UnknownNameError(f"unknown fit cost {cost!r}; choose from {', '.join(COSTS)}")
    if clock not in CLOCKS:
        raise UnknownNameError(f"unknown clock model {clock!r}; choose from {', '.join(CLOCKS)}")
    samples = [np.arange(0, len(run.truth), step) for run in runs]
    weights = [1.0 / math.sqrt(len(s)) for s in samples]

    def residuals(params: Array) -> Array:
        trial = spec_with(spec, params)
        return np.concatenate(
            [
                (w * run_residual(run, run.odometry(trial, method), idx, cost, clock)).ravel()
                for run, idx, w in zip(runs, samples, weights, strict=True)
            ]
        )

    params = np.array([*spec.wheel_diameters, spec.wheel_separation])
    if model == "scrub":
        params = np.append(params, spec.scrub)
    scale = np.abs(params) * 1e-6 + np.array([0, 0, 0, 1e-6][: len(params)])
    r = residuals(params)
    objective = float(r @ r)
    before = objective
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
                objective_trial = float(r_trial @ r_trial)
                if objective_trial < objective:
                    params, r, improved = trial, r_trial, True
                    done = objective - objective_trial < 1e-12 * objective
                    objective, damping = objective_trial, max(damping / 10, 1e-9)
                    break
            damping *= 10
        if not improved or done:
            break
    total = len(runs)
    corrected = spec_with(spec, params)
    clocks = (
        ((0.0, 0.0),) * total  # no clock fitted: nothing to integrate again
        if clock == "none"
        else tuple(
            tuple(run_clock(run, run.odometry(corrected, method), idx, cost, clock)[0].tolist())
            for run, idx in zip(runs, samples, strict=True)
        )
    )
    return TrajectoryFit(
        model=model,
        corrected=replace(corrected, name=f"{spec.name} (trajectory fit, {model})"),
        cost=cost,
        clock=clock,
        clocks=clocks,
        rms_before=math.sqrt(before / total),
        rms=math.sqrt(objective / total),
        iterations=iterations,
        runs=total,
    )
