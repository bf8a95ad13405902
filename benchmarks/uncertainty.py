"""Odometry with its covariance against the plain batch odometry of the same counts.

Target (issue 11): propagating the pose covariance costs at most 2x the plain batch odometry
(``integrate_with_covariance`` against ``integrate``: the midpoint method of both, the same
counts, 10,000,000 intervals, best and median of 5 interleaved runs).
Both run on one thread: CPU time, steadier than wall time on the shared machine.

The calibration's own error (the systematic term J C J^T, ``parameter_covariance``) is off by
default and then the propagator is exactly the one above (no other code runs); its cost when
on is the second row: the covariance with the systematic term against the covariance without.

Two more rows show what no numpy propagator can avoid, each against the plain odometry: the
output alone (a new (6, N + 1) float64 array, 480 MB for 10M intervals, written once: the
kernel's first touch of its pages and the writes), and the three complex running sums of
every block alone (the six numbers per interval, ``np.cumsum`` over blocks of 8192). The
covariance's ratio cannot fall below 1 plus theirs before a single other pass is made.

Run: ``.venv/bin/python benchmarks/uncertainty.py``
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from _bench import Row, Target, main, timed
from robosurvey.odometry.methods import integrate
from robosurvey.odometry.uncertainty import integrate_with_covariance
from robosurvey.robot import robot_from_toml

INTERVALS = 10_000_000
_SD = np.array([0.004, 0.004, 0.007])
PARAMETERS = np.array([[1.0, 0.99, 0.65], [0.99, 1.0, 0.6], [0.65, 0.6, 1.0]]) * np.outer(_SD, _SD)
"""Relative errors' covariance of the left wheel, right wheel and wheelbase, of the size the
report estimates for the OptiOdom robot."""
SPEC = robot_from_toml(
    'width = "20cm"\nwheel_diameter = "84mm"\npulses_per_revolution = 2796.8\n'
    'speed = "40rpm"\ninterval = "50ms"\nencoder = "quadrature"\nwheel_noise = "1e-5m"\n'
)


BLOCK = 8192
"""Intervals per block of the integrator and the propagator (`odometry.methods._CHUNK`)."""


def written_output() -> None:
    """The covariance's (6, N + 1) output alone: allocated and written once."""
    np.empty((6, INTERVALS + 1)).fill(1.0)


def running_sums(sums: NDArray[np.complex128]) -> None:
    """The propagator's three complex running sums over every block, alone."""
    for _ in range(-(-INTERVALS // BLOCK)):
        for row in sums:
            np.cumsum(row, out=row)


def rows() -> list[Row]:
    rng = np.random.default_rng(1)
    left, right = rng.integers(-5, 60, INTERVALS), rng.integers(-5, 60, INTERVALS)
    return [
        timed(
            f"odometry with covariance, {INTERVALS / 1e6:g}M intervals (CPU time)",
            lambda: integrate_with_covariance(left, right, SPEC),
            "plain batch odometry (midpoint) of the same counts",
            lambda: integrate(left, right, SPEC),
            targets=(Target(on="ratio", at_most=2.0),),
            clock="cpu",
            note=(
                "includes the first touch of the 480 MB output, 0.09 s when the kernel has "
                "free huge pages and up to about 1 s when it must compact memory first: the "
                "output-alone row of the same run shows which"
            ),
        ),
        timed(
            f"with the calibration's error (systematic term), {INTERVALS / 1e6:g}M intervals",
            lambda: integrate_with_covariance(left, right, SPEC, parameter_covariance=PARAMETERS),
            "odometry with covariance, wheel noise only",
            lambda: integrate_with_covariance(left, right, SPEC),
            clock="cpu",
        ),
        timed(
            f"the covariance's output alone, {INTERVALS / 1e6:g}M x 6 float64 written once",
            written_output,
            "plain batch odometry (midpoint) of the same counts",
            lambda: integrate(left, right, SPEC),
            clock="cpu",
        ),
        timed(
            f"the propagator's 3 complex running sums alone, blocks of {BLOCK}",
            lambda: running_sums(np.zeros((3, BLOCK), np.complex128)),
            "plain batch odometry (midpoint) of the same counts",
            lambda: integrate(left, right, SPEC),
            clock="cpu",
        ),
    ]


if __name__ == "__main__":
    main(rows)
