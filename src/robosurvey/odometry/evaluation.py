"""Trajectory errors against ground truth: APE, RPE and the final-position error.

The measures are those of evo (Grupp 2017, github.com/MichaelGrupp/evo), the tool the
odometry and SLAM community uses, restricted to the plane:

``ape``
    Absolute pose error, translation part, as ``evo_ape --align``: the estimated positions
    are moved by the rigid motion that best fits them to the reference in the least-squares
    sense (Umeyama 1991, "Least-squares estimation of transformation parameters between two
    point patterns", IEEE PAMI 13(4), without scale), then the RMS of the distances [m].
``rpe``
    Relative pose error, translation part, as ``evo_rpe`` with ``delta`` frames and
    consecutive pairs: for the poses i = 0, delta, 2 delta, ..., the translation of
    ``(Q_i^-1 Q_j)^-1 (P_i^-1 P_j)`` between consecutive ones, RMS [m]. No alignment is
    needed: relative motions do not depend on the frame.
``final``
    Distance between the estimated and the true end position, the estimate started at the
    true start pose [m] (UMBmark's return error for a closed path).

``tests/`` checks the first two against evo itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import InputError

__all__ = [
    "TrajectoryErrors",
    "ape",
    "check_delta",
    "final_position_error",
    "rpe",
    "trajectory_errors",
    "umeyama",
]

Array = NDArray[np.float64]


def _check_pair(estimate: Array, reference: Array) -> tuple[Array, Array]:
    est = np.asarray(estimate, dtype=np.float64)
    ref = np.asarray(reference, dtype=np.float64)
    if est.ndim != 2 or est.shape[1] not in (2, 3) or est.shape != ref.shape:
        raise InputError(
            f"trajectories must be two (N, 3) pose arrays of one length, got shapes {est.shape} "
            f"and {ref.shape}"
        )
    if len(est) < 2:
        raise InputError(f"a trajectory needs at least 2 poses, got {len(est)}")
    for name, poses in (("estimate", est), ("reference", ref)):
        finite = np.isfinite(poses).all(axis=1)
        if not finite.all():  # NaN gave "SVD did not converge", or a NaN error
            k = int(np.flatnonzero(~finite)[0])
            raise InputError(f"the {name}'s pose {k} is not finite: {poses[k].tolist()}")
    return est, ref


def umeyama(source: Array, target: Array) -> tuple[Array, Array]:
    """The rotation ``R`` (2, 2) and translation ``t`` (2,) minimising
    ``sum |target_i - (R source_i + t)|^2`` over ``(N, 2)`` points (Umeyama 1991, no scale).

    >>> r, t = umeyama(np.array([[0.0, 0], [1, 0], [0, 1]]), np.array([[1.0, 1], [1, 2], [0, 1]]))
    >>> (np.round(r, 12) + 0.0).tolist(), (np.round(t, 12) + 0.0).tolist()
    ([[0.0, -1.0], [1.0, 0.0]], [1.0, 1.0])
    """
    mean_s, mean_t = source.mean(axis=0), target.mean(axis=0)
    covariance = (target - mean_t).T @ (source - mean_s) / len(source)
    u, _, vt = np.linalg.svd(covariance)
    sign = np.diag([1.0, float(np.sign(np.linalg.det(u) * np.linalg.det(vt))) or 1.0])
    rotation: Array = u @ sign @ vt
    translation: Array = mean_t - rotation @ mean_s
    return rotation, translation


def ape(estimate: Array, reference: Array) -> float:
    """APE [m]: RMS position error after the best rigid alignment (``evo_ape --align``).

    ``estimate`` and ``reference`` are ``(N, 3)`` poses (x, y, theta) at the same instants.
    """
    est, ref = _check_pair(estimate, reference)
    rotation, translation = umeyama(est[:, :2], ref[:, :2])
    aligned = est[:, :2] @ rotation.T + translation
    return float(np.sqrt(np.mean(np.sum((aligned - ref[:, :2]) ** 2, axis=1))))


def _relative(poses: Array, i: NDArray[np.int64], j: NDArray[np.int64]) -> tuple[Array, Array]:
    """Translation (M, 2) and rotation angle (M,) of ``P_i^-1 P_j`` for index pairs."""
    d = poses[j, :2] - poses[i, :2]
    c, s = np.cos(poses[i, 2]), np.sin(poses[i, 2])
    local = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
    return local, poses[j, 2] - poses[i, 2]


def check_delta(delta: int, poses: int, what: str = "the trajectory") -> None:
    """The one rule for an RPE pair distance: a positive whole number of frames shorter than
    ``what`` (``poses`` poses long), so that at least one pair exists. It is never shortened to
    fit: an RPE over fewer frames than asked for would be a different measure under the same
    name.

    Raises
    ------
    InputError
        ``delta`` is not a positive integer, or not less than ``poses``.
    """
    if isinstance(delta, bool) or not isinstance(delta, (int, np.integer)) or delta < 1:
        raise InputError(f"delta must be a positive whole number of frames, got {delta!r}")
    if delta >= poses:
        raise InputError(
            f"delta {delta} frames is as long as {what} or longer ({poses} poses); give at "
            f"most {poses - 1}"
        )


def rpe(estimate: Array, reference: Array, delta: int = 20) -> float:
    """RPE [m]: RMS translation of the relative pose errors over ``delta`` frames, consecutive
    pairs (``evo_rpe --delta delta --delta_unit f``); ``delta`` must be less than the number of
    poses (:func:`check_delta`)."""
    est, ref = _check_pair(estimate, reference)
    check_delta(delta, len(est))
    ids = np.arange(0, len(est), int(delta))
    i, j = ids[:-1], ids[1:]
    t_ref, a_ref = _relative(ref, i, j)
    t_est, _ = _relative(est, i, j)
    # translation of Q_rel^-1 P_rel: R(-a_ref) (t_est - t_ref)
    d = t_est - t_ref
    c, s = np.cos(a_ref), np.sin(a_ref)
    err = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
    return float(np.sqrt(np.mean(np.sum(err**2, axis=1))))


def final_position_error(estimate: Array, reference: Array) -> float:
    """Distance between the end positions [m], no alignment."""
    est, ref = _check_pair(estimate, reference)
    return float(math.hypot(*(est[-1, :2] - ref[-1, :2])))


@dataclass(frozen=True, slots=True, kw_only=True)
class TrajectoryErrors:
    """APE, RPE (over ``delta`` frames) and final-position error of one trajectory [m]."""

    ape: float
    rpe: float
    final: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping."""
        return {"ape_m": self.ape, "rpe_m": self.rpe, "final_m": self.final}


def trajectory_errors(estimate: Array, reference: Array, *, delta: int = 20) -> TrajectoryErrors:
    """All three measures of :mod:`this module <robosurvey.odometry.evaluation>`.

    ``delta`` must be less than the number of poses (:func:`check_delta`; it was shortened to
    fit before, silently).
    """
    est, ref = _check_pair(estimate, reference)
    return TrajectoryErrors(
        ape=ape(est, ref),
        rpe=rpe(est, ref, delta),
        final=final_position_error(est, ref),
    )
