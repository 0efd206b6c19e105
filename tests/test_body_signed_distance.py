"""Signed distance to a mesh: exact values on a box, the sign inside overlapping parts."""

import numpy as np
import trimesh

from usdgarment.body.signed_distance import signed_distance


def test_box_distances_are_exact():
    box = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    P = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 3.0], [2.0, 2.0, 0.0], [0.5, 0.0, 0.0]])
    d = signed_distance(P, box.vertices, box.faces)
    np.testing.assert_allclose(d, [-1.0, 2.0, np.sqrt(2.0), -0.5], atol=1e-12)


def test_sign_inside_two_overlapping_spheres():
    a = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    b = a.copy()
    b.apply_translation([1.2, 0.0, 0.0])
    V = np.concatenate([a.vertices, b.vertices])
    F = np.concatenate([a.faces, b.faces + len(a.vertices)])
    # Inside both spheres but nearest to a buried wall: a face normal would say "outside".
    P = np.array([[0.25, 0.0, 0.0], [0.95, 0.0, 0.0], [0.6, 0.5, 0.0], [3.0, 0.0, 0.0]])
    d = signed_distance(P, V, F)
    assert np.all(d[:3] < 0)
    assert d[3] > 0
