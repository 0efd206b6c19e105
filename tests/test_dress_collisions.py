"""Step 5a's shadow push and the own-ness of a body point (usdgarment.dress.collisions)."""

import numpy as np
import pytest
import trimesh

from usdgarment.dress import collisions
from usdgarment.dress.penetration import signed_distance


@pytest.fixture(scope="module")
def torso_and_forearm():
    """A 'torso' sphere (joint 0, radius 10 cm at the origin) and a 'forearm' sphere
    (joint 1, radius 3 cm at x = 15): one closed body of two shells."""
    a = trimesh.creation.icosphere(subdivisions=4, radius=10.0)
    b = trimesh.creation.icosphere(subdivisions=4, radius=3.0)
    B = np.concatenate([a.vertices, b.vertices + [15.0, 0.0, 0.0]])
    F = np.concatenate([a.faces, b.faces + len(a.vertices)]).astype(np.int64)
    W = np.zeros((len(B), 2))
    W[: len(a.vertices), 0] = 1.0
    W[len(a.vertices) :, 1] = 1.0
    return B, F, W


def test_ownness_is_one_for_the_own_part_and_zero_for_a_foreign_one():
    w = np.array([[0.6, 0.4, 0.0], [0.6, 0.4, 0.0], [0.5, 0.5, 0.0]])
    body = np.array([[0.6, 0.4, 0.0], [0.0, 0.0, 1.0], [0.4, 0.6, 0.0]])
    o = collisions.ownness(w, body)
    assert o[0] == pytest.approx(1.0) and o[1] == pytest.approx(0.0)
    assert 0.9 < o[2] <= 1.0  # nearly the same joints


def test_the_shadow_of_a_foreign_part_goes_to_its_own_side(torso_and_forearm):
    B, F, W = torso_and_forearm
    clearance = 0.2
    # Inside the forearm, behind it (not touching), beside it (the ray misses it).
    V = np.array([[17.0, 0.0, 0.0], [20.0, 0.0, 0.0], [20.0, 5.0, 0.0]])
    inward = np.tile([-1.0, 0.0, 0.0], (3, 1))
    weights = np.tile([1.0, 0.0], (3, 1))
    out = collisions.shadow_push(
        V.copy(), B, F, np.arange(3), inward, weights, W, clearance, weld=lambda D: D
    )
    # Between the forearm's far side (x = 12) and the torso (x = 10).
    assert out[0, 0] == pytest.approx(12.0 - clearance, abs=0.05)
    assert out[1, 0] == pytest.approx(12.0 - clearance, abs=0.05)
    assert np.allclose(out[:2, 1:], 0.0)
    assert np.array_equal(out[2], V[2])
    d = signed_distance(out[:2], B, F)
    assert (d > 0.0).all()


def test_the_own_part_casts_no_shadow(torso_and_forearm):
    B, F, W = torso_and_forearm
    V = np.array([[17.0, 0.0, 0.0]])
    # Skinned to the forearm: its own part; the ray goes on to the torso, foreign.
    out = collisions.shadow_push(
        V.copy(),
        B,
        F,
        np.arange(1),
        np.array([[-1.0, 0.0, 0.0]]),
        np.array([[0.0, 1.0]]),
        W,
        0.2,
        weld=lambda D: D,
    )
    assert np.array_equal(out, V)
