"""The fast paths give the bits the straightforward ones give: the reworked block integrator
those of the one before it (hashes in tests/data), chunked integration those of one call, and
the chunked streaming odometry those of a scalar update per interval."""

import dataclasses
import hashlib
import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.odometry.methods import METHODS, integrate
from robosurvey.odometry.streaming import Odometry
from robosurvey.robot import PAPER_ROBOT

QUAD = dataclasses.replace(PAPER_ROBOT, encoder="quadrature")
GOLDEN = json.loads((Path(__file__).parent / "data" / "odometry_bits.json").read_text())


def cases():
    """The inputs of the stored hashes: a small pair table, signed counts, and counts too
    spread out for a table (computed per interval)."""
    rng = np.random.default_rng(20261215)
    yield "small-table", PAPER_ROBOT, rng.integers(0, 9, 30_000), rng.integers(0, 9, 30_000)
    yield "signed", QUAD, rng.integers(-40, 41, 30_000), rng.integers(-40, 41, 30_000)
    yield "no-table", QUAD, rng.integers(-3000, 3000, 20_000), rng.integers(-3000, 3000, 20_000)


@pytest.mark.parametrize("method", list(METHODS))
def test_the_integrator_gives_the_bits_it_gave_before(method):
    for name, spec, left, right in cases():
        poses = integrate(left, right, spec, method=method, pose=(0.5, -0.25, 1.0))
        digest = hashlib.sha256(np.ascontiguousarray(poses).tobytes()).hexdigest()
        assert digest == GOLDEN["hashes"][f"{name}/{method}"], name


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
