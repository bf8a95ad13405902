"""The ground truth's own error, for checking odometry ellipses against a reference.

A held-out run's 95 % ellipse is tested against the motion-capture truth, which has errors of
its own. Comparing an estimate with a reference, the difference ``truth - odometry`` has the
covariance of the odometry's error plus the reference's (the two independent), and the mean
of the reference's error; the check must use both, while the odometry's own ellipses stay
the robot's. Four errors of the truth, each a stated quantity estimated from runs with
ground truth (:func:`estimate_truth_error`):

Marker offset
    The truth follows a point ``o`` (robot frame) off the rotation centre, and every run's
    truth is referred to its own start, so at a sample of heading ``theta`` it is off by
    ``(R(theta) - R(theta_0)) o``: nothing on a straight, up to ``2 |o|`` half-way round a
    turn on the spot. Estimated on every turn on the spot (a motion piece whose intervals
    mostly turn the wheels opposite ways), where the odometry barely moves and the truth
    circles the rotation centre: least squares of the piece's ``truth - odometry`` on
    ``R(theta) - R(theta_0)``. Each data set's offset is the mean over its turns; the motion
    capture's marker (rigid body) is set up per session, so a new set's offset is unknown
    with the scatter between the sets: the mean of the sets' offsets, and their covariance
    times ``1 + 1/n`` (the new set's own deviation plus the mean's error).
Yaw offset
    The truth's heading is not the direction the robot drives: on every straight of the
    shipped sets the truth moves 0.29-0.40 degrees to the left of its own heading (a motion
    capture rigid body whose axes are turned from the robot's; a robot crabbing sideways would
    look the same, but a differential drive on a level floor does not). With the truth's
    positions referred to its start heading, they are the robot's turned by that angle
    ``alpha`` about the start: off by ``(R(alpha) - I) (p - p_0)``, to first order ``alpha w``
    with ``w = i (p - p_0)``, growing with the distance from the start. Measured on every
    straight (a motion piece that mostly drives, turns by at most :data:`STRAIGHT_TURN` and
    moves at least :data:`STRAIGHT_LENGTH`) as the direction of the truth's displacement in
    its own frame, ``angle(sum d_k e^(-i theta_k))`` (no odometry needed); per data set the
    mean, and a new set's angle unknown with the scatter between the sets (times ``1 +
    1/n``), as the marker offset.
Clock offset
    The truth's time base is off from the encoders' by ``d`` per run (the truth at t is the
    true pose at ``t + d``), so a moving robot's truth is off by ``v d`` (``v`` the velocity).
    Measured per run by regressing the high-passed position error ``truth - odometry`` on the
    high-passed odometry velocity (a centred moving mean over ``window`` samples either side
    removed from both, which removes the odometry's slow drift and keeps the steps at starts
    and stops): ``d = sum(e' . v') / sum(|v'|^2)``. A new run's ``d`` is unknown with the
    scatter of the runs' offsets (mean and standard deviation; runs whose own estimate has a
    standard error above :data:`CLOCK_SE_LIMIT`, those that barely move, are not used).
Clock rate (a diagnostic, not in :class:`TruthError`)
    The two time bases also run at slightly different rates: the offset grows through a run,
    ``d(t) = d + r (t - t_mid)`` (:func:`clock_drift`: the same regression with the
    high-passed ``(t - t_mid) v`` as a second regressor). On the shipped squares and free
    paths ``r`` is -0.3 to -2.6 ms per second (all 22 runs negative; circles -1.2 to +0.5),
    and the truth's heading against the odometry's turn rate gives the same figures (an
    independent signature). On a free path it moves the truth by up to ``v |r| T / 2``: 1.7
    cm on a 98 s run at 2.6 ms/s and 0.13 m/s (docs/calibration.md, "What the free paths'
    residual is"). It moves a truth onto the encoders' clock (:func:`retimed`) in the
    held-out check, not in the ellipses; the clock-aware trajectory fits take each training
    run's offset and rate as nuisance parameters (:mod:`robosurvey.odometry.trajectory_fit`).
    Within a data set the runs' rates scatter 5-17 times their own standard errors: each run
    has its own (:func:`robosurvey.odometry.validation.rate_is_the_rigs`).
Jitter
    The truth scatters about a standing robot: ``position_sd`` per axis and ``heading_sd``,
    measured in stops of at least :data:`STILL_SAMPLES` intervals (their first two samples,
    the robot settling, left out). The odometry starts from the truth's first sample, so its
    heading error turns the whole odometry about the start (``heading_sd^2 w w^T``, ``w = i (p
    - p_0)``), and both the start's and the sample's position jitter count (``2
    position_sd^2 I``).

To first order the four add: the truth's error at a sample has mean ``(R(theta) -
R(theta_0)) mu_o + mu_alpha w + v mu_d`` and covariance ``A S A^T + (sd_alpha^2 + sd_h^2) w
w^T + sd_d^2 v v^T + 2 sd_p^2 I`` (:meth:`TruthError.moments`), with the odometry's heading,
position and velocity (the truth's own would put the truth's error into its covariance).

References: Bar-Shalom, Li and Kirubarajan (2001), "Estimation with Applications to Tracking
and Navigation", ch. 5.4 (consistency tests of an estimator against a reference: the NEES of
the difference with the covariance of the difference).
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robosurvey.covariances import check_covariance
from robosurvey.errors import InputError
from robosurvey.odometry.runs import DRIVE, SPIN, STILL, TruthRun, motion_classes
from robosurvey.robot import RobotSpec

__all__ = [
    "CLOCK_SE_LIMIT",
    "CLOCK_WINDOW",
    "STILL_SAMPLES",
    "STRAIGHT_LENGTH",
    "STRAIGHT_TURN",
    "TruthError",
    "clock_drift",
    "clock_offset",
    "estimate_truth_error",
    "jitter",
    "marker_offsets",
    "retimed",
    "spin_offset",
    "yaw_offsets",
]

Array = NDArray[np.float64]

CLOCK_WINDOW: Final = 20
"""Samples either side of the moving mean the clock offset's regression removes (1 s at
20 Hz: longer than a start or a stop, shorter than the odometry's drift)."""

