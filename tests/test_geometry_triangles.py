"""The triangle kernels shared by the distance field and the posed collision pass
(usdgarment.geometry.triangles)."""

import numpy as np

from usdgarment.geometry.triangles import (
    FACE,
    closest_on_triangles,
    triangle_constants,
)


def test_closest_point_regions_match_brute_force():
    """The Voronoi-region walk (Ericson 5.1.5) that the field and the posed collision
    pass share: every region occurs (3 vertices, 3 edges, the face), the feature code
    matches the barycentrics, and no sampled point of the triangle is closer."""
    rng = np.random.default_rng(1)
    n = 400
    V = rng.normal(size=(3 * n, 3))
    F = np.arange(3 * n).reshape(n, 3)
    P = 2.0 * rng.normal(size=(n, 3))
    K = triangle_constants(V, F)
    v, w, feature, dist2 = closest_on_triangles(P, np.arange(n), K)
    A, ab, ac = K[:, 0:3], K[:, 3:6], K[:, 6:9]
    X = A + v[:, None] * ab + w[:, None] * ac
    assert np.allclose(np.einsum("ij,ij->i", X - P, X - P), dist2)
    assert np.all((v >= -1e-12) & (w >= -1e-12) & (v + w <= 1 + 1e-12))
    assert set(np.unique(feature)) == set(range(7))
    interior = (v > 1e-12) & (w > 1e-12) & (v + w < 1 - 1e-12)
    assert np.array_equal(interior, feature == FACE)
    s = np.linspace(0, 1, 81)
    S, T = np.meshgrid(s, s)
    keep = S + T <= 1
    S, T = S[keep], T[keep]
    samples = A[:, None] + S[None, :, None] * ab[:, None] + T[None, :, None] * ac[:, None]
    brute = np.min(np.linalg.norm(samples - P[:, None], axis=2), axis=1)
    assert np.all(np.sqrt(dist2) <= brute + 1e-12)
    assert np.all(brute - np.sqrt(dist2) < 0.03)  # the sampling's own resolution
