"""The fast paths give the bits the straightforward ones give: chunked integration those of
one call, the chunked streaming odometry those of a scalar update per interval, and a cached
heading those of one computed directly. (The integrator's agreement with the one before it is
in test_odometry_accuracy.py.)"""

import dataclasses
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.odometry.headings import Headings
from robosurvey.odometry.methods import METHODS, integrate
from robosurvey.odometry.streaming import Odometry
from robosurvey.robot import PAPER_ROBOT

QUAD = dataclasses.replace(PAPER_ROBOT, encoder="quadrature")


@settings(max_examples=25, deadline=None)
@given(
    method=st.sampled_from(list(METHODS)),
    cuts=st.lists(st.integers(0, 20_000), max_size=6),
    signed=st.booleans(),
)
def test_integrating_in_chunks_gives_the_bits_of_one_call(method, cuts, signed):
    spec = QUAD if signed else PAPER_ROBOT
    rng = np.random.default_rng(len(cuts))
    n = 20_000
    low = -9 if signed else 0
    left, right = rng.integers(low, 9, n), rng.integers(low, 9, n)
    whole = integrate(left, right, spec, method=method, pose=(1.0, 2.0, -0.5))
    odo = Odometry(spec, method=method, pose=(1.0, 2.0, -0.5))
    bounds = [0, *sorted(cuts), n]
    parts = [odo.update_many(left[a:b], right[a:b]) for a, b in itertools.pairwise(bounds)]
    np.testing.assert_array_equal(np.vstack([whole[:1], *parts]), whole)
    assert odo.pose == tuple(whole[-1])


def test_chunks_carry_on_a_scalar_stream_and_back():
    rng = np.random.default_rng(3)
    left, right = rng.integers(-5, 9, 5000), rng.integers(-5, 9, 5000)
    for method in METHODS:
        whole = integrate(left, right, QUAD, method=method)
        odo = Odometry(QUAD, method=method)
        got = [odo.update(int(a), int(b)) for a, b in zip(left[:7], right[:7], strict=True)]
        got += odo.update_many(left[7:4000], right[7:4000]).tolist()
        got += [odo.update(int(a), int(b)) for a, b in zip(left[4000:], right[4000:], strict=True)]
        np.testing.assert_array_equal(np.array(got), whole[1:])


def test_signed_counts_of_a_single_channel_encoder_turn_into_directions():
    left, right = np.array([3, -2, 4]), np.array([-1, 5, 0])
    directions = np.column_stack([np.where(left < 0, -1, 1), np.where(right < 0, -1, 1)])
    want = integrate(np.abs(left), np.abs(right), PAPER_ROBOT, directions=directions)
    odo = Odometry(PAPER_ROBOT)
    np.testing.assert_array_equal(odo.update_signed_many(left, right), want[1:])
    odo = Odometry(PAPER_ROBOT)
    np.testing.assert_array_equal(
        [odo.update_signed(a, b) for a, b in zip(left, right, strict=True)], want[1:]
    )


def test_a_cached_heading_is_the_one_computed_directly():
    m = np.random.default_rng(2).integers(-(10**6), 10**6, 5000)
    scratch = np.empty(len(m), np.int64)
    cached, direct = Headings.of(0.3, 0.0181), Headings.of(0.3, 0.0181)
    for name, dtype in (("units", np.complex128), ("chords", np.float64)):
        got = getattr(cached, name).take(m, np.empty(len(m), dtype), scratch, 1 << 22)
        want = getattr(direct, name).take(m, np.empty(len(m), dtype), scratch, 0)  # no cache
        np.testing.assert_array_equal(got, want)
        assert [getattr(direct, name).value(int(v), 0) for v in m[:200]] == want[:200].tolist()
    assert len(cached.units._values) > len(m) and not len(direct.units._values)


@pytest.mark.parametrize("method", list(METHODS))
def test_a_spinning_robot_outruns_the_cache_and_keeps_the_bits(method):
    # 3000 intervals spinning: the headings span 54,000 half steps, more than the batch caches
    left, right = np.zeros(3000, np.int64), np.full(3000, 9)
    whole = integrate(left, right, QUAD, method=method, pose=(0.0, 0.0, 2.0))
    odo = Odometry(QUAD, method=method, pose=(0.0, 0.0, 2.0))
    stream = [odo.update(0, 9) for _ in range(3000)]
    np.testing.assert_array_equal(np.array(stream), whole[1:])
