"""Odometry calibration from runs with known start and end poses, by least squares.

Antonelli, Chiaverini & Fusco (2005), "A calibration method for odometry of mobile robots
based on the least-squares technique: theory and experimental validation", IEEE Trans.
Robotics 21(5):994-1004. The differential-drive odometry is linear in its parameters once
split in two steps:

1. The heading change of a run is ``sum(r_R dphi_R - r_L dphi_L) / b``, linear in
   ``c = (r_R / b, r_L / b)``: one equation per run, solved for c by least squares.
2. With the headings that c gives, the position change is
   ``sum((r_R dphi_R + r_L dphi_L) / 2 k (cos q, sin q))`` (``q`` the mid-interval heading,
   ``k = sin(dtheta/2) / (dtheta/2)`` the chord of a constant-curvature interval): two
   equations per run.

Antonelli et al. solve step 2 for ``r_R`` and ``r_L`` freely and fit ``b`` to ``r = b c``
afterwards. This project imposes ``r = b c`` in step 2, which leaves one unknown there, the
wheelbase b (the scale), because the ratio ``r_R / r_L = c_R / c_L`` is already fixed by step
1: on paths that return near their start, such as UMBmark squares, the free pair is
ill-conditioned (the real runs of the tests give E_d = 1.96 that way) while b is well
determined. Step 2 also estimates the offset of the truth's reference point from the axle
centre (a motion-capture marker), which rotates with the robot and enters linearly.

Any runs will do, as long as together they turn both ways and travel some distance: a
square that returns to its start constrains the radii only through its small closing error,
so open paths (lines, arcs, L-shapes) determine them better. ``dphi`` are wheel rotations
from the encoder ticks.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import InputError
from robosurvey.odometry.runs import TruthRun
from robosurvey.robot import RobotSpec

__all__ = ["LsqCalibration", "calibrate_lsq"]


@dataclass(frozen=True, slots=True, kw_only=True)
class LsqCalibration:
    """Estimated wheel radii (left, right) [m], wheelbase [m] and corrected spec.

    ``marker_offset`` is the estimated position of the truth's reference point in the robot
    frame (x forward, y left) relative to the axle centre [m]; zero when not estimated.
    ``marker_offset_std`` its standard errors [m] from the position residuals (also when the
    offset was not kept: then they say why), ``offset_kept`` whether it is in the solution.
    """

    wheel_radii: tuple[float, float]
    wheelbase: float
    corrected: RobotSpec
    marker_offset: tuple[float, float]
    heading_residuals: NDArray[np.float64]
    position_residuals: NDArray[np.float64]
    marker_offset_std: tuple[float, float] = (math.inf, math.inf)
    offset_kept: bool = False

    def to_dict(self, nominal: RobotSpec) -> dict[str, Any]:
        """JSON-ready mapping; multipliers relative to ``nominal``."""
        return {
            "wheel_radii_m": list(self.wheel_radii),
            "wheel_diameters_m": [2 * r for r in self.wheel_radii],
            "wheelbase_m": self.wheelbase,
            "marker_offset_m": list(self.marker_offset),
            "marker_offset_std_m": [
                v if math.isfinite(v) else None for v in self.marker_offset_std
            ],
            "marker_offset_kept": self.offset_kept,
            "ed": self.wheel_radii[1] / self.wheel_radii[0],
            "eb": self.wheelbase / nominal.wheel_separation,
            "ros": self.corrected.ros_multipliers(nominal),
            "heading_rms_rad": float(np.sqrt(np.mean(self.heading_residuals**2))),
            "position_rms_m": float(np.sqrt(np.mean(self.position_residuals**2))),
        }


OFFSET_SIGNIFICANCE = 3.0
"""The marker offset is kept (``offset=None``) only where it exceeds this many standard errors
on at least one axis: below that the runs do not tell it from the noise."""


def calibrate_lsq(
    runs: Sequence[TruthRun], spec: RobotSpec, *, offset: bool | None = None
) -> LsqCalibration:
    """Least-squares wheel radii and wheelbase from runs with known start and end poses.

    Parameters
    ----------
    runs
        At least two runs with true start and end poses, that together turn both ways (or
        drive different curvatures). Single-channel ticks are signed by their directions.
    spec
        The robot; its encoder gives the wheel rotation per tick, and its nominal wheel
        diameter the scale of the corrected multipliers.
    offset
        Also estimate where the truth's reference point lies on the robot (a motion-capture
        marker is rarely on the axle centre). It enters the position equations linearly and
        shows only in runs whose net turn is not a whole number of turns (not in whole
        squares). ``None`` (default): estimate it, and keep it only when it exceeds
        :data:`OFFSET_SIGNIFICANCE` standard errors; ``True``: keep it whenever it can be
        estimated; ``False``: never. On the OptiOdom data, whose truth is already referred to
        the axle centre (within about 1.5 mm, measured on turns on the spot), an offset fitted
        freely to pieces cut in the middle of motion came out at 2-9 mm: the clocks of truth
        and encoders differ by up to about a cycle, and that shows as an offset.

    Raises
    ------
    InputError
        Fewer than two runs, or runs that do not determine the parameters.
    """
    if len(runs) < 2:
        raise InputError(f"least-squares calibration needs at least 2 runs, got {len(runs)}")
    per_tick = 2 * math.pi / spec.pulses_per_revolution  # wheel rotation per tick [rad]
    rotations = [
        np.asarray(run.ticks, dtype=np.float64)
        * per_tick
        * (1.0 if run.directions is None else run.directions)
        for run in runs
    ]
    # step 1: heading changes, linear in (r_R / b, r_L / b)
    a1 = np.array([[rot[:, 1].sum(), -rot[:, 0].sum()] for rot in rotations])
    z1 = np.array([run.heading_change for run in runs])
    c, *_ = np.linalg.lstsq(a1, z1, rcond=None)
    if np.linalg.matrix_rank(a1) < 2:
        raise InputError("the runs do not separate the two wheels: use runs turning both ways")
    c_right, c_left = float(c[0]), float(c[1])
    # step 2: positions. With r = b c, the displacement along the headings of step 1 is
    # linear in the wheelbase b; the offset o of the truth's reference point from the axle
    # centre (a motion-capture marker) enters as (R(theta_end) - R(theta_start)) o.
    rows, targets = [], []
    for run, rot in zip(runs, rotations, strict=True):
        dtheta = c_right * rot[:, 1] - c_left * rot[:, 0]
        theta = run.start[2] + np.concatenate([[0.0], np.cumsum(dtheta)[:-1]])
        half = 0.5 * dtheta
        chord = np.ones_like(half)  # chord / arc of each interval (constant curvature)
        np.divide(np.sin(half), half, out=chord, where=half != 0)
        q = theta + half
        travel = 0.5 * (c_right * rot[:, 1] + c_left * rot[:, 0]) * chord  # D / b per interval
        rotate = _rotation(run.end[2]) - _rotation(run.start[2])
        for trig, axis in ((np.cos(q), 0), (np.sin(q), 1)):
            rows.append([np.dot(travel, trig), *rotate[axis]])
            targets.append(run.end[axis] - run.start[axis])
    a2, z2 = np.array(rows), np.array(targets)
    # the offset shows only in runs whose net turn is not a whole number of turns
    net_turns = np.array(
        [abs(math.remainder(run.end[2] - run.start[2], 2 * math.pi)) for run in runs]
    )
    estimable = offset is not False and int(np.sum(net_turns > 0.5)) >= 2
    std: tuple[float, float] = (math.inf, math.inf)
    keep = False
    if estimable:
        full, *_ = np.linalg.lstsq(a2, z2, rcond=None)
        dof = max(len(z2) - 3, 1)
        sigma2 = float(np.sum((a2 @ full - z2) ** 2)) / dof
        cov = sigma2 * np.linalg.pinv(a2.T @ a2)
        std = (float(np.sqrt(cov[1, 1])), float(np.sqrt(cov[2, 2])))
        keep = offset is True or bool(
            np.any(np.abs(full[1:]) > OFFSET_SIGNIFICANCE * np.array(std))
        )
    columns = 3 if keep else 1
    solution, *_ = np.linalg.lstsq(a2[:, :columns], z2, rcond=None)
    wheelbase = float(solution[0])
    marker = (float(solution[1]), float(solution[2])) if keep else (0.0, 0.0)
    r_right, r_left = wheelbase * c_right, wheelbase * c_left
    if not (wheelbase > 0 and c_right > 0 and c_left > 0):
        raise InputError(
            "least squares gave non-physical parameters: the runs do not determine them"
        )
    nominal_radius = spec.wheel_diameter / 2
    corrected = replace(
        spec,
        left_scale=r_left / nominal_radius,
        right_scale=r_right / nominal_radius,
        wheel_separation=wheelbase,
        name=f"{spec.name} (LSQ-calibrated)",
    )
    return LsqCalibration(
        wheel_radii=(r_left, r_right),
        wheelbase=wheelbase,
        corrected=corrected,
        marker_offset=marker,
        heading_residuals=a1 @ c - z1,
        position_residuals=a2[:, :columns] @ solution - z2,
        marker_offset_std=std,
        offset_kept=keep,
    )


def _rotation(theta: float) -> NDArray[np.float64]:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])
