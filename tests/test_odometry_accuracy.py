"""Integer headings against the integrator before them and against exact arithmetic.

The integrator before integer headings (commit f1119a0) turned a unit complex heading by each
interval's half rotation. :func:`rotation_product` is that integrator written as a plain
loop; it reproduces the SHA-256 of its poses stored in tests/data/odometry_bits.json, so it
is the integrator it stands for. The integer-heading integrator must agree with it to a few
picometres and be closer than it to the exact odometry (mpmath, 30 digits, of the same
float64 robot parameters) in every case tried.
"""

import dataclasses
import hashlib
import json
import math
from fractions import Fraction
from pathlib import Path

import mpmath
import numpy as np
import pytest

from robosurvey.odometry.methods import METHODS, integrate
from robosurvey.robot import PAPER_ROBOT

QUAD = dataclasses.replace(PAPER_ROBOT, encoder="quadrature")
CALIBRATED = dataclasses.replace(QUAD, left_scale=1.01, right_scale=0.995)
GOLDEN = json.loads((Path(__file__).parent / "data" / "odometry_bits.json").read_text())
START = (0.5, -0.25, 1.0)


def rotation_product(left, right, spec, method, pose):
    """The previous integrator: heading z = e^(i theta) turned by h = e^(i dtheta / 2) twice
    an interval (its streaming form, which its batch form matched to the bit)."""
    per_left, per_right = spec.meters_per_pulse
    x, y, theta = pose
    z = complex(math.cos(theta), math.sin(theta))
    phi, previous = z, 1.0 + 0.0j
    out = [(x, y, theta)]
    for p_left, p_right in zip(left.tolist(), right.tolist(), strict=True):
        dl, dr = p_left * per_left, p_right * per_right
        dtheta = (dr - dl) / spec.wheel_separation
        d = 0.5 * (dl + dr)
        h = 0.5 * dtheta
        half = complex(math.cos(h), math.sin(h))
        if method == "euler":
            q, z = z, (z * half) * half
        elif method in ("midpoint", "exact"):
            q = z * half
            z = q * half
            if method == "exact":
                d *= half.imag / h if h != 0 else 1.0
        elif method == "recursive-half":
            phi = phi * half
            q, z = phi, (z * half) * half
        else:  # paper: eq. 9 and the movement classes of eq. 10-11
            z = (z * half) * half
            phi = (phi * half) * previous
            q = z if dtheta == 0 else phi
        previous = half
        x, y, theta = x + q.real * d, y + q.imag * d, theta + dtheta
        out.append((x, y, theta))
    return np.array(out)


def exact_odometry(left, right, spec, method, pose, digits=30):
    """The method's poses in 30-digit arithmetic from the same float64 parameters."""
    mpmath.mp.dps = digits
    per_left, per_right = (mpmath.mpf(v) for v in spec.meters_per_pulse)
    b = mpmath.mpf(spec.wheel_separation)
    x, y, theta0 = (mpmath.mpf(v) for v in pose)
    theta = theta0
    out = [(x, y, theta)]
    for p_left, p_right in zip(left.tolist(), right.tolist(), strict=True):
        dl, dr = p_left * per_left, p_right * per_right
        dtheta, d = (dr - dl) / b, (dl + dr) / 2
        if method == "euler":
            q = theta
        elif method == "recursive-half":
            q = theta0 + (theta + dtheta - theta0) / 2
        else:
            q = theta + dtheta / 2
            if method == "exact" and dtheta != 0:
                d *= mpmath.sin(dtheta / 2) / (dtheta / 2)
        x, y, theta = x + mpmath.cos(q) * d, y + mpmath.sin(q) * d, theta + dtheta
        out.append((x, y, theta))
    return out


def errors(poses, exact):
    """Each pose's position error [m] and heading error [rad] against the exact poses."""
    diff = np.array(
        [
            [float(mpmath.mpf(float(v)) - e) for v, e in zip(row, ref, strict=True)]
            for row, ref in zip(poses, exact, strict=True)
        ]
    )
    return np.hypot(diff[:, 0], diff[:, 1]), np.abs(diff[:, 2])


def hash_cases():
    """The inputs of the stored hashes: a small pair table, signed counts, spread counts."""
    rng = np.random.default_rng(20261215)
    yield "small-table", PAPER_ROBOT, rng.integers(0, 9, 30_000), rng.integers(0, 9, 30_000)
    yield "signed", QUAD, rng.integers(-40, 41, 30_000), rng.integers(-40, 41, 30_000)
    yield "no-table", QUAD, rng.integers(-3000, 3000, 20_000), rng.integers(-3000, 3000, 20_000)


