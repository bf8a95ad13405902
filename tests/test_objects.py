import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from robosurvey.coverage.grid import Target
from robosurvey.coverage.objects import _oriented_hits, _with_turns, first_contacts


def every_pair(objects, target, poses, reach):
    """The first contact of each object found by testing it against every pose: what the
    binned search must reproduce."""
    half = (target.dx / 2, target.dy / 2)
    hits = _oriented_hits(
        _with_turns(objects)[:, :, None], half, _with_turns(poses)[:, None], reach
    )
    if hits.size == 0:
        return np.full(len(objects), -1)
    return np.where(hits.any(axis=1), np.argmax(hits, axis=1), -1)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_objects=st.integers(0, 60),
    n_poses=st.integers(0, 80),
    cell=st.floats(0.05, 1.0),
    reach_cells=st.floats(0.0, 3.0),
    sides=st.tuples(st.floats(0.0, 1.5), st.floats(0.0, 1.5)),
    walk=st.booleans(),
)
def test_first_contacts_agree_with_testing_every_pair(
    seed, n_objects, n_poses, cell, reach_cells, sides, walk
):
    rng = np.random.default_rng(seed)
    extent = 6 * cell  # some objects and poses at negative coordinates, some far apart
    objects = np.column_stack(
        [rng.uniform(-extent, extent, (n_objects, 2)), rng.uniform(0, np.pi, n_objects)]
    )
    if walk:  # a robot's poses: small steps, many poses to a bin, headings along the track
        steps = rng.normal(0, cell / 3, (n_poses, 2))
        xy = np.cumsum(steps, axis=0) - extent / 2
        poses = np.column_stack([xy, np.arctan2(steps[:, 1], steps[:, 0])])
    else:
        poses = np.column_stack(
            [rng.uniform(-extent, extent, (n_poses, 2)), rng.uniform(-np.pi, np.pi, n_poses)]
        )
    target = Target(dx=sides[0] * cell, dy=sides[1] * cell)
    reach = reach_cells * cell
    found = first_contacts(objects, target, poses, reach, cell)
    np.testing.assert_array_equal(found, every_pair(objects, target, poses, reach))
    assert found.dtype == np.int64


def test_first_contacts_of_a_hand_made_case():
    # a point object at the origin; footprints of half side 0.5 m at x = 3, 0.4 and -0.2
    # (the first meets nothing, the second and third meet it): the second is the first contact
    poses = np.array([[3.0, 0.0, 0.0], [0.4, 0.0, 0.0], [-0.2, 0.0, 1.0]])
    objects = np.array([[0.0, 0.0, 0.0], [10.0, 10.0, 0.0]])
    found = first_contacts(objects, Target(dx=0, dy=0), poses, 0.5, 0.3)
    np.testing.assert_array_equal(found, [1, -1])
