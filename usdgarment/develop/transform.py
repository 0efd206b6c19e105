"""Move each triangle onto its fitted surface of constant slope (paper Sec. 4.2, Eq. 2)."""

import logging
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment.develop._mesh import check_mesh

log = logging.getLogger(__name__)

# A triangle whose normal would turn by more than acos(_MIN_TILT) is left in place: its
# projection would be close to a segment and its glue frame close to singular.
_MIN_TILT = 0.25


class Transformed(NamedTuple):
    """Result of :func:`transform_triangles`.

    P : (m,3,3) float64, the three moved vertex positions of every triangle (a triangle
        soup, cm): ``P[j, i]`` is the new place of vertex ``F[j, i]`` seen from face j.
    normal : (m,3) float64, unit normal of every moved triangle.
    kept : (m,) bool, True where the triangle kept its place (all three vertices pinned,
        or a turn too large to be meaningful).

    Examples
    --------
    >>> import numpy as np
    >>> tri = transform_triangles([[0, 0, 0], [3, 0, 0], [0, 3, 0]], [[0, 1, 2]],
    ...                           [[0, 0, 1]], [1.0], [True])
    >>> tri._fields, tri.P.shape, tri.kept.tolist()
    (('P', 'normal', 'kept'), (1, 3, 3), [False])
    """

    P: NDArray[np.float64]
    normal: NDArray[np.float64]
    kept: NDArray[np.bool_]


def transform_triangles(
    V: ArrayLike,
    F: ArrayLike,
    axis: ArrayLike,
    cos_theta: ArrayLike,
    plane: ArrayLike,
    *,
    pinned: ArrayLike | None = None,
) -> Transformed:
    """Move every triangle, on its own, onto a plane with the normal its fit asks for.

    Paper Sec. 4.2: the triangle normal n is first moved onto the fitted surface's normal
    map. For a cone (``plane`` False) n turns about ``n × N`` until ``n·N = cos θ``, the
    shortest such turn, ``n' = cos θ N + sin θ u`` with u the unit part of n orthogonal
    to N; for a plane n' = N. Then Eq. 2, ``min Σ_i |v_i − v_i'|²`` subject to
    ``v_i·n' = d``, has the closed form: d is the mean of ``v_i'·n'`` and every vertex is
    projected along n' onto that plane.

    Pinned vertices are removed from the minimisation and keep their place (bit for bit):

    - one pinned vertex p: the plane passes through it, ``d = p·n'``;
    - two pinned vertices p, q: a plane with normal n' through both exists only when
      ``(q − p)·n' = 0``, so n' is replaced by the closest unit vector orthogonal to
      ``q − p`` (the original normal when that is undefined) and the plane passes
      through p and q; only the free vertex moves;
    - three pinned vertices: the triangle keeps its place.

    A triangle whose normal would turn by more than about 75 degrees keeps its place too.

    Parameters
    ----------
    V : (n,3) array_like of float, vertex positions in cm.
    F : (m,3) array_like of int, triangles.
    axis : (m,3) array_like of float, unit axis N per triangle (Sec. 4.1).
    cos_theta : (m,) array_like of float, cos θ per triangle.
    plane : (m,) array_like of bool, True where the fit is a plane.
    pinned : (p,) array_like of int, optional, vertices that do not move.

    Returns
    -------
    Transformed
        The triangle soup, its unit normals and the kept flags.

    Examples
    --------
    A triangle in the plane z = 0 asked to lie on a plane of normal N = (0, 0.6, 0.8):
    its normal becomes N and its three corners share one offset ``v·N = d`` (the mean
    of the old ones); with vertex 0 pinned the plane passes through it.

    >>> import numpy as np
    >>> V, F, N = [[0, 0, 0], [3, 0, 0], [0, 3, 0]], [[0, 1, 2]], np.array([0, 0.6, 0.8])
    >>> tri = transform_triangles(V, F, [N], [1.0], [True])
    >>> np.allclose(tri.normal[0], N), np.round(tri.P[0] @ N, 3).tolist()
    (True, [0.6, 0.6, 0.6])
    >>> np.round(transform_triangles(V, F, [N], [1.0], [True], pinned=[0]).P[0] @ N, 3)
    array([0., 0., 0.])

    A half cylinder is developable already: fitted by :func:`local_fit`, nothing moves.

    >>> from usdgarment.develop.local_fit import local_fit
    >>> t, y = np.meshgrid(np.linspace(0, np.pi, 9), np.linspace(0, 8, 5), indexing="ij")
    >>> V = np.c_[5 * np.cos(t.ravel()), y.ravel(), 5 * np.sin(t.ravel())]
    >>> a = (np.arange(8)[:, None] * 5 + np.arange(4)).ravel()
    >>> F = np.r_[np.c_[a, a + 5, a + 6], np.c_[a, a + 6, a + 1]]
    >>> fit = local_fit(V, F)
    >>> tri = transform_triangles(V, F, fit.axis, fit.cos_theta, fit.plane)
    >>> tri.P.shape, bool(np.abs(tri.P - V[F]).max() < 1e-9)
    ((64, 3, 3), True)
    """
    V, F = check_mesh(V, F)
    m = len(F)
    axis = np.asarray(axis, dtype=np.float64)
    cos_theta = np.asarray(cos_theta, dtype=np.float64)
    plane = np.asarray(plane, dtype=bool)
    if axis.shape != (m, 3) or not np.all(np.isfinite(axis)):
        raise ValueError(f"axis must be a finite ({m},3) array")
    if cos_theta.shape != (m,) or not np.all(np.abs(cos_theta) <= 1.0):
        raise ValueError(f"cos_theta must be a ({m},) array in [-1, 1]")
    if plane.shape != (m,):
        raise ValueError(f"plane must be a ({m},) bool array")
    pin = np.zeros(len(V), bool)
    if pinned is not None:
        pidx = np.asarray(pinned)
        if pidx.size:
            if not np.issubdtype(pidx.dtype, np.integer):
                raise ValueError("pinned must hold integer vertex indices")
            if pidx.min() < 0 or pidx.max() >= len(V):
                raise ValueError(f"pinned indexes vertices outside 0..{len(V) - 1}")
            pin[pidx.ravel()] = True
    return _transform(V, F, axis, cos_theta, plane, pin)