CLOCK_SE_LIMIT: Final = 0.01
"""A run's clock offset is used for the scatter only when its standard error is at most this
[s] (a fifth of a 50 ms cycle); turns on the spot barely move and leave it undetermined."""

STILL_SAMPLES: Final = 10
"""Intervals of a stop in which the truth's jitter is measured, at least."""

STRAIGHT_TURN: Final = 0.05
"""The largest net turn [rad] of a motion piece that counts as a straight for the yaw offset."""

STRAIGHT_LENGTH: Final = 0.2
"""The shortest straight [m] the yaw offset is measured on."""


@dataclass(frozen=True, slots=True, kw_only=True)
class TruthError:
    """The ground truth's error model (module docstring): the marker offset's mean [m] and
    covariance [m^2] in the robot frame, the yaw offset's mean and standard deviation [rad]
    (the direction of travel in the truth's frame), the clock offset's mean and standard
    deviation [s]
    (the truth at t is the true pose at t + d), and the jitter of a standing robot's truth
    (``position_sd`` [m] per axis, ``heading_sd`` [rad]). The default is an exact truth."""

    marker_offset: tuple[float, float] = (0.0, 0.0)
    marker_covariance: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    yaw_offset: float = 0.0
    yaw_sd: float = 0.0
    clock_offset: float = 0.0
    clock_sd: float = 0.0
    position_sd: float = 0.0
    heading_sd: float = 0.0

    def __post_init__(self) -> None:
        cov = check_covariance(self.marker_covariance, "marker_covariance")
        if cov.shape != (2, 2):
            raise InputError(
                f"marker_covariance must be a symmetric positive semi-definite 2 x 2 matrix, "
                f"got {cov.tolist()}"
            )
        object.__setattr__(
            self, "marker_covariance", tuple(tuple(float(v) for v in row) for row in cov)
        )
        for name in ("yaw_sd", "clock_sd", "position_sd", "heading_sd"):
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0:
                raise InputError(f"{name} must be finite and >= 0, got {value!r}")

    def moments(self, poses: ArrayLike, times: ArrayLike) -> tuple[Array, Array]:
        """``(N + 1, 2)`` mean [m] and ``(N + 1, 2, 2)`` covariance [m^2] of the truth's
        position error at each of the odometry's ``poses`` (``(N + 1, 3)``, from the run's
        true start) at ``times`` [s]; the velocity is the poses' central difference."""
        p = np.asarray(poses, dtype=np.float64)
        t = np.asarray(times, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3 or t.shape != (len(p),) or len(p) < 2:
            raise InputError(
                f"poses must be (N + 1, 3) and times (N + 1,), N >= 1; got {p.shape}, {t.shape}"
            )
        turn = _turned(p[:, 2], p[0, 2])  # (N + 1, 2, 2): R(theta) - R(theta_0)
        velocity = np.gradient(p[:, :2], t, axis=0)
        w = np.column_stack([-(p[:, 1] - p[0, 1]), p[:, 0] - p[0, 0]])  # i (p - p_0)
        mean = (
            turn @ np.asarray(self.marker_offset)
            + self.yaw_offset * w
            + self.clock_offset * velocity
        )
        cov = turn @ np.array(self.marker_covariance) @ np.swapaxes(turn, -1, -2)
        cov += (self.yaw_sd**2 + self.heading_sd**2) * w[:, :, None] * w[:, None, :]
        cov += self.clock_sd**2 * velocity[:, :, None] * velocity[:, None, :]
        cov[1:] += 2 * self.position_sd**2 * np.eye(2)
        return mean, cov

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping in SI units."""
        return {
            "marker_offset_m": list(self.marker_offset),
            "marker_sd_m": np.sqrt(np.diag(self.marker_covariance)).tolist(),
            "marker_covariance_m2": [list(row) for row in self.marker_covariance],
            "yaw_offset_rad": self.yaw_offset,
            "yaw_sd_rad": self.yaw_sd,
            "clock_offset_s": self.clock_offset,
            "clock_sd_s": self.clock_sd,
            "position_sd_m": self.position_sd,
            "heading_sd_rad": self.heading_sd,
        }


def _turned(headings: Array, start: float) -> Array:
    """``R(theta) - R(theta_0)`` for each heading, ``(M, 2, 2)``."""
    c = np.cos(headings) - math.cos(start)
    s = np.sin(headings) - math.sin(start)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def spin_offset(piece: TruthRun, spec: RobotSpec) -> Array:
    """The marker offset [m] (robot frame) one turn on the spot shows: least squares of
    ``truth - odometry`` (from the piece's true start) on ``R(theta) - R(theta_0)``."""
    odometry = piece.odometry(spec)
    turn = _turned(odometry[:, 2], float(odometry[0, 2]))
    design = turn.reshape(-1, 2)  # rows: x of each sample, then its y, interleaved
    error = (piece.truth[:, :2] - odometry[:, :2]).ravel()
    offset: Array = np.asarray(np.linalg.lstsq(design, error, rcond=None)[0], dtype=np.float64)
    return offset


def marker_offsets(runs: Sequence[TruthRun], spec: RobotSpec) -> dict[str, Array]:
    """Each data set's marker offset [m]: the mean of :func:`spin_offset` over its turns on
    the spot (motion pieces with at least half their intervals turning on the spot; sets
    without one are absent)."""
    found: dict[str, list[Array]] = {}
    for run in runs:
        for piece in run.motion_pieces():
            if np.mean(motion_classes(piece.ticks) == SPIN) >= 0.5:
                found.setdefault(run.data_set, []).append(spin_offset(piece, spec))
    return {name: np.mean(v, axis=0) for name, v in found.items()}


def yaw_offsets(runs: Sequence[TruthRun]) -> dict[str, float]:
    """Each data set's yaw offset [rad]: the mean over its straights (module docstring) of the
    direction of the truth's displacement in the truth's own frame, ``angle(sum d_k
    e^(-i theta_k))`` (``d_k`` the displacement of interval k as x + iy, ``theta_k`` the
    truth's heading mid-interval; reversed for a straight driven backwards). Sets without a
    straight are absent."""
    found: dict[str, list[float]] = {}
    for run in runs:
        for piece in run.motion_pieces():
            heading = np.unwrap(piece.truth[:, 2])
            if (
                np.mean(motion_classes(piece.ticks) == DRIVE) < 0.5
                or abs(heading[-1] - heading[0]) > STRAIGHT_TURN
            ):
                continue
            steps = np.diff(piece.truth[:, 0] + 1j * piece.truth[:, 1])
            along = complex(np.sum(steps * np.exp(-0.5j * (heading[1:] + heading[:-1]))))
            if abs(along) >= STRAIGHT_LENGTH:
                found.setdefault(run.data_set, []).append(
                    cmath.phase(along if along.real > 0 else -along)
                )
    return {name: float(np.mean(v)) for name, v in found.items()}


def _highpass(x: Array, window: int) -> Array:
    kernel = np.full(2 * window + 1, 1.0 / (2 * window + 1))
    padded = np.pad(x, ((window, window), (0, 0)), mode="edge")
    smooth = np.column_stack(
        [np.convolve(padded[:, j], kernel, mode="valid") for j in range(x.shape[1])]
    )
    out: Array = x - smooth
    return out


def _clock_regression(
    run: TruthRun, spec: RobotSpec, window: int, *, rate: bool
) -> tuple[Array, Array]:
    """Coefficients and standard errors (residuals taken as independent) of the high-passed
    position error ``truth - odometry`` regressed on the high-passed odometry velocity ``v``
    and, with ``rate``, on the high-passed ``(t - t_mid) v``."""
    odometry = run.odometry(spec)
    velocity = np.gradient(odometry[:, :2], run.times, axis=0)
    columns = [velocity]
    if rate:
        columns.append(velocity * (run.times - run.times.mean())[:, None])
    design = np.column_stack([_highpass(c, window).ravel() for c in columns])
    error = _highpass(run.truth[:, :2] - odometry[:, :2], window).ravel()
    normal = design.T @ design
    k = design.shape[1]
    if np.linalg.matrix_rank(normal) < k:
        return np.zeros(k), np.full(k, math.inf)
    coefficients = np.asarray(np.linalg.solve(normal, design.T @ error), dtype=np.float64)
    residual = error - design @ coefficients
    variance = float(residual @ residual) / (len(error) - k)
    se = np.asarray(np.sqrt(variance * np.diag(np.linalg.inv(normal))), dtype=np.float64)
    return coefficients, se


def clock_offset(
    run: TruthRun, spec: RobotSpec, *, window: int = CLOCK_WINDOW
) -> tuple[float, float]:
    """The run's clock offset ``d`` [s] (the truth at t is the true pose at ``t + d``) and
    its standard error (residuals taken as independent): the high-passed position error
    ``truth - odometry`` regressed on the high-passed odometry velocity."""
    (d,), (se,) = _clock_regression(run, spec, window, rate=False)
    return float(d), float(se)


def clock_drift(
    run: TruthRun, spec: RobotSpec, *, window: int = CLOCK_WINDOW
) -> tuple[float, float, float, float]:
    """The run's clock offset ``d`` [s] at its mid-time ``t_mid`` (the mean of its times), the
    clock rate ``r`` [s/s] and their standard errors: the truth at t is the true pose at
    ``t + d + r (t - t_mid)``. The regression of :func:`clock_offset` with the high-passed
    ``(t - t_mid) v`` as a second regressor: the rate shows in the steps of the error at the
    motion's starts, stops and turns, growing through the run, which no constant scale or
    heading error of the odometry makes (those accumulate smoothly and the high-pass removes
    them).

    Returns
    -------
    (d, r, se_d, se_r); infinite errors when the run does not move enough to tell them apart.
    """
    (d, r), (se_d, se_r) = _clock_regression(run, spec, window, rate=True)
    return float(d), float(r), float(se_d), float(se_r)


def jitter(runs: Sequence[TruthRun]) -> tuple[float, float]:
    """The truth's scatter about a standing robot: position [m] (per axis, pooled) and
    heading [rad] standard deviations over the stops of at least :data:`STILL_SAMPLES`
    intervals (their first two samples left out); (0, 0) without such a stop."""
    positions, headings = [], []
    for run in runs:
        still = np.flatnonzero(motion_classes(run.ticks) == STILL)
        for stop in np.split(still, np.flatnonzero(np.diff(still) > 1) + 1):
            if len(stop) >= STILL_SAMPLES:
                pose = run.truth[stop[2:] + 1]
                positions.append(pose[:, :2] - pose[:, :2].mean(axis=0))
                headings.append(pose[:, 2] - pose[:, 2].mean())
    if not positions:
        return 0.0, 0.0
    p, h = np.concatenate(positions), np.concatenate(headings)
    return float(np.sqrt(np.mean(p**2))), float(np.sqrt(np.mean(h**2)))


def estimate_truth_error(runs: Sequence[TruthRun], spec: RobotSpec) -> TruthError:
    """The truth's error model a new data set's runs have, estimated from ``runs`` with the
    calibrated ``spec`` (module docstring): the marker offset's mean and ``1 + 1/n`` times the
    covariance of the data sets' own offsets (0 with fewer than 2 sets showing one), the yaw
    offset's likewise (its standard deviation times ``sqrt(1 + 1/n)``), the clock
    offset's mean and standard deviation over the runs that determine it (0 with fewer than
    2), and the jitter in stops."""
    offsets = np.array(list(marker_offsets(runs, spec).values())).reshape(-1, 2)
    n = len(offsets)
    if n >= 2:
        mean, cov = offsets.mean(axis=0), np.cov(offsets.T) * (1 + 1 / n)
    else:
        mean, cov = np.zeros(2), np.zeros((2, 2))
    clocks = [d for d, se in (clock_offset(r, spec) for r in runs) if se <= CLOCK_SE_LIMIT]
    yaws = np.array(list(yaw_offsets(runs).values()))
    position_sd, heading_sd = jitter(runs)
    return TruthError(
        yaw_offset=float(np.mean(yaws)) if len(yaws) >= 2 else 0.0,
        yaw_sd=float(np.std(yaws, ddof=1) * math.sqrt(1 + 1 / len(yaws)))
        if len(yaws) >= 2
        else 0.0,
        marker_offset=(float(mean[0]), float(mean[1])),
        marker_covariance=((cov[0, 0], cov[0, 1]), (cov[1, 0], cov[1, 1])),
        clock_offset=float(np.mean(clocks)) if len(clocks) >= 2 else 0.0,
        clock_sd=float(np.std(clocks, ddof=1)) if len(clocks) >= 2 else 0.0,
        position_sd=position_sd,
        heading_sd=heading_sd,
    )


def retimed(run: TruthRun, offset: float, rate: float = 0.0) -> TruthRun:
    """``run`` with its truth moved onto the encoders' clock: the truth at ``t`` becomes the
    recorded truth at the ``q`` with ``q + offset + rate (q - t_mid) = t`` (``t_mid`` the mean
    of the run's times; :func:`clock_drift`), by linear interpolation, headings unwrapped,
    held at the ends. With ``rate`` 0 that is the recorded truth at ``t - offset``."""
    from dataclasses import replace

    t = run.times
    q = (t - offset + rate * t.mean()) / (1.0 + rate)
    truth = np.column_stack(
        [
            np.interp(q, t, run.truth[:, 0]),
            np.interp(q, t, run.truth[:, 1]),
            np.interp(q, t, np.unwrap(run.truth[:, 2])),
        ]
    )
    return replace(run, truth=truth)
