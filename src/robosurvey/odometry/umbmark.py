"""UMBmark: the bidirectional square-path test and the calibration that follows from it.

Borenstein & Feng (1995), "UMBmark: A benchmark test for measuring odometry errors in mobile
robots", SPIE; and (1996), "Measurement and correction of systematic odometry errors in mobile
robots", IEEE Trans. Robotics and Automation 12(6):869-880. docs/paper.md section 3 states the
procedure and formulas (restated in ``docs/umbmark.md``); the signs below are derived for this
project's frames (x forward at the start, y left, a clockwise run turning right into y < 0).

The return-position error of a run is ``eps = true position - odometry position`` at the end.
A heading error ``phi`` made at point ``p`` of a square that should return to the origin
moves the end by ``phi (p_y, -p_x)``. A turn error ``a`` (each turn ``a`` too far
counter-clockwise; type A, wheelbase) at the three inner corners gives ``x = -2 a L`` in both
directions; a curvature ``beta`` per leg (type B, unequal wheels; the leg acts as a turn by
``beta`` at its midpoint) gives ``x = -2 beta L`` clockwise and ``+2 beta L`` counter-clockwise.
Hence Borenstein and Feng's

    alpha = (x_cw + x_ccw) / (-4 L),     beta = (x_cw - x_ccw) / (-4 L),

``R = (L / 2) / sin(beta / 2)`` (the radius of the curved legs), ``E_d = (R + b/2) / (R - b/2)``
and ``E_b = (pi/2) / (pi/2 - alpha)``. The derivation is first order in the errors (and exact
only for turns on the spot), so the procedure can be repeated.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.budgets import check_umbmark
from robosurvey.errors import InputError
from robosurvey.odometry.runs import TruthRun
from robosurvey.odometry.simulator import (
    ERROR_RATIO_RANGE,
    NO_ERRORS,
    RobotErrors,
    Stopping,
    odometry_driven_program,
    simulate,
)
from robosurvey.odometry.square import square_moves
from robosurvey.progress import progress_bar
from robosurvey.robot import RobotSpec, TurnKind

__all__ = [
    "NOTHING_TO_CORRECT",
    "UmbmarkCalibration",
    "UmbmarkEstimate",
    "UmbmarkResult",
    "calibrate_recorded",
    "calibrate_simulated",
    "estimate_corrections",
    "improvement",
    "odometry_driven_program",
    "simulate_runs",
    "simulate_umbmark",
    "umbmark_from_runs",
    "umbmark_result",
]

# --- results and the correction ----------------------------------------------------------------

NOTHING_TO_CORRECT: Final = 1e-6
"""An E_max,syst below this [m] (a micrometre, a thousandth of what a tape measures a return
error to) is no systematic error: the improvement over it is undefined, not a ratio of two
round-off errors (a perfect robot's 4 m squares return within 5 nm)."""


def improvement(before: float, after: float) -> float:
    """E_max,syst before over after: NaN when ``before`` is below :data:`NOTHING_TO_CORRECT`
    (nothing to correct), infinity when only ``after`` is 0."""
    if not before >= NOTHING_TO_CORRECT:
        return math.nan
    return before / after if after > 0 else math.inf


@dataclass(frozen=True, slots=True, kw_only=True)
class UmbmarkResult:
    """Return-position errors of the runs of both directions.

    ``errors_cw``/``errors_ccw`` are ``(n, 2)`` arrays of ``eps = true - odometry`` [m] at the
    end of each run.
    """

    errors_cw: NDArray[np.float64]
    errors_ccw: NDArray[np.float64]

    @property
    def cg_cw(self) -> NDArray[np.float64]:
        """Centre of gravity (x_cg, y_cg) of the clockwise errors [m]."""
        cg: NDArray[np.float64] = self.errors_cw.mean(axis=0)
        return cg

    @property
    def cg_ccw(self) -> NDArray[np.float64]:
        """Centre of gravity of the counter-clockwise errors [m]."""
        cg: NDArray[np.float64] = self.errors_ccw.mean(axis=0)
        return cg

    @property
    def warnings(self) -> tuple[str, ...]:
        """What the user should know about these errors: a direction with one run only has a
        "centre of gravity" that is that run, so its systematic part cannot be told from the
        run's random error (Borenstein and Feng run five each way)."""
        return tuple(
            f"only one {name} run: its centre of gravity is that one run, systematic and "
            "random errors together (UMBmark asks for five)"
            for name, errors in (
                ("clockwise", self.errors_cw),
                ("counter-clockwise", self.errors_ccw),
            )
            if len(errors) == 1
        )

    @property
    def emax_syst(self) -> float:
        """E_max,syst = max(r_cg,cw, r_cg,ccw) [m], the measure of systematic odometry error."""
        return float(max(np.hypot(*self.cg_cw), np.hypot(*self.cg_ccw)))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return {
            "emax_syst_m": self.emax_syst,
            "cg_cw": self.cg_cw.tolist(),
            "cg_ccw": self.cg_ccw.tolist(),
            "errors_cw": self.errors_cw.tolist(),
            "errors_ccw": self.errors_ccw.tolist(),
            "warnings": list(self.warnings),
        }


def umbmark_result(errors_cw: Any, errors_ccw: Any) -> UmbmarkResult:
    """Check and wrap return-position errors; at least one run is needed in each direction
    (with one, :attr:`UmbmarkResult.warnings` says so)."""
    arrays = []
    for name, errors in (("clockwise", errors_cw), ("counter-clockwise", errors_ccw)):
        array = np.asarray(errors, dtype=np.float64).reshape(-1, 2)
        if len(array) < 1:
            raise InputError(f"UMBmark needs at least 1 {name} run, got none")
        if not np.all(np.isfinite(array)):
            raise InputError(f"the {name} errors must be finite numbers")
        arrays.append(array)
    return UmbmarkResult(errors_cw=arrays[0], errors_ccw=arrays[1])


@dataclass(frozen=True, slots=True, kw_only=True)
class UmbmarkEstimate:
    """Borenstein and Feng's estimate of the systematic errors, and the corrected robot.

    ``alpha``/``beta`` [rad], ``radius`` of the curved legs [m] (inf when beta = 0), the
    relative ``ed``/``eb`` found in these runs, and ``corrected``: the spec used for the
    runs with its wheel-diameter multipliers and wheelbase corrected.
    """

    alpha: float
    beta: float
    radius: float
    ed: float
    eb: float
    corrected: RobotSpec

    def to_dict(self, nominal: RobotSpec) -> dict[str, Any]:
        """JSON-ready mapping; the cumulative values are relative to ``nominal``."""
        c = self.corrected
        return {
            "alpha_rad": self.alpha,
            "beta_rad": self.beta,
            "radius_m": self.radius if math.isfinite(self.radius) else None,
            "ed": c.right_scale / c.left_scale,
            "eb": c.wheel_separation / nominal.wheel_separation,
            "ed_this_step": self.ed,
            "eb_this_step": self.eb,
            "wheel_diameters_m": list(c.wheel_diameters),
            "wheelbase_m": c.wheel_separation,
            "ros": c.ros_multipliers(nominal),
        }


def estimate_corrections(result: UmbmarkResult, side: float, spec: RobotSpec) -> UmbmarkEstimate:
    """Borenstein and Feng's correction from the two centres of gravity (docs/paper.md, section 3).

    ``spec`` is what the robot's odometry used in the runs; the corrected spec multiplies its
    wheel diameters by ``c_L = 2 / (E_d + 1)`` and ``c_R = 2 / (1 / E_d + 1)`` (which keeps the
    average diameter) and its wheelbase by ``E_b``.

    Examples
    --------
    Clockwise errors 2 cm further in -x than counter-clockwise ones, on a 4 m square:

    >>> from robosurvey.robot import PAPER_ROBOT
    >>> r = umbmark_result([[-0.1, 0.0], [-0.1, 0.0]], [[-0.08, 0.0], [-0.08, 0.0]])
    >>> e = estimate_corrections(r, 4.0, PAPER_ROBOT)
    >>> round(e.alpha, 6), round(e.beta, 6)
    (0.01125, 0.00125)
    """
    if not (math.isfinite(side) and side > 0):
        raise InputError(f"side must be a positive length, got {side!r}")
    x_cw, x_ccw = float(result.cg_cw[0]), float(result.cg_ccw[0])
    alpha = (x_cw + x_ccw) / (-4 * side)
    beta = (x_cw - x_ccw) / (-4 * side)
    b = spec.wheel_separation
    if beta == 0:
        radius, ed = math.inf, 1.0
    else:
        radius = (side / 2) / math.sin(beta / 2)
        ed = (radius + b / 2) / (radius - b / 2)
    eb = (math.pi / 2) / (math.pi / 2 - alpha)
    low, high = ERROR_RATIO_RANGE
    if not (low <= ed <= high and low <= eb <= high):
        raise InputError(
            f"the return errors (centres of gravity at x {x_cw:.4g} m clockwise and "
            f"{x_ccw:.4g} m counter-clockwise, on a {side:g} m square) give E_d = {ed:.4g} and "
            f"E_b = {eb:.4g}; UMBmark corrects ratios from {low:g} to {high:g} only: check the "
            "runs' units, the wheel sizes, the wheelbase and the side"
        )
    c_left, c_right = 2 / (ed + 1), 2 / (1 / ed + 1)
    corrected = replace(
        spec,
        left_scale=spec.left_scale * c_left,
        right_scale=spec.right_scale * c_right,
        wheel_separation=b * eb,
        name=f"{spec.name} (UMBmark-corrected)" if "corrected" not in spec.name else spec.name,
    )
    return UmbmarkEstimate(
        alpha=alpha, beta=beta, radius=radius, ed=ed, eb=eb, corrected=corrected
    )


# --- in simulation -------------------------------------------------------------------------------


def simulate_umbmark(
    belief: RobotSpec,
    *,
    truth: RobotSpec | None = None,
    errors: RobotErrors = NO_ERRORS,
    side: float = 4.0,
    runs: int = 5,
    turns: TurnKind = "spin",
    method: str = "midpoint",
    stopping: Stopping = "pulse",
    rng: np.random.Generator | int | None = None,
    on_run: Callable[[], object] | None = None,
) -> UmbmarkResult:
    """Run the bidirectional square-path test on the ground-truth simulator.

    Parameters
    ----------
    belief
        The robot's odometry (what it drives by and computes its position with).
    truth
        The robot as built (default: ``belief`` without its calibration); ``errors`` apply to it.
    errors
        Systematic and non-systematic errors of the true robot.
    side, runs, turns
        Square side [m], runs per direction, ``spin`` (Borenstein) or ``pivot`` (the paper).
    method
        Odometry method.
    stopping
        How the controller ends a move (see :func:`odometry_driven_program`).
    rng
        Seed or Generator for slip and bumps; each run draws its own.
    on_run
        Called after each simulated run (a progress bar's update, say).
    """
    return umbmark_from_runs(
        simulate_runs(
            belief,
            truth=truth,
            errors=errors,
            side=side,
            runs=runs,
            turns=turns,
            stopping=stopping,
            rng=rng,
            on_run=on_run,
        ),
        belief,
        side=side,
        method=method,
    )


def simulate_runs(
    belief: RobotSpec,
    *,
    truth: RobotSpec | None = None,
    errors: RobotErrors = NO_ERRORS,
    side: float = 4.0,
    runs: int = 5,
    turns: TurnKind = "spin",
    stopping: Stopping = "pulse",
    rng: np.random.Generator | int | None = None,
    on_run: Callable[[], object] | None = None,
) -> list[TruthRun]:
    """The simulated UMBmark runs (clockwise first), as runs with ground truth; ``on_run`` is
    called after each."""
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise InputError(f"runs must be a positive integer per direction, got {runs!r}")
    check_umbmark(belief, side=side, runs=runs, iterations=0)
    built = truth if truth is not None else replace(belief, left_scale=1.0, right_scale=1.0)
    generator = np.random.default_rng(rng)
    out = []
    for direction in ("cw", "ccw"):
        program = odometry_driven_program(
            square_moves(side, direction, turns, stops=True), belief, stopping=stopping
        )
        for k in range(runs):
            sim = simulate(program, built, errors=errors, rng=generator)
            out.append(TruthRun.from_simulation(sim, built, f"simulated {direction} {k + 1}"))
            if on_run is not None:
                on_run()
    return out


def umbmark_from_runs(
    runs: Sequence[TruthRun], spec: RobotSpec, *, side: float, method: str = "midpoint"
) -> UmbmarkResult:
    """Return-position errors of runs with ground truth, sorted by direction of turn.

    Raises
    ------
    InputError
        A run that does not close its square (its true end is more than a quarter of the side
        from its start) or does not turn once round (its true heading changes by less than
        180 or more than 540 degrees), or no run in a direction.
    """
    errors: dict[str, list[NDArray[np.float64]]] = {"cw": [], "ccw": []}
    for run in runs:
        gap = float(np.hypot(*(run.end[:2] - run.start[:2])))
        if gap > side / 4:
            raise InputError(
                f"run {run.name} does not close a square: it ends {gap:.3g} m from its start "
                f"(side {side:g} m)"
            )
        turn = abs(run.heading_change)
        if not math.pi < turn < 3 * math.pi:  # a square turns once round, by 2 pi
            raise InputError(
                f"run {run.name} does not go round a square: it turns through "
                f"{math.degrees(turn):.0f} deg, not about 360"
            )
        errors[run.direction].append(run.return_error(spec, method))
    return umbmark_result(errors["cw"], errors["ccw"])


def calibrate_recorded(
    runs: Sequence[TruthRun],
    spec: RobotSpec,
    *,
    side: float,
    method: str = "midpoint",
    iterations: int = 1,
) -> UmbmarkCalibration:
    """UMBmark on recorded runs, and the same ticks integrated again with the correction.

    The robot's path does not change (it was recorded); only its odometry does, so "after" is
    an in-sample measure of how well the corrected parameters explain these runs.
    """
    _check_iterations(iterations)
    return _iterate(
        spec,
        lambda belief: umbmark_from_runs(runs, belief, side=side, method=method),
        side,
        iterations,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class UmbmarkCalibration:
    """UMBmark before and after calibration.

    ``history`` holds every result, the first before any correction; ``estimate`` is the last
    correction kept and ``corrected`` the calibrated spec; ``after`` its result.
    """

    nominal: RobotSpec
    before: UmbmarkResult
    after: UmbmarkResult
    estimate: UmbmarkEstimate
    history: tuple[UmbmarkResult, ...] = field(default=())

    @property
    def corrected(self) -> RobotSpec:
        """The calibrated robot spec."""
        return self.estimate.corrected

    @property
    def improvement(self) -> float:
        """E_max,syst before over after (:func:`improvement`)."""
        return improvement(self.before.emax_syst, self.after.emax_syst)

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``robosurvey umbmark``."""
        return {
            "before": self.before.to_dict(),
            "after": self.after.to_dict(),
            "estimate": self.estimate.to_dict(self.nominal),
            "improvement": self.improvement,
            "iterations": len(self.history) - 1,
            "emax_syst_history_m": [h.emax_syst for h in self.history],
        }


def calibrate_simulated(
    spec: RobotSpec,
    *,
    errors: RobotErrors,
    side: float = 4.0,
    runs: int = 5,
    turns: TurnKind = "spin",
    iterations: int = 1,
    method: str = "midpoint",
    stopping: Stopping = "pulse",
    rng: np.random.Generator | int | None = None,
    progress: bool = False,
) -> UmbmarkCalibration:
    """UMBmark, correct, run UMBmark again with the corrected odometry; up to ``iterations``
    times, stopping early when E_max,syst stops improving (the best correction is kept).
    ``progress`` shows a bar of the simulated runs on stderr.

    Raises :class:`~robosurvey.errors.ResourceError` before the first run when the runs would
    not fit in the memory available or take longer than the time limit
    (:func:`~robosurvey.budgets.check_umbmark`)."""
    _check_iterations(iterations)
    check_umbmark(spec, side=side, runs=runs, iterations=iterations)
    generator = np.random.default_rng(rng)
    truth = replace(spec, left_scale=1.0, right_scale=1.0)

    total = 2 * runs * (iterations + 1)  # at most: the iterations may stop early
    with progress_bar(progress, total=total, unit="run") as bar:

        def run(belief: RobotSpec) -> UmbmarkResult:
            return simulate_umbmark(
                belief,
                truth=truth,
                errors=errors,
                side=side,
                runs=runs,
                turns=turns,
                method=method,
                stopping=stopping,
                rng=generator,
                on_run=bar.update,
            )

        return _iterate(spec, run, side, iterations)


def _check_iterations(iterations: int) -> None:
    if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 1:
        raise InputError(f"iterations must be a positive integer, got {iterations!r}")


def _iterate(
    spec: RobotSpec, run: Callable[[RobotSpec], UmbmarkResult], side: float, iterations: int
) -> UmbmarkCalibration:
    """Measure, correct, measure again; stop when E_max,syst stops improving (keep the best)."""
    history = [run(spec)]
    belief, best = spec, None
    for _ in range(iterations):
        estimate = estimate_corrections(history[-1], side, belief)
        result = run(estimate.corrected)
        history.append(result)
        if best is not None and result.emax_syst >= best[1].emax_syst:
            break
        best = (estimate, result)
        belief = estimate.corrected
    assert best is not None
    return UmbmarkCalibration(
        nominal=spec, before=history[0], after=best[1], estimate=best[0], history=tuple(history)
    )
