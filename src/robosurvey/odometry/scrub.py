"""Wheel scrub: an effective wheelbase that grows or shrinks with the share of turning.

A rigid differential drive turns by ``(d_r - d_l) / b`` (the paper's eq. 3). Real tyres have
a contact patch, not a point: on a tight turn they scrub sideways and the robot turns by less
or more than the rigid kinematics say. Measured on the OptiOdom robot (Sousa et al. 2022),
the heading gain (wheel diameter over effective wheelbase) is about 0.417 turning on the
spot, 0.413-0.415 on circles and 0.412-0.413 on free paths: the effective wheelbase depends
on how tightly the robot turns. This module models it with one constant ``scrub``::

    b_eff = b (1 + scrub u),    u = |d_r - d_l| / (|d_l| + |d_r|)

``u`` is 0 driving straight, ``b / 2R`` on an arc of radius R (R >= b/2) and 1 turning on the
spot. The axle-centre travel ``(d_l + d_r) / 2`` is unchanged; the model becomes ordinary
odometry on the travel pair with the same sum and the difference divided by
``1 + scrub u`` (:func:`scrubbed_travel`), so every integrator applies it alike.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["scrub_factor", "scrubbed_pair", "scrubbed_travel"]

Array = NDArray[np.float64]


def scrub_factor(travel_left: ArrayLike, travel_right: ArrayLike, scrub: float) -> Array:
    """``1 + scrub u`` of each interval (the effective over the nominal wheelbase)."""
    dl = np.asarray(travel_left, dtype=np.float64)
    dr = np.asarray(travel_right, dtype=np.float64)
    total = np.abs(dl) + np.abs(dr)
    share = np.zeros_like(total)
    np.divide(np.abs(dr - dl), total, out=share, where=total > 0)
    factor: Array = 1.0 + scrub * share
    return factor


def scrubbed_travel(
    travel_left: ArrayLike, travel_right: ArrayLike, scrub: float
) -> tuple[Array, Array]:
    """The wheel travel pair a rigid robot of wheelbase b would need to move as the scrubbing
    one does: the same sum, the difference divided by ``1 + scrub u`` [m].

    >>> [round(float(v[0]), 6) for v in scrubbed_travel([-0.01], [0.01], 0.25)]  # on the spot
    [-0.008, 0.008]
    """
    dl = np.asarray(travel_left, dtype=np.float64)
    dr = np.asarray(travel_right, dtype=np.float64)
    half_sum = 0.5 * (dl + dr)
    half_diff = 0.5 * (dr - dl) / scrub_factor(dl, dr, scrub)
    return half_sum - half_diff, half_sum + half_diff


def scrubbed_pair(travel_left: float, travel_right: float, scrub: float) -> tuple[float, float]:
    """:func:`scrubbed_travel` of one interval, with the same floating-point operations (the
    streaming odometry's form)."""
    total = abs(travel_left) + abs(travel_right)
    share = abs(travel_right - travel_left) / total if total > 0 else 0.0
    half_sum = 0.5 * (travel_left + travel_right)
    half_diff = 0.5 * (travel_right - travel_left) / (1.0 + scrub * share)
    return half_sum - half_diff, half_sum + half_diff
