"""Tests of gluing the panels back in one sparse solve (glue, Sec. 4.3, Eq. 3)."""

import numpy as np
import pytest
from develop_meshes import cylinder_mesh, glue_oracle

from usdgarment.develop import (
    Glue,
    glue,
)


def test_glue_matches_dense_oracle_with_fourth_vertex_unknowns():
    V, F = cylinder_mesh(nu=5, nv=4, bump=0.1)
    rng = np.random.default_rng(3)
    P = V[F] + rng.normal(scale=0.05, size=(len(F), 3, 3))
    pinned = np.array([0, 7])
    X = glue(F, P, V, pinned=pinned)
    ref = glue_oracle(F, P, pinned, V[pinned])
    np.testing.assert_allclose(X, ref, atol=1e-9)
    np.testing.assert_array_equal(X[pinned], V[pinned])


def test_glue_without_pins_fixes_translation_at_the_corner_mean():
    V, F = cylinder_mesh(nu=5, nv=4, bump=0.1)
    rng = np.random.default_rng(4)
    P = V[F] + rng.normal(scale=0.05, size=(len(F), 3, 3))
    X = glue(F, P, V)
    ref = glue_oracle(F, P, np.array([0]), X[[0]])
    np.testing.assert_allclose(X, ref, atol=1e-9)
    count = np.bincount(F.ravel(), minlength=len(V))[:, None]
    corner_mean = np.stack(
        [np.bincount(F.ravel(), P[:, :, r].ravel(), minlength=len(V)) for r in range(3)], 1
    )
    np.testing.assert_allclose((corner_mean / count - X).mean(axis=0), 0.0, atol=1e-12)


def test_glue_of_a_rigidly_moved_mesh_is_that_mesh():
    V, F = cylinder_mesh(nu=6, nv=5, bump=0.1)
    angle = 0.7
    Rz = np.array(
        [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]]
    )
    W = V @ Rz.T + [1.0, -2.0, 3.0]
    X = Glue(F, len(V)).solve(W[F], V)
    np.testing.assert_allclose(X, W, atol=1e-10)


def test_glue_places_each_unpinned_piece_on_its_own():
    # Two disconnected pieces, each moved rigidly its own way: each is reproduced.
    V, F = cylinder_mesh(nu=6, nv=5, bump=0.1)
    V2 = np.vstack([V, V + [30.0, 0.0, 0.0]])
    F2 = np.vstack([F, F + len(V)])
    angle = 0.4
    Rx = np.array(
        [[1, 0, 0], [0, np.cos(angle), -np.sin(angle)], [0, np.sin(angle), np.cos(angle)]]
    )
    W = V2.copy()
    W[len(V) :] = V2[len(V) :] @ Rx.T + [0.0, 5.0, 0.0]
    X = Glue(F2, len(V2)).solve(W[F2], V2)
    np.testing.assert_allclose(X, W, atol=1e-10)
    with pytest.raises(ValueError, match="pinned"):
        Glue(F2, len(V2), pinned=[len(V2)])
