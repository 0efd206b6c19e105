"""Tests of the neighbourhood rings and mesh helpers (develop/_mesh.py)."""

import numpy as np
from develop_meshes import two_panel_strip

from usdgarment.develop._mesh import (
    ring_matrix,
)


def test_ring_counts_per_face_and_per_panel():
    from usdgarment.develop._mesh import panel_rings

    V, F, panels, _ = two_panel_strip()
    none = np.zeros((0, 2), np.int64)
    per_face = np.where(panels == 0, 1, 3)
    R = ring_matrix(F, panels, none, len(V), per_face)
    for k in (1, 3):
        Rk = ring_matrix(F, panels, none, len(V), k)
        rows = np.flatnonzero(per_face == k)
        assert (R[rows] != Rk[rows]).nnz == 0
    # clip(round(sqrt(faces) / 8), 2, 6) per panel.
    p = np.repeat([0, 1, 2, 3], [100, 900, 1600, 10000])
    got = panel_rings(p, 8.0, 2, 6)
    np.testing.assert_array_equal(np.unique(got[p == 0]), [2])
    np.testing.assert_array_equal(np.unique(got[p == 1]), [4])
    np.testing.assert_array_equal(np.unique(got[p == 2]), [5])
    np.testing.assert_array_equal(np.unique(got[p == 3]), [6])
