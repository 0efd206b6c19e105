"""Tests of moving each triangle onto its developable surface (transform, Sec. 4.2, Eq. 2)."""

import numpy as np
from develop_meshes import random_soup

from usdgarment.develop import (
    transform_triangles,
)
from usdgarment.develop._mesh import (
    face_normals,
)


def test_transform_puts_normal_on_the_arc_and_moves_least():
    V, F, axis, cos_theta = random_soup()
    plane = np.zeros(len(F), bool)
    plane[::4] = True
    out = transform_triangles(V, F, axis, cos_theta, plane)
    moved = ~out.kept
    n_new = face_normals(out.P.reshape(-1, 3), np.arange(3 * len(F)).reshape(-1, 3))
    np.testing.assert_allclose(np.abs(np.sum(n_new * out.normal, axis=1)), 1.0, atol=1e-9)
    dots = np.sum(out.normal * axis, axis=1)
    target = np.where(plane, 1.0, cos_theta)
    np.testing.assert_allclose(dots[moved], target[moved], atol=1e-12)
    # Eq. 2 optimality: displacements along the new normal, summing to zero.
    D = out.P - V[F]
    cross = np.cross(D, out.normal[:, None, :])
    np.testing.assert_allclose(cross, 0.0, atol=1e-12)
    np.testing.assert_allclose(D.sum(axis=1), 0.0, atol=1e-12)
    # The turn is the shortest one: about n x N, staying in the plane of n and N.
    n_old = face_normals(V, F)
    coplanar = np.einsum("ij,ij->i", np.cross(n_old, axis), out.normal)
    np.testing.assert_allclose(coplanar[moved & ~plane], 0.0, atol=1e-12)


def test_transform_with_pinned_vertices():
    V, F, axis, cos_theta = random_soup(m=30, seed=1)
    plane = np.zeros(len(F), bool)
    # Faces 0-9: one pinned vertex, 10-19: two, 20-29: three.
    pinned = np.concatenate([F[:10, 0], F[10:20, :2].ravel(), F[20:].ravel()])
    out = transform_triangles(V, F, axis, cos_theta, plane, pinned=pinned)
    P0 = V[F]
    pin = np.zeros(len(V), bool)
    pin[pinned] = True
    np.testing.assert_array_equal(out.P[pin[F]], P0[pin[F]])
    np.testing.assert_array_equal(out.P[20:], P0[20:])
    # The moved triangle's plane has the reported normal and contains the pinned corners.
    h = np.einsum("mij,mj->mi", out.P, out.normal)
    np.testing.assert_allclose(h - h[:, :1], 0.0, atol=1e-12)
    # One pinned vertex: the normal is the fitted one.
    ok = ~out.kept[:10]
    np.testing.assert_allclose(
        np.sum(out.normal[:10] * axis[:10], axis=1)[ok], cos_theta[:10][ok], atol=1e-12
    )
    # Two pinned: the normal is orthogonal to the pinned edge.
    e = P0[10:20, 1] - P0[10:20, 0]
    np.testing.assert_allclose(np.sum(e * out.normal[10:20], axis=1), 0.0, atol=1e-12)