@pytest.mark.parametrize("method", list(METHODS))
def test_the_reference_is_the_previous_integrator_and_the_new_one_agrees_with_it(method):
    for name, spec, left, right in hash_cases():
        old = rotation_product(left, right, spec, method, START)
        digest = hashlib.sha256(np.ascontiguousarray(old).tobytes()).hexdigest()
        assert digest == GOLDEN["hashes"][f"{name}/{method}"], name
        new = integrate(left, right, spec, method=method, pose=START)
        scale = np.max(np.abs(old[:, :2]))  # the run's extent [m]
        # measured: at most 1.3e-12 of the extent (the spread counts: 100 rad per interval)
        assert np.max(np.abs(new[:, :2] - old[:, :2])) <= 2e-12 * scale, name
        assert np.max(np.abs(new[:, 2] - old[:, 2])) <= 1e-12 * np.max(np.abs(old[:, 2])), name
        assert not np.array_equal(new, old)  # a different computation, not a copy


def counts(case, rng, n=5000):
    """A robot wandering (single channel), turning (signed), calibrated (unequal wheels) and
    circling (the heading reaches 360 rad), and its spec."""
    if case == "wandering":
        return PAPER_ROBOT, rng.integers(0, 9, n), rng.integers(0, 9, n)
    if case == "turning":
        return QUAD, rng.integers(-3, 9, n), rng.integers(-3, 10, n)
    if case == "calibrated":
        return CALIBRATED, rng.integers(-5, 9, n), rng.integers(-5, 9, n)
    left = rng.integers(3, 6, n)
    return QUAD, left, left + rng.integers(1, 4, n)


@pytest.mark.parametrize("case", ["wandering", "turning", "calibrated", "circling"])
@pytest.mark.parametrize("method", ["midpoint", "euler", "exact", "recursive-half"])
def test_integer_headings_are_closer_to_exact_arithmetic(case, method):
    spec, left, right = counts(case, np.random.default_rng(0))
    exact = exact_odometry(left, right, spec, method, START)
    old = rotation_product(left, right, spec, method, START)
    old_position, old_heading = errors(old, exact)
    new = integrate(left, right, spec, method=method, pose=START)
    new_position, new_heading = errors(new, exact)
    # measured over seeds 0-3: position 1.7-85x closer, heading 6.5-140x
    assert new_position.max() < old_position.max()
    assert new_heading.max() < old_heading.max() / 4
    assert np.max(np.abs(new[:, :2] - old[:, :2])) < 1e-11


def test_long_run_headings_stay_within_a_rounding_of_the_exact_sum():
    # a million intervals of a robot turning left on average: theta reaches about 1e4 rad
    rng = np.random.default_rng(11)
    n = 1_000_000
    left, right = rng.integers(-4, 9, n), rng.integers(-4, 10, n)
    poses = integrate(left, right, CALIBRATED, method="midpoint", pose=START)
    per_left, per_right = (Fraction(v) for v in CALIBRATED.meters_per_pulse)
    b, theta0 = Fraction(CALIBRATED.wheel_separation), Fraction(START[2])
    sums_left, sums_right = np.cumsum(left), np.cumsum(right)
    dtheta = right * CALIBRATED.meters_per_pulse[1] - left * CALIBRATED.meters_per_pulse[0]
    summed = START[2] + np.cumsum(dtheta / CALIBRATED.wheel_separation)  # as summed before
    new_errors, summed_errors = [], []
    for k in range(999, n, 1000):
        exact = theta0 + (int(sums_right[k]) * per_right - int(sums_left[k]) * per_left) / b
        new_errors.append(abs(float(Fraction(poses[k + 1, 2]) - exact)))
        summed_errors.append(abs(float(Fraction(summed[k]) - exact)))
    top = abs(float(poses[-1, 2]))
    assert top > 5000
    assert max(new_errors) <= 4 * np.spacing(top)  # a few roundings, however long the run
    assert max(summed_errors) > 20 * max(new_errors)  # summing drifts


@pytest.mark.parametrize("method", list(METHODS))
@pytest.mark.parametrize("spec", [PAPER_ROBOT, QUAD], ids=["single", "quadrature"])
def test_where_the_previous_integrator_was_exact_the_bits_are_its_bits(method, spec):
    # driving straight, its rotations were by exactly 1 + 0j: no rounding but the sums of x and
    # y, which the integer headings must take in the same order
    counts = np.random.default_rng(5).integers(0, 50, 20_000)
    old = rotation_product(counts, counts, spec, method, START)
    new = integrate(counts, counts, spec, method=method, pose=START)
    assert np.array_equal(new, old)
    # spinning in place: the position never moves, to the bit
    spin = integrate(-counts, counts, QUAD, method=method, pose=START)
    assert np.all(spin[:, :2] == START[:2]) and spin[-1, 2] > 1000
