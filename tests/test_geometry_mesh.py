"""Mesh validation, edges and areas shared by every stage (usdgarment.geometry.mesh)."""

import numpy as np
import pytest

from usdgarment.geometry.mesh import (
    corner_angles,
    degenerate_faces,
    edge_keys,
    face_edges,
    signed_areas,
    triangle_areas,
    validate_mesh,
    validate_points,
)

V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [5, 5, 5]])
F = np.array([[0, 1, 2], [0, 2, 3]])


@pytest.mark.parametrize(
    ("V_in", "F_in", "options", "name", "words"),
    [
        (V[:, :2], F, {}, "V", "must be"),
        (np.where(np.arange(5)[:, None] == 1, np.nan, V), F, {}, "V", "NaN"),
        (V, F[:, :2], {}, "F", "must be"),
        (V, F[:0], {}, "F", "non-empty"),
        (V, F + 3, {}, "F", "outside"),
        (V, -F, {}, "F", "outside"),
        (V, F.astype(float), {}, "F", "integer"),
        (V, F + 0.5, {"integral_floats": True}, "F", "integer"),
        (V, [[0, 1, 1]], {"distinct": True}, "F", "repeats"),
        (V, [[0, 1, 4], [0, 1, 1]], {"nondegenerate": True}, "F", "degenerate"),
        (V, F, {"all_used": True}, "V", "does not use"),
    ],
)
def test_validation_names_the_argument_first(V_in, F_in, options, name, words):
    with pytest.raises(ValueError, match=rf"^{name}\b.*{words}"):
        validate_mesh(V_in, F_in, **options)


def test_validation_coerces_and_accepts_what_the_options_allow():
    V2, F2 = validate_mesh(V.tolist(), F.astype(np.int32))
    assert V2.dtype == np.float64 and F2.dtype == np.int64
    assert np.array_equal(F2, F)
    # A repeated corner or an unused vertex is only a fault when asked for.
    validate_mesh(V, [[0, 1, 1]])
    _, F3 = validate_mesh(V, F.astype(float), integral_floats=True)
    assert F3.dtype == np.int64 and np.array_equal(F3, F)
    UV, _ = validate_mesh(V[:, :2], F, dim=2)
    assert UV.shape == (5, 2)
    with pytest.raises(ValueError, match="^Q "):
        validate_points(np.full((2, 3), np.inf), "Q")


def test_degenerate_faces_is_scale_free():
    sliver = np.array([[0.0, 0, 0], [1, 0, 0], [2, 1e-7, 0], [0, 1, 0]])
    faces = np.array([[0, 1, 3], [0, 1, 2]])
    for scale in (1e-3, 1.0, 1e3):
        assert degenerate_faces(scale * sliver, faces).tolist() == []
        flat = scale * sliver * [1, 0, 1] + [0, scale, 0]
        assert degenerate_faces(flat, faces).tolist() == [0, 1]


def test_edge_keys_identify_undirected_edges():
    rng = np.random.default_rng(3)
    n = 50
    E = rng.integers(0, n, size=(200, 2))
    k = edge_keys(E, n)
    assert np.array_equal(k, edge_keys(E[:, ::-1], n))
    # Distinct undirected edges get distinct keys.
    assert len(np.unique(k)) == len({tuple(sorted(e)) for e in E.tolist()})
    # Every interior edge of a closed tetrahedron is shared by exactly two faces.
    tet = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    _, count = np.unique(edge_keys(face_edges(tet), 4), return_counts=True)
    assert count.tolist() == [2] * 6


def test_areas_and_angles_of_a_random_mesh():
    rng = np.random.default_rng(4)
    P = rng.normal(size=(30, 2))
    faces = np.array([rng.choice(30, 3, replace=False) for _ in range(40)])
    s = signed_areas(faces, P)
    P3 = np.column_stack([P, np.zeros(30)])
    assert np.allclose(np.abs(s), triangle_areas(P3, faces))
    assert np.allclose(signed_areas(faces[:, [0, 2, 1]], P), -s)
    A = corner_angles(P, faces)
    assert np.allclose(A.sum(axis=1), np.pi)
    assert np.allclose(corner_angles(P3, faces), A)
