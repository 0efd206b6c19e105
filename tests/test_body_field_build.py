"""The steps of the distance field's build (usdgarment.body.field_build, Sec. 3)."""

import numpy as np

from usdgarment.body.field_build import _interpolate_lattice, pseudonormals


def test_lattice_interpolation_keeps_linear_fields_and_refuses_kinks():
    """Step 2c: the coarse lattice (every other sample) interpolated trilinearly is exact on
    a linear field; a kink between lattice samples, an unknown lattice sample and the
    samples past the lattice's last plane are left out (NaN)."""
    shape = (9, 10, 7)  # 10 samples along y: the last one lies past the lattice
    ijk = np.stack(np.meshgrid(*[np.arange(n) for n in shape], indexing="ij"), axis=-1)
    linear = (20.0 + ijk @ np.array([0.3, -0.5, 0.8])).reshape(-1)
    got = _interpolate_lattice(linear, shape, 0.4)
    known = ~np.isnan(got)
    assert np.array_equal(known.reshape(shape)[:, :9], np.ones((9, 9, 7), bool))
    assert not known.reshape(shape)[:, 9].any()
    np.testing.assert_allclose(got[known], linear[known], atol=1e-12)

    # |x - 5| has its kink at x = 5, between lattice samples 4 and 6: interpolating there
    # would give 1 instead of 0; the cells next to it are refused, the others kept.
    kink = (10.0 + np.abs(ijk[..., 0] - 5.0)).reshape(-1)
    got = _interpolate_lattice(kink, shape, 0.4).reshape(shape)
    assert np.isnan(got[5]).all()
    fine = ~np.isnan(got)
    np.testing.assert_allclose(got[fine], kink.reshape(shape)[fine], atol=1e-12)
    assert fine[0].any()

    unknown = linear.copy().reshape(shape)
    unknown[4, 4, 4] = np.nan  # a lattice sample
    got = _interpolate_lattice(unknown.reshape(-1), shape, 0.4).reshape(shape)
    assert np.isnan(got[3:6, 3:6, 3:6]).all()
    assert not np.isnan(got[0, 0, 0])


def test_pseudonormals_of_a_closed_mesh_point_outwards():
    """Angle-weighted pseudonormals (face, edge, vertex) of an outward tetrahedron have a
    positive dot product with the direction from its centroid to the feature."""
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    F = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    face, edge, vertex = pseudonormals(V, F)
    c = V.mean(axis=0)
    assert np.all(np.einsum("ij,ij->i", face, V[F].mean(axis=1) - c) > 0)
    assert np.all(np.einsum("ij,ij->i", vertex, V - c) > 0)
    mids = 0.5 * (V[F] + V[F[:, [1, 2, 0]]])  # (m,3,3): edge AB, BC, CA of each face
    assert np.all(np.einsum("mej,mej->me", edge, mids - c) > 0)
    assert np.allclose(np.linalg.norm(face, axis=1), 1.0)