def _perpendicular(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """A unit vector orthogonal to each row of ``a`` (deterministic)."""
    e = np.zeros_like(a)
    e[np.arange(len(a)), np.argmin(np.abs(a), axis=1)] = 1.0
    p = np.cross(a, e)
    return p / np.linalg.norm(p, axis=1, keepdims=True)


def _transform(V, F, axis, cos_theta, plane, pin) -> Transformed:
    P0 = V[F]
    c0 = np.cross(P0[:, 1] - P0[:, 0], P0[:, 2] - P0[:, 0])
    n = c0 / np.linalg.norm(c0, axis=1, keepdims=True)

    # The normal onto the arc n·N = cos θ, or onto N for a plane.
    u = n - np.einsum("ij,ij->i", n, axis)[:, None] * axis
    un = np.linalg.norm(u, axis=1, keepdims=True)
    u = np.where(un > 1e-12, u / np.maximum(un, 1e-300), _perpendicular(axis))
    sin_theta = np.sqrt(np.maximum(1.0 - cos_theta**2, 0.0))
    target = cos_theta[:, None] * axis + sin_theta[:, None] * u
    target = np.where(plane[:, None], axis, target)

    fpin = pin[F]
    npin = fpin.sum(axis=1)
    # Two pinned vertices: the closest normal orthogonal to the pinned edge.
    two = npin == 2
    if np.any(two):
        order = np.argsort(~fpin[two], axis=1, kind="stable")
        rows = np.flatnonzero(two)
        e = P0[rows, order[:, 1]] - P0[rows, order[:, 0]]
        e /= np.linalg.norm(e, axis=1, keepdims=True)
        t = target[rows]
        t = t - np.einsum("ij,ij->i", t, e)[:, None] * e
        tn = np.linalg.norm(t, axis=1, keepdims=True)
        target[rows] = np.where(tn > 1e-9, t / np.maximum(tn, 1e-300), n[rows])

    kept = (npin == 3) | (np.einsum("ij,ij->i", n, target) < _MIN_TILT)
    target[kept] = n[kept]
    too_far = int(np.sum(kept & (npin < 3)))
    if too_far:
        log.debug("%d triangles would turn too far and keep their place", too_far)

    h = np.einsum("mij,mj->mi", P0, target)
    w = np.where(npin[:, None] > 0, fpin, True).astype(np.float64)
    d = np.sum(w * h, axis=1) / np.sum(w, axis=1)
    P = P0 - (h - d[:, None])[:, :, None] * target[:, None, :]
    P = np.where(fpin[:, :, None] | kept[:, None, None], P0, P)
    return Transformed(P, target, kept)
