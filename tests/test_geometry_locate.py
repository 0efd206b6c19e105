"""locate_in_triangles: the brute force's answer, from a grid of candidate cells."""

import numpy as np
import pytest

from usdgarment.geometry.locate import locate_in_triangles


def _brute(UV, F, Q, tol=-1e-9):
    A, B, C = UV[F[:, 0]], UV[F[:, 1]], UV[F[:, 2]]
    e1, e2 = B - A, C - A
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    det = np.where(np.abs(det) > 1e-300, det, 1e-300)
    d = Q[:, None, :] - A[None]
    wb = (d[..., 0] * e2[None, :, 1] - d[..., 1] * e2[None, :, 0]) / det[None]
    wc = (e1[None, :, 0] * d[..., 1] - e1[None, :, 1] * d[..., 0]) / det[None]
    wa = 1.0 - wb - wc
    worst = np.minimum(np.minimum(wa, wb), wc)
    best = np.argmax(worst, axis=1)
    r = np.arange(len(Q))
    inside = worst[r, best] >= tol
    bary = np.stack([wa[r, best], wb[r, best], wc[r, best]], axis=-1)
    return np.where(inside, best, -1), np.where(inside[:, None], bary, 0.0)


def _grid_mesh(n, jitter, rng):
    u, v = np.meshgrid(np.linspace(0, 30, n + 1), np.linspace(0, 20, n + 1), indexing="ij")
    UV = np.column_stack([u.ravel(), v.ravel()])
    UV[:, :] += rng.uniform(-jitter, jitter, UV.shape)
    i = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = i[:-1, :-1].ravel(), i[1:, :-1].ravel(), i[1:, 1:].ravel(), i[:-1, 1:].ravel()
    F = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    keep = rng.random(len(F)) > 0.1  # holes: points over them are outside
    return UV, F[keep]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_same_triangles_and_numbers_as_the_brute_force(seed):
    rng = np.random.default_rng(seed)
    UV, F = _grid_mesh(24, 0.3, rng)
    Q = np.concatenate(
        [
            rng.uniform(-3, 33, (3000, 2)),  # inside, over holes, outside the pattern
            UV[rng.integers(0, len(UV), 200)],  # on vertices: ties between triangles
            0.5 * (UV[F[:200, 0]] + UV[F[:200, 1]]),  # on edges
        ]
    )
    tri, bary = locate_in_triangles(UV, F, Q)
    tri0, bary0 = _brute(UV, F, Q)
    assert np.array_equal(tri, tri0)
    assert bary.tobytes() == bary0.tobytes()
    assert (tri >= 0).sum() > 1000 and (tri < 0).sum() > 100


def test_mixed_triangle_sizes_and_degenerate_input():
    rng = np.random.default_rng(5)
    UV, F = _grid_mesh(8, 0.0, rng)
    big = np.array([[0.0, 0.0], [300.0, 0.0], [0.0, 300.0]])  # one triangle 100 cells wide
    UV2 = np.concatenate([UV, big + [40.0, 0.0]])
    F2 = np.concatenate([F, [[len(UV), len(UV) + 1, len(UV) + 2]]])
    Q = rng.uniform(-5, 200, (2000, 2))
    tri, bary = locate_in_triangles(UV2, F2, Q)
    tri0, bary0 = _brute(UV2, F2, Q)
    assert np.array_equal(tri, tri0) and bary.tobytes() == bary0.tobytes()
    empty_tri, empty_bary = locate_in_triangles(UV, F[:0], Q[:3])
    assert empty_tri.tolist() == [-1, -1, -1] and not empty_bary.any()
    with pytest.raises(ValueError):
        locate_in_triangles(UV, F + len(UV), Q)
    with pytest.raises(ValueError):
        locate_in_triangles(UV, F, [[np.nan, 0.0]])
