"""Odometry with its uncertainty: the pose covariance propagated beside the pose.

Wheel error model (Chong & Kleeman 1997, "Accurate odometry and error modelling for a mobile
robot", ICRA): in each interval the travel of each wheel is off by an independent zero-mean
error whose variance grows with that wheel's travel, ``var(d_l) = k |d_l|``,
``var(d_r) = k |d_r|``, with ``k`` = :attr:`RobotSpec.wheel_noise` [m]. Linearising the
interval's motion (midpoint form: ``D = (d_l + d_r) / 2``, ``dtheta = (d_r - d_l) / b``,
``q = theta + dtheta / 2``) gives ``e(k+1) = F(k) e(k) + G(k) n(k)`` for the pose error e,
with ``F = [[1, 0, -dy], [0, 1, dx], [0, 0, 1]]`` and G the Jacobian with respect to the two
wheel travels, so ``P(k+1) = F P(k) F^T + G Q G^T`` (:class:`CovarianceOdometry`, one interval
at a time).

Batch form. The product ``F(N-1) ... F(k+1)`` is ``[[1, 0, -(y_N - y_k+1)], [0, 1,
x_N - x_k+1], [0, 0, 1]]``: it depends only on the positions. So ``P(N) = sum_k A(N, k) M(k)
A(N, k)^T`` with ``M = G Q G^T`` expands into cumulative sums of ``M``'s entries weighted by
1, x, y, x^2, y^2 and xy of the interval ends, combined with the current x_N and y_N
(:func:`pose_covariances`): a few vectorised passes, no loop, for every pose at once. The
positions are taken relative to the start, and the two forms agree to rounding (tested).

The constant ``k`` is estimated from repeated runs with ground truth by
:func:`estimate_wheel_noise`; :func:`ellipse` and :func:`nees` turn a covariance into the 95 %
ellipse and the normalised estimation error squared.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robosurvey.errors import InputError
from robosurvey.odometry.methods import integrate, wheel_travel
from robosurvey.odometry.runs import TruthRun
from robosurvey.odometry.streaming import Odometry
from robosurvey.robot import RobotSpec

__all__ = [
    "CHI2_2D_95",
    "CovarianceOdometry",
    "Ellipse",
    "ellipse",
    "estimate_wheel_noise",
    "integrate_with_covariance",
    "nees",
    "pose_covariances",
]

Array = NDArray[np.float64]

CHI2_2D_95: Final = -2.0 * math.log(0.05)
"""The 95 % quantile of chi-square with 2 degrees of freedom (5.991): a 2-D Gaussian error
lies inside the ellipse ``e^T P^-1 e <= CHI2_2D_95`` with probability 0.95."""


def _interval_noise(
    poses: Array, dl: Array, dr: Array, separation: float, k: float
) -> tuple[Array, ...]:
    """Entries xx, yy, xy, xt, yt, tt of ``M = G Q G^T`` for each interval."""
    theta = poses[:, 2]
    q = 0.5 * (theta[:-1] + theta[1:])
    c, s = np.cos(q), np.sin(q)
    var_l, var_r = k * np.abs(dl), k * np.abs(dr)
    lateral = 0.25 * (dl + dr) / separation  # D / (2 b)
    # G's columns: g_l = (c/2 + lateral s, s/2 - lateral c, -1/b), g_r = (c/2 - lateral s,
    # s/2 + lateral c, 1/b)
    lx, ly = 0.5 * c + lateral * s, 0.5 * s - lateral * c
    rx, ry = 0.5 * c - lateral * s, 0.5 * s + lateral * c
    inv_b = 1.0 / separation
    return (
        var_l * lx * lx + var_r * rx * rx,
        var_l * ly * ly + var_r * ry * ry,
        var_l * lx * ly + var_r * rx * ry,
        (var_r * rx - var_l * lx) * inv_b,
        (var_r * ry - var_l * ly) * inv_b,
        (var_l + var_r) * inv_b * inv_b,
    )


def pose_covariances(
    poses: ArrayLike,
    travel_left: ArrayLike,
    travel_right: ArrayLike,
    separation: float,
    wheel_noise: float,
    *,
    initial: ArrayLike | None = None,
) -> Array:
    """``(N + 1, 3, 3)`` covariances of the ``(N + 1, 3)`` odometry ``poses`` [m, rad].

    Parameters
    ----------
    poses
        The odometry's poses (x, y, theta), the start first.
    travel_left, travel_right
        ``(N,)`` wheel travel of each interval [m].
    separation
        Wheelbase b [m].
    wheel_noise
        Chong and Kleeman's k [m]: each wheel's travel variance per metre travelled.
    initial
        ``(3, 3)`` covariance of the start pose (default 0).
    """
    p = np.asarray(poses, dtype=np.float64)
    dl = np.asarray(travel_left, dtype=np.float64)
    dr = np.asarray(travel_right, dtype=np.float64)
    n = len(dl)
    if p.shape != (n + 1, 3) or dr.shape != (n,):
        raise InputError(
            f"poses must be (N + 1, 3) for (N,) wheel travels, got {p.shape}, {dl.shape}, "
            f"{dr.shape}"
        )
    if not (math.isfinite(wheel_noise) and wheel_noise >= 0):
        raise InputError(f"wheel_noise must be a finite length >= 0, got {wheel_noise!r}")
    out = np.empty((n + 1, 3, 3))
    out[0] = 0.0
    x_all, y_all = p[:, 0] - p[0, 0], p[:, 1] - p[0, 1]
    carry = np.zeros(15)  # the running sums, carried from block to block
    for lo in range(0, n, _BLOCK):
        hi = min(n, lo + _BLOCK)
        carry = _block(
            out[lo + 1 : hi + 1],
            p[lo : hi + 1],
            x_all[lo + 1 : hi + 1],
            y_all[lo + 1 : hi + 1],
            dl[lo:hi],
            dr[lo:hi],
            separation,
            wheel_noise,
            carry,
        )
    if initial is not None:
        p0 = np.asarray(initial, dtype=np.float64)
        if p0.shape != (3, 3):
            raise InputError(f"initial covariance must be (3, 3), got {p0.shape}")
        jac = np.zeros((n + 1, 3, 3))
        jac[:, 0, 0] = jac[:, 1, 1] = jac[:, 2, 2] = 1.0
        jac[:, 0, 2], jac[:, 1, 2] = -y_all, x_all
        out += jac @ p0 @ jac.transpose(0, 2, 1)
    return out


_BLOCK: Final = 1 << 13  # intervals per block: every intermediate stays in cache


def _block(
    out: Array,
    poses: Array,
    x: Array,
    y: Array,
    dl: Array,
    dr: Array,
    separation: float,
    k: float,
    carry: Array,
) -> Array:
    """Covariances of the poses ending one block of intervals, into ``out`` (B, 3, 3); ``x``,
    ``y`` the block's interval ends relative to the start; ``carry`` the 15 running sums
    before the block. Returns the sums after it."""
    mxx, myy, mxy, mxt, myt, mtt = _interval_noise(poses, dl, dr, separation, k)
    terms = np.cumsum(
        np.stack(
            [
                mtt,
                mxt,
                myt,
                y * mtt,
                x * mtt,  # 0-4
                mxx,
                y * mxt,
                y * y * mtt,  # 5-7
                myy,
                x * myt,
                x * x * mtt,  # 8-10
                mxy,
                y * myt,
                x * mxt,
                x * y * mtt,  # 11-14
            ]
        ),
        axis=1,
    )
    terms += carry[:, None]
    s_tt, s_xt, s_yt, s_y_tt, s_x_tt = terms[:5]
    out[:, 2, 2] = s_tt
    out[:, 0, 2] = out[:, 2, 0] = s_xt + s_y_tt - y * s_tt
    out[:, 1, 2] = out[:, 2, 1] = s_yt - s_x_tt + x * s_tt
    out[:, 0, 0] = (
        terms[5] + 2 * terms[6] - 2 * y * s_xt + terms[7] - 2 * y * s_y_tt + y * y * s_tt
    )
    out[:, 1, 1] = (
        terms[8] - 2 * terms[9] + 2 * x * s_yt + terms[10] - 2 * x * s_x_tt + x * x * s_tt
    )
    out[:, 0, 1] = out[:, 1, 0] = (
        terms[11]
        + terms[12]
        - y * s_yt
        + x * s_xt
        - terms[13]
        + x * s_y_tt
        - terms[14]
        - x * y * s_tt
        + y * s_x_tt
    )
    last: Array = terms[:, -1].copy()
    return last


def integrate_with_covariance(
    counts_left: ArrayLike,
    counts_right: ArrayLike,
    spec: RobotSpec,
    *,
    method: str = "midpoint",
    directions: ArrayLike | None = None,
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    wheel_noise: float | None = None,
) -> tuple[Array, Array]:
    """Poses ``(N + 1, 3)`` (as :func:`~robosurvey.odometry.methods.integrate`) and their
    covariances ``(N + 1, 3, 3)``, with ``wheel_noise`` (default the spec's)."""
    poses = integrate(
        counts_left, counts_right, spec, method=method, directions=directions, pose=pose
    )
    dl, dr = wheel_travel(counts_left, counts_right, spec, directions=directions)
    k = spec.wheel_noise if wheel_noise is None else wheel_noise
    return poses, pose_covariances(poses, dl, dr, spec.wheel_separation, k)


class CovarianceOdometry:
    """Streaming odometry with its covariance: ``update`` returns the pose and its (3, 3)
    covariance, equal to :func:`integrate_with_covariance` to rounding."""

    __slots__ = ("_odometry", "covariance", "wheel_noise")

    def __init__(
        self,
        spec: RobotSpec,
        *,
        method: str = "midpoint",
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        wheel_noise: float | None = None,
    ):
        self._odometry = Odometry(spec, method=method, pose=pose)
        self.wheel_noise = spec.wheel_noise if wheel_noise is None else wheel_noise
        self.covariance = np.zeros((3, 3))

    @property
    def pose(self) -> tuple[float, float, float]:
        """The current pose."""
        return self._odometry.pose

    def update(
        self, p_left: int, p_right: int, *, directions: tuple[int, int] = (1, 1)
    ) -> tuple[tuple[float, float, float], Array]:
        """Add one interval's counts; the new pose and covariance."""
        before = self._odometry.pose
        after = self._odometry.update(p_left, p_right, directions=directions)
        spec = self._odometry.spec
        per_left, per_right = spec.meters_per_pulse
        sign = (1, 1) if spec.encoder == "quadrature" else directions
        dl, dr = p_left * per_left * sign[0], p_right * per_right * sign[1]
        pair = np.array([before, after])
        m = _interval_noise(
            pair, np.array([dl]), np.array([dr]), spec.wheel_separation, self.wheel_noise
        )
        mxx, myy, mxy, mxt, myt, mtt = (float(v[0]) for v in m)
        f = np.array(
            [
                [1.0, 0.0, -(after[1] - before[1])],
                [0.0, 1.0, after[0] - before[0]],
                [0.0, 0.0, 1.0],
            ]
        )
        noise = np.array([[mxx, mxy, mxt], [mxy, myy, myt], [mxt, myt, mtt]])
        self.covariance = f @ self.covariance @ f.T + noise
        return after, self.covariance


@dataclass(frozen=True, slots=True, kw_only=True)
class Ellipse:
    """A confidence ellipse of a position: semi-axes [m] and the major axis' angle [rad]."""

    major: float
    minor: float
    angle: float


def ellipse(covariance: ArrayLike, probability: float = 0.95) -> Ellipse:
    """The ellipse holding a 2-D Gaussian position error with ``probability``, from the
    position block of a (2, 2) or (3, 3) covariance."""
    if not 0 < probability < 1:
        raise InputError(f"probability must be in (0, 1), got {probability!r}")
    block = np.asarray(covariance, dtype=np.float64)[:2, :2]
    values, vectors = np.linalg.eigh(block)
    scale = -2.0 * math.log(1.0 - probability)
    major_vector = vectors[:, 1]
    return Ellipse(
        major=math.sqrt(max(values[1], 0.0) * scale),
        minor=math.sqrt(max(values[0], 0.0) * scale),
        angle=math.atan2(major_vector[1], major_vector[0]),
    )


def nees(errors: ArrayLike, covariances: ArrayLike) -> Array:
    """``e^T P^-1 e`` of ``(M, 2)`` position errors and ``(M, 2, 2)`` (or (M, 3, 3))
    covariances: chi-square with 2 degrees of freedom when the covariance is right."""
    e = np.asarray(errors, dtype=np.float64)
    p = np.asarray(covariances, dtype=np.float64)[:, :2, :2]
    solved = np.linalg.solve(p, e[..., None])[..., 0]
    out: Array = np.sum(e * solved, axis=1)
    return out


def estimate_wheel_noise(
    runs: Sequence[TruthRun], spec: RobotSpec, *, method: str = "midpoint"
) -> float:
    """Chong and Kleeman's k [m] from repeated runs with ground truth.

    Runs of one data set repeat one path; their end-position errors (truth minus odometry,
    from the true start) scatter about the set's mean, which is the systematic part left by
    the spec's calibration. With ``P_i`` the covariance each run's odometry predicts for
    k = 1, the scatter is estimated by moments: ``k = sum |r_i|^2 / sum (1 - 1/n) tr P_i``,
    ``r_i`` a run's error minus its set's mean, n the set's run count. Sets of one run carry
    no scatter and are skipped.

    Raises
    ------
    InputError
        No data set with at least two runs.
    """
    by_set: dict[str, list[TruthRun]] = {}
    for run in runs:
        by_set.setdefault(run.data_set or run.name, []).append(run)
    scatter, predicted = 0.0, 0.0
    for group in by_set.values():
        if len(group) < 2:
            continue
        errors, traces = [], []
        for run in group:
            poses, cov = integrate_with_covariance(
                run.ticks[:, 0],
                run.ticks[:, 1],
                spec,
                method=method,
                directions=run.directions,
                pose=(float(run.start[0]), float(run.start[1]), float(run.start[2])),
                wheel_noise=1.0,
            )
            errors.append(run.end[:2] - poses[-1, :2])
            traces.append(float(np.trace(cov[-1, :2, :2])))
        residuals = np.array(errors) - np.mean(errors, axis=0)
        scatter += float(np.sum(residuals**2))
        predicted += (1 - 1 / len(group)) * sum(traces)
    if predicted == 0:
        raise InputError("estimating the wheel noise needs a data set of at least 2 runs")
    return scatter / predicted
