"""The buckling mesh: procedural diamond, twist and axis-aligned folds (paper Sec. 5.3).

The control mesh is a grid of buckling patches laid out in the 2D space of the unfolded
fabric. Each patch has nine control points numbered as in Fig. 8a (rows from the top):

    1 2 3        grid node (row i, column j); rows run up the body-part axis (v),
    4 5 6        columns around it (u); a patch spans 2 x 2 grid cells, its centre 5 is
    7 8 9        where the four half-diamonds it covers meet; black = 1 3 5 7 9.

Neighbouring patches share their border nodes, so a mesh of ``pr x pc`` patches has
``(2 pr + 1) x (2 pc + 1)`` nodes, or ``(2 pr + 1) x 2 pc`` when the columns close around
the body part (``periodic=True``). The patch diagonals 1-5-9 and 3-5-7 are the diamond
edges; the horizontal lines 1-2-3 and 4-5-6 are the diamonds' folding hinges.

:class:`BucklingMesh` precomputes, once per control-mesh topology and rest shape, the
refinement (a structured grid of ``subdiv`` x ``subdiv`` quads per grid cell, each quad
split along the diagonal parallel to the fold line of its quarter patch, so the mesh
edges follow every possible fold, Fig. 8b), the spline and barycentric weights and the
patch-to-vertex blending matrix. :meth:`BucklingMesh.evaluate` then maps the posed 3D
control points to the refined vertices, vectorised over all patches and vertices:

1. P_s: tensor-product cardinal spline through the control points; the tension of each
   node is ``tau = clip(k (d / d_rest - 1), -0.5, 1)``, linear in the distance d between
   its two neighbours, so that a stretched spline straightens and a compressed one rounds
   out, which keeps its length closer to rest (step 1).
2. Diamond mode: the triangles of Fig. 8c are placed on the control points: the black
   ones (1 3 5 7 9) where they are, the white ones (2 4 6 8) recomputed as the fully
   folded diamond has them, pushed inwards (along -N of the control mesh) from their
   position by the fold depth, half the rest axial thread through them (for the diamond
   centred on 4: the rest length of 1-4 and 4-7). The paper's six triangles (1 3 5),
   (7 9 5), (1 4 5), (4 7 5), (3 6 5), (6 9 5) put 2 and 8 on the straight hinges 1-3 and
   7-9, which gives the right depth only where the control mesh's curvature matches the
   diamond size (the ideal cylinder laid out with Eq. 4); we split (1 3 5) and (7 9 5)
   at 2 and 8 (eight triangles, coplanar pairs on the ideal cylinder) so that every
   white point has that depth on any control mesh. P_d is the piecewise-linear position
   on these triangles and ``D_d = alpha (P_d - P_s)`` (step 2). The paper only says
   alpha goes from 0 (uncompressed) to 1 (totally compressed); we use
   ``alpha = sqrt(1 - s^2)`` with ``s = current / rest`` length of the patch's axial
   control edges: the value for which every axial thread over a diamond keeps its rest
   length (an axial thread rises s b and dips alpha b over a half-diamond of height b).
3. Twist mode: per patch U = 6 - 4, V = 2 - 8, V' = N x U (orthogonal to U in the tangent
   plane); the sign of the angle theta from V' to V picks the diagonal that the shear
   stretches (theta > 0: 7-5-3, the lines X - Y = k of patch coordinates; theta < 0:
   9-5-1, X + Y = k); the fold runs along it (along the tension, as real twist wrinkles
   do). ``D_t = beta N_s`` with ``beta = h (1 + cos(2 pi w)) / 2`` (w the patch coordinate
   across the fold lines, so folds of neighbouring patches join into helices) and h the
   height for which a thread across the folds keeps its rest length: the rest / current
   length ratio across the folds is taken as ``sqrt(e_long / e_short)`` of the two
   diagonals' strains, which removes the part that axial compression (the diamond mode)
   explains (step 3).
4. Axis-aligned folds: the middle-column nodes (2 5 8) are pushed along the normal to
   the height ``sqrt(max(L^2 - d^2, 0)) / 2`` above the chord to their left and right
   neighbours (d the chord's current length, L the rest length of the thread
   left-middle-right), so the horizontal control thread 4-5-6 keeps its rest length;
   P_s is computed from the displaced nodes (step 4).
5. ``P' = P_s + D_d + D_t`` (step 5).
6. The square filter (1/4 centre, 1/8 edge neighbours, 1/16 corners) over the refined
   grid; open borders are padded by linear extrapolation so a plane stays a plane
   (step 6). The filter alone would shorten the threads where it rounds the creases;
   a per-vertex gain on the filtered surface's fine detail gives the axial threads back
   the length they had before filtering (see ``_smooth_keep_length``).

The per-patch coefficients (alpha, the two twist heights) are averaged onto the control
nodes and interpolated bilinearly to the refined vertices, so modes blend smoothly from
patch to patch (progressive bending compresses one side of a tube only).

Rest lengths are measured on ``rest_points``, the control points on the rest 3D surface
(the developable panel, Sec. 6.1), so darts need no special case (Fig. 10).
"""

from __future__ import annotations

import copy
import logging
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

__all__ = ["BucklingMesh", "BucklingModes"]

log = logging.getLogger(__name__)

_EPS = 1e-12
_K_MAX = 5.0  # bound of the thread-length gain of step 6
# Damping of step 6's gain: a change of the thread length below this fraction of it per
# unit of gain counts as no change (_gain).
_GAIN_DAMPING = 0.01
# Below this fraction of its rest length, a control or surface normal (cross product of
# the grid's tangents) shrinks instead of staying unit (_soft_unit).
_NORMAL_FLOOR = 0.25


def _ratio_table():
    """Length over wavelength of z = A cos(2 pi x / L) as a function of m = 2 pi A / L."""
    m = np.linspace(0.0, 40.0, 4001)
    th = (np.arange(256) + 0.5) * (2.0 * np.pi / 256)
    ratio = np.sqrt(1.0 + (m[:, None] * np.sin(th)[None, :]) ** 2).mean(axis=1)
    return m, ratio


_M_TABLE, _RATIO_TABLE = _ratio_table()


def _norm(x: NDArray) -> NDArray:
    return np.sqrt(np.einsum("...k,...k->...", x, x))


def _cross(a: NDArray, b: NDArray) -> NDArray:
    """np.cross over the last axis (of length 3), without its axis bookkeeping."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _tri_cross(X: NDArray, F: NDArray) -> NDArray:
    """(b - a) x (c - a) of the triangles F (m, 3) of the points X (..., n, 3) or (n, 2)
    (the scalar z-component for 2D points)."""
    a, b, c = X[..., F[:, 0], :], X[..., F[:, 1], :], X[..., F[:, 2], :]
    u, v = b - a, c - a
    if X.shape[-1] == 2:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return _cross(u, v)


def _central(X: NDArray, axis: int, periodic: bool) -> NDArray:
    """X[i + 1] - X[i - 1] over ``axis``, wrapped or one-sided at the ends (the same
    numbers as indexing with clamped or wrapped neighbours, without the gathers)."""
    if periodic:
        return np.roll(X, -1, axis) - np.roll(X, 1, axis)
    X = np.moveaxis(X, axis, 0)
    out = np.empty_like(X)
    np.subtract(X[2:], X[:-2], out=out[1:-1])
    np.subtract(X[1], X[0], out=out[0])
    np.subtract(X[-1], X[-2], out=out[-1])
    return np.moveaxis(out, 0, axis)


def _unit(x: NDArray, fallback: NDArray) -> NDArray:
    n = _norm(x)[..., None]
    bad = n < _EPS
    return np.where(bad, fallback, x / np.where(bad, 1.0, n))


def _soft_unit(x: NDArray, floor: NDArray) -> NDArray:
    """``x / max(|x|, floor)``: the unit direction of x where |x| >= floor, shrinking
    linearly to 0 below it. A Lipschitz function of x (with constant 2 / floor), so that
    a normal computed from a crumpled control mesh, whose cross product passes through 0
    as the mesh folds over, turns off the displacements along it instead of flipping them.
    """
    n = _norm(x)[..., None]
    return x / np.maximum(n, np.maximum(floor, _EPS)[..., None])


def _hermite(t: NDArray) -> NDArray:
    t2, t3 = t * t, t * t * t
    return np.stack([2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + t, -2 * t3 + 3 * t2, t3 - t2])


class BucklingModes(NamedTuple):
    """The parts of one buckling-mesh evaluation, each over the refined vertices.

    P_s, P_d, D_t, N_s : (NV, 3) float64, cm (N_s unit); alpha, beta : (NV,) float64;
    V : (NV, 3) the final smoothed positions (what :meth:`BucklingMesh.evaluate` returns);
    controls : (nr, nc, 3) the control points after the axis-aligned displacement.

    Examples
    --------
    One 4 x 4 cm patch compressed to 70 % of its height folds (alpha > 0):

    >>> u, v = np.meshgrid(np.linspace(0, 4, 3), np.linspace(0, 4, 3))
    >>> rest = np.stack([u, v, np.zeros_like(u)], axis=-1)
    >>> modes = BucklingMesh(rest, subdiv=2).evaluate_modes(rest * [1, 0.7, 1])
    >>> modes.V.shape, modes.alpha.shape, bool(modes.alpha.max() > 0)
    ((25, 3), (25,), True)
    """

    V: NDArray[np.float64]
    P_s: NDArray[np.float64]
    P_d: NDArray[np.float64]
    D_t: NDArray[np.float64]
    N_s: NDArray[np.float64]
    alpha: NDArray[np.float64]
    beta: NDArray[np.float64]
    controls: NDArray[np.float64]


class BucklingMesh:
    """Precomputed buckling mesh for one control-mesh topology and rest shape (Sec. 5.3).

    Parameters
    ----------
    rest_points : (nr, nc, 3) float, cm: the control points on the rest (developable)
        surface, row i along the axis (v, bottom to top), column j across it (u). Rest
        edge lengths and normals are measured on them. nr = 2 pr + 1 (odd, >= 3);
        nc = 2 pc + 1 (odd, >= 3) or, with ``periodic``, nc = 2 pc (even, >= 4).
        The outside of the fabric is the side ``du x dv`` points to.
    rest_uv : optional (nr, nc, 2) float, cm: the control points in the 2D pattern; the
        refined vertices get bilinearly interpolated pattern coordinates (:attr:`uv`).
        By default cumulative rest edge lengths along row 0 and column 0.
    periodic : True if the columns close around (a tube): column nc - 1 connects to 0.
    subdiv : quads per grid cell side (a patch is 2 subdiv x 2 subdiv quads), >= 1.
    smoothing_passes : how many times the square filter of step 6 is applied (>= 0). The
        paper applies it once to a coarser mesh; with ``subdiv = 6`` (12 x 12 quads per
        patch) two passes round the creases about as much.
    tension_gain : k of the tension law ``tau = clip(k (d / d_rest - 1), -0.5, 1)``.
    keep_area : cap the twist folds (step 3) so that they give a patch back at most the
        area it lost: the length ratio across the folds is at most the patch's rest over
        current area (parallelogram of its diagonals), so a patch sheared with its threads
        kept (a raised arm's sleeve cap, area kept) does not fold into more cloth than it
        has; compression still folds. And after step 6, where a patch of the refined mesh
        holds more area than it has on the pattern (``rest_uv``; on the rest spline for
        a tube), its folds are made shallower, to about that area.

    Attributes
    ----------
    faces : (m, 3) int64 triangles of the refined mesh (counter-clockwise seen from the
        outside).
    grid_shape : (NR, NC): refined vertex (I, J) has index I * NC + J; I along the axis.
    patch_coords : (NV, 2) float64 (X, Y): the vertex position in patch units (column and
        row of patches, continuous); integers at patch corners.
    uv : (NV, 2) float64 pattern coordinates, cm.
    n_vertices : NV.

    Raises
    ------
    ValueError naming the argument for a malformed grid, non-finite points or a zero
    rest edge.

    Examples
    --------
    A flat 4 x 4 cm sheet, one patch (3 x 3 control points): at rest it stays flat;
    compressed to 70 % of its height it throws folds about 1.5 cm deep, the same in
    one :meth:`evaluate_many` pass:

    >>> u, v = np.meshgrid(np.linspace(0, 4, 3), np.linspace(0, 4, 3))
    >>> rest = np.stack([u, v, np.zeros_like(u)], axis=-1)
    >>> mesh = BucklingMesh(rest, subdiv=2)
    >>> mesh.grid_shape, mesh.n_vertices, mesh.faces.shape
    ((5, 5), 25, (32, 3))
    >>> float(np.abs(mesh.evaluate(rest)[:, 2]).max())
    0.0
    >>> V = mesh.evaluate(rest * [1, 0.7, 1])
    >>> round(float(np.ptp(V[:, 2])), 2)
    1.54
    >>> bool(np.allclose(mesh.evaluate_many(np.stack([rest, rest * [1, 0.7, 1]]))[1], V))
    True
    """

    def __init__(
        self,
        rest_points: ArrayLike,
        rest_uv: ArrayLike | None = None,
        *,
        periodic: bool = False,
        subdiv: int = 6,
        smoothing_passes: int = 2,
        tension_gain: float = 1.0,
        keep_area: bool = False,
    ):
        R = np.asarray(rest_points, dtype=np.float64)
        if R.ndim != 3 or R.shape[2] != 3:
            raise ValueError(f"rest_points must be (nr, nc, 3), got shape {R.shape}")
        nr, nc = R.shape[:2]
        if nr < 3 or nr % 2 != 1:
            raise ValueError(f"rest_points must have an odd number >= 3 of rows, got {nr}")
        if periodic and (nc < 4 or nc % 2):
            raise ValueError(f"periodic rest_points need an even number >= 4 of columns, got {nc}")
        if not periodic and (nc < 3 or nc % 2 != 1):
            raise ValueError(f"rest_points must have an odd number >= 3 of columns, got {nc}")
        if not np.all(np.isfinite(R)):
            raise ValueError("rest_points must be finite")
        if int(subdiv) != subdiv or subdiv < 1:
            raise ValueError(f"subdiv must be an integer >= 1, got {subdiv!r}")
        if int(smoothing_passes) != smoothing_passes or smoothing_passes < 0:
            raise ValueError(f"smoothing_passes must be an integer >= 0, got {smoothing_passes!r}")
        if not np.isfinite(tension_gain):
            raise ValueError("tension_gain must be finite")
        s = int(subdiv)
        self.periodic = bool(periodic)
        self.subdiv = s
        self.smoothing_passes = int(smoothing_passes)
        self.tension_gain = float(tension_gain)
        self.keep_area = bool(keep_area)
        self.length_iterations = 4
        self.control_shape = (nr, nc)
        self.n_patches = ((nr - 1) // 2, nc // 2 if periodic else (nc - 1) // 2)
        pr, pc = self.n_patches

        # Control-grid neighbours (tangents, normals): wrap or one-sided at open ends.
        j = np.arange(nc)
        if periodic:
            self._jm, self._jp, self._fu = (j - 1) % nc, (j + 1) % nc, np.full(nc, 0.5)
        else:
            self._jm, self._jp = np.maximum(j - 1, 0), np.minimum(j + 1, nc - 1)
            self._fu = np.where((j == 0) | (j == nc - 1), 1.0, 0.5)
        i = np.arange(nr)
        self._im, self._ip = np.maximum(i - 1, 0), np.minimum(i + 1, nr - 1)
        self._fv = np.where((i == 0) | (i == nr - 1), 1.0, 0.5)
        self._jl, self._jr = (j - 1) % nc, (j + 1) % nc

        # Rest lengths.
        self._rest = R.copy()
        self._L0_v = _norm(R[1:] - R[:-1])  # (nr-1, nc) axial control edges
        Ru = _norm(
            R[:, self._jr[: nc if periodic else nc - 1]] - R[:, : nc if periodic else nc - 1]
        )
        if np.any(self._L0_v <= _EPS) or np.any(Ru <= _EPS):
            raise ValueError("rest_points have a zero-length control edge")
        self._d0_u = _norm(R[:, self._jp] - R[:, self._jm])
        # White nodes and their fold depth: half the rest axial thread through them.
        self._white = (np.add.outer(np.arange(nr), np.arange(nc)) % 2) == 1
        self._white_idx = np.flatnonzero(self._white)
        Lpad = np.concatenate([self._L0_v[:1], self._L0_v, self._L0_v[-1:]], axis=0)
        self._depth = (0.5 * (Lpad[:-1] + Lpad[1:]))[self._white]
        odd = np.arange(1, nc, 2)
        self._odd_cols = odd
        # rest length of the horizontal thread left - middle - right, (nr, len(odd))
        self._L0_mid = _norm(R[:, odd] - R[:, self._jl[odd]]) + _norm(
            R[:, self._jr[odd]] - R[:, odd]
        )

        # Refined grid: NR x NC vertices.
        NR = (nr - 1) * s + 1
        ncell_u = nc if periodic else nc - 1
        NC = ncell_u * s + (0 if periodic else 1)
        self.grid_shape = (NR, NC)
        self.n_vertices = NR * NC
        I = np.arange(NR)
        J = np.arange(NC)
        ci = np.minimum(I // s, nr - 2)
        tv = I / s - ci
        cj = np.minimum(J // s, ncell_u - 1)
        tu = J / s - cj
        self._cj0, self._cj1 = cj, (cj + 1) % nc
        # The v-pass's Hermite weights, (NR, 2 nr) on the rows of C and of its tangents m.
        Hv = _hermite(tv)
        self._hermite_v = sp.csr_matrix(
            (
                Hv[[0, 2, 1, 3]].T.ravel(),
                (np.repeat(I, 4), np.stack([ci, ci + 1, nr + ci, nr + ci + 1], 1).ravel()),
            ),
            shape=(NR, 2 * nr),
        )
        self._Hu = _hermite(tu)  # (4, NC)

        X = J / (2.0 * s)
        Y = I / (2.0 * s)
        XX, YY = np.meshgrid(X, Y)
        self.patch_coords = np.stack([XX.ravel(), YY.ravel()], axis=1)
        self._fA = 0.5 * (1.0 + np.cos(2.0 * np.pi * (XX - YY))).ravel()
        self._fB = 0.5 * (1.0 + np.cos(2.0 * np.pi * (XX + YY))).ravel()

        self._build_diamond_weights(NR, NC, pr, pc)
        self._build_blend(NR, NC, ci, tv, cj, tu)
        self.faces = self._build_faces(NR, NC, ncell_u)

        # Rest spline (tau = 0 at rest) for the v-pass rest distances, rest normals.
        C0 = self._u_pass(R, np.zeros((nr, nc)))
        self._d0_v = _norm(C0[self._ip] - C0[self._im])
        self._d0_v = np.where(self._d0_v > _EPS, self._d0_v, 1.0)
        self._d0_u = np.where(self._d0_u > _EPS, self._d0_u, 1.0)
        raw = self._control_normals_raw(R)
        self._N0c = _unit(raw, np.array([0.0, 0.0, 1.0]))
        self._m0c = _NORMAL_FLOOR * _norm(raw)
        Ps0 = self._v_pass(C0, np.zeros((nr, NC)))
        raw = self._grid_normals_raw(Ps0)
        self._N0 = _unit(raw, np.array([0.0, 0.0, 1.0]))
        self._m0 = _NORMAL_FLOOR * _norm(raw)
        self._patch_rest()

        if rest_uv is None:
            uu = np.concatenate([[0.0], np.cumsum(Ru[0])])
            vv = np.concatenate([[0.0], np.cumsum(self._L0_v[:, 0])])
            UVc = np.stack(
                np.broadcast_arrays(uu[None, : nc + (1 if periodic else 0)], vv[:, None]), axis=-1
            )
        else:
            UVc = np.asarray(rest_uv, dtype=np.float64)
            if UVc.shape != (nr, nc, 2) or not np.all(np.isfinite(UVc)):
                raise ValueError(
                    f"rest_uv must be finite (nr, nc, 2) = {(nr, nc, 2)}, got {UVc.shape}"
                )
            if periodic:  # unwrap the closing column
                last = UVc[:, -1:].copy()
                last[..., 0] += UVc[:, -1:, 0] - UVc[:, -2:-1, 0]
                last[..., 1] = UVc[:, :1, 1]
                UVc = np.concatenate([UVc, last], axis=1)
        cj1u = cj + 1
        uv = (
            (1 - tv)[:, None, None]
            * ((1 - tu)[None, :, None] * UVc[ci][:, cj] + tu[None, :, None] * UVc[ci][:, cj1u])
        ) + (
            tv[:, None, None]
            * (
                (1 - tu)[None, :, None] * UVc[ci + 1][:, cj]
                + tu[None, :, None] * UVc[ci + 1][:, cj1u]
            )
        )
        self.uv = uv.reshape(-1, 2)
        # Each triangle's patch, and each patch's rest area: on the pattern (the cloth it
        # has), or on the rest spline for a tube (its unwrapped pattern has no closing
        # triangles).
        I, J = np.divmod(np.arange(len(self.faces) // 2), ncell_u * s)
        fp = (I // (2 * s)) * pc + (J // (2 * s)) % pc
        # The cells split from lower-left to upper-right (_build_faces).
        self._slash = (((J % (2 * s)) < s) == ((I % (2 * s)) < s)).reshape(NR - 1, ncell_u * s)
        if periodic:
            rest_area = _norm(_tri_cross(Ps0.reshape(-1, 3), self.faces)) / 2.0
        else:
            rest_area = np.abs(_tri_cross(self.uv, self.faces)) / 2.0
        self._A0p = np.bincount(np.concatenate([fp, fp]), rest_area, pr * pc)
        log.debug(
            "buckling mesh: %d x %d control nodes, %d x %d patches, %d vertices",
            nr,
            nc,
            pr,
            pc,
            self.n_vertices,
        )

    # ------------------------------------------------------------------ precompute
    def _node(self, i, j):
        return i * self.control_shape[1] + (j % self.control_shape[1])

    def _build_diamond_weights(self, NR, NC, pr, pc):
        s = self.subdiv
        I, J = np.meshgrid(np.arange(NR), np.arange(NC), indexing="ij")
        I, J = I.ravel(), J.ravel()
        ppr = np.minimum(I // (2 * s), pr - 1)
        ppc = np.minimum(J // (2 * s), pc - 1)
        x = J / s - 2 * ppc
        y = I / s - 2 * ppr
        # Triangles of Fig. 8c in patch coordinates (x right, y up, both 0..2).
        tris = np.array(
            [
                [(0, 0), (1, 0), (1, 1)],  # 7 8 5  } the bottom triangle 7 9 5
                [(1, 0), (2, 0), (1, 1)],  # 8 9 5  }
                [(0, 2), (1, 2), (1, 1)],  # 1 2 5  } the top triangle 1 3 5
                [(1, 2), (2, 2), (1, 1)],  # 2 3 5  }
                [(0, 2), (0, 1), (1, 1)],  # 1 4 5
                [(0, 1), (0, 0), (1, 1)],  # 4 7 5
                [(2, 2), (2, 1), (1, 1)],  # 3 6 5
                [(2, 1), (2, 0), (1, 1)],  # 6 9 5
            ],
            dtype=np.float64,
        )
        tol = 1e-9
        bottom = y <= np.minimum(x, 2 - x) + tol
        top = ~bottom & (y >= np.maximum(x, 2 - x) - tol)
        left = ~bottom & ~top & (x <= 1)
        lo = x <= 1
        k = np.where(
            bottom,
            np.where(lo, 0, 1),
            np.where(
                top,
                np.where(lo, 2, 3),
                np.where(left, np.where(y >= 1, 4, 5), np.where(y >= 1, 6, 7)),
            ),
        )
        T = tris[k]  # (NV, 3, 2)
        a, b, c = T[:, 0], T[:, 1], T[:, 2]
        det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
        px, py = x - a[:, 0], y - a[:, 1]
        wb = (px * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * py) / det
        wc = ((b[:, 0] - a[:, 0]) * py - px * (b[:, 1] - a[:, 1])) / det
        weights = np.stack([1 - wb - wc, wb, wc], axis=1)
        gi = 2 * ppr[:, None] + T[:, :, 1].astype(np.int64)
        gj = 2 * ppc[:, None] + T[:, :, 0].astype(np.int64)
        nodes = self._node(gi, gj)
        nv = len(nodes)
        self._diamond = sp.csr_matrix(
            (weights.ravel(), (np.repeat(np.arange(nv), 3), nodes.ravel())),
            shape=(nv, self.control_shape[0] * self.control_shape[1]),
        )

    def _build_blend(self, NR, NC, ci, tv, cj, tu):
        nr, nc = self.control_shape
        pr, pc = self.n_patches
        # Node <- patch averaging.
        P, di, dj = np.meshgrid(np.arange(pr * pc), np.arange(3), np.arange(3), indexing="ij")
        rows = self._node(2 * (P // pc) + di, 2 * (P % pc) + dj).ravel()
        M = sp.csr_matrix((np.ones(rows.size), (rows, P.ravel())), shape=(nr * nc, pr * pc))
        M.sum_duplicates()
        deg = np.asarray(M.sum(axis=1)).ravel()
        M = sp.diags(1.0 / np.maximum(deg, 1.0)) @ M
        # Vertex <- node bilinear weights.
        I, J = np.meshgrid(np.arange(NR), np.arange(NC), indexing="ij")
        a, b = ci[I.ravel()], cj[J.ravel()]
        t, u = tv[I.ravel()], tu[J.ravel()]
        vid = np.arange(NR * NC)
        cols = np.concatenate(
            [
                self._node(a, b),
                self._node(a, b + 1),
                self._node(a + 1, b),
                self._node(a + 1, b + 1),
            ]
        )
        vals = np.concatenate([(1 - t) * (1 - u), (1 - t) * u, t * (1 - u), t * u])
        B = sp.csr_matrix((vals, (np.tile(vid, 4), cols)), shape=(NR * NC, nr * nc))
        self._blend = (B @ M).tocsr()

    def _build_faces(self, NR, NC, ncell_u):
        s = self.subdiv
        I, J = np.meshgrid(np.arange(NR - 1), np.arange(ncell_u * s), indexing="ij")
        I, J = I.ravel(), J.ravel()
        v00 = I * NC + J % NC
        v10 = I * NC + (J + 1) % NC
        v01 = (I + 1) * NC + J % NC
        v11 = (I + 1) * NC + (J + 1) % NC
        left = (J % (2 * s)) < s
        bottom = (I % (2 * s)) < s
        slash = left == bottom  # quarter with the fold line from lower-left to upper-right
        f1 = np.where(slash[:, None], np.stack([v00, v10, v11], 1), np.stack([v00, v10, v01], 1))
        f2 = np.where(slash[:, None], np.stack([v00, v11, v01], 1), np.stack([v10, v11, v01], 1))
        return np.concatenate([f1, f2]).astype(np.int64)

    def _patch_nodes(self):
        pr, pc = self.n_patches
        p = np.arange(pr * pc)
        r0, c0 = 2 * (p // pc), 2 * (p % pc)
        return {
            k: self._node(r0 + dy, c0 + dx)
            for k, (dx, dy) in {
                1: (0, 2),
                2: (1, 2),
                3: (2, 2),
                4: (0, 1),
                5: (1, 1),
                6: (2, 1),
                7: (0, 0),
                8: (1, 0),
                9: (2, 0),
            }.items()
        }

    def _patch_rest(self):
        nd = self._patch_nodes()
        self._pn = nd
        Rf = self._rest.reshape(-1, 3)
        self._dA0 = _norm(Rf[nd[3]] - Rf[nd[7]])
        self._dB0 = _norm(Rf[nd[1]] - Rf[nd[9]])
        self._S0 = 0.5 * _norm(_cross(Rf[nd[3]] - Rf[nd[7]], Rf[nd[1]] - Rf[nd[9]]))
        pr, pc = self.n_patches
        nc = self.control_shape[1]
        rr = 2 * (np.arange(pr * pc) // pc)
        cc = 2 * (np.arange(pr * pc) % pc)
        self._vrows = np.stack([rr, rr, rr, rr + 1, rr + 1, rr + 1], 1)
        self._vcols = np.stack([cc, cc + 1, cc + 2, cc, cc + 1, cc + 2], 1) % nc
        self._Lv0_patch = self._L0_v[self._vrows, self._vcols].sum(axis=1)

    # ------------------------------------------------------------------ evaluation
    # Written for points with any leading axes (..., nr, nc, 3): a stack of meshes of one
    # topology (:meth:`stack`) evaluates in one pass with its per-mesh constants stacked.
    def _control_normals_raw(self, P):
        du = np.take(P, self._jp, axis=-2) - np.take(P, self._jm, axis=-2)
        dv = np.take(P, self._ip, axis=-3) - np.take(P, self._im, axis=-3)
        return _cross(du, dv)

    def _grid_normals_raw(self, Ps):
        return _cross(_central(Ps, -2, self.periodic), _central(Ps, -3, False))

    @staticmethod
    def _along(A, X, axis):
        """The (m, n) sparse A applied to X over its (negative) ``axis`` of length n."""
        Xt = np.moveaxis(X, axis, 0)
        Y = A @ Xt.reshape(Xt.shape[0], -1)
        return np.ascontiguousarray(np.moveaxis(Y.reshape(A.shape[0], *Xt.shape[1:]), 0, axis))

    def _tension(self, d, d0):
        return np.clip(self.tension_gain * (d / d0 - 1.0), -0.5, 1.0)

    def _u_pass(self, P, tau):
        m = ((1.0 - tau) * self._fu)[..., None] * (
            np.take(P, self._jp, axis=-2) - np.take(P, self._jm, axis=-2)
        )
        H = self._Hu
        return (
            H[0][:, None] * np.take(P, self._cj0, axis=-2)
            + H[1][:, None] * np.take(m, self._cj0, axis=-2)
            + H[2][:, None] * np.take(P, self._cj1, axis=-2)
            + H[3][:, None] * np.take(m, self._cj1, axis=-2)
        )

    def _v_pass(self, C, tau):
        m = ((1.0 - tau) * self._fv[:, None])[..., None] * (
            np.take(C, self._ip, axis=-3) - np.take(C, self._im, axis=-3)
        )
        return self._along(self._hermite_v, np.concatenate([C, m], axis=-3), -3)

    def _smooth(self, G):
        # Padding an open border by linear extrapolation (2 g0 - g1) makes the filter
        # return the border value itself, so the border rows / columns are kept as they are.
        out = G
        for _ in range(self.smoothing_passes):
            nxt = out.copy()
            nxt[..., 1:-1, :, :] = (
                0.25 * (out[..., :-2, :, :] + out[..., 2:, :, :]) + 0.5 * out[..., 1:-1, :, :]
            )
            out = nxt
            if self.periodic:
                out = 0.25 * (np.roll(out, 1, -2) + np.roll(out, -1, -2)) + 0.5 * out
            else:
                nxt = out.copy()
                nxt[..., 1:-1, :] = (
                    0.25 * (out[..., :-2, :] + out[..., 2:, :]) + 0.5 * out[..., 1:-1, :]
                )
                out = nxt
        return out

    def _gain(self, Vraw, base, D):
        """Per-vertex k such that the axial threads of ``base + k D`` over each patch row
        are as long as those of ``Vraw``: Newton per (patch row, refined column), k in
        [0, 5], then interpolated linearly along the axis between patch-row centres."""
        pr = self.n_patches[0]
        s2 = 2 * self.subdiv
        lead = Vraw.shape[:-3]
        NR, NC = Vraw.shape[-3:-1]
        blocks = (*lead, pr, s2, NC)
        target = _norm(np.diff(Vraw, axis=-3)).reshape(blocks).sum(axis=-2)
        dB = np.diff(base, axis=-3).reshape(blocks + (3,))
        dD = np.diff(D, axis=-3).reshape(blocks + (3,))
        # |dB + k dD|^2 = bb + k (2 bd + k dd): the Newton steps need three dot products only.
        bb = np.einsum("...k,...k->...", dB, dB)
        bd = np.einsum("...k,...k->...", dB, dD)
        dd = np.einsum("...k,...k->...", dD, dD)
        k = np.ones((*lead, pr, 1, NC))
        bd2 = 2.0 * bd
        # Damped (Levenberg-Marquardt) steps: where the gain hardly changes the length (a
        # smooth patch, almost no detail to scale) k stays near 1 instead of jumping
        # between its bounds on float noise, so V is a Lipschitz function of the controls.
        eps2 = (_GAIN_DAMPING * target) ** 2
        for _ in range(self.length_iterations):
            kdd = k * dd
            seg = np.sqrt(np.maximum(bb + k * (bd2 + kdd), 0.0))
            dseg = ((bd + kdd) / np.maximum(seg, _EPS)).sum(axis=-2)
            step = (target - seg.sum(axis=-2)) * dseg / (dseg * dseg + eps2 + _EPS)
            k = np.minimum(np.maximum(k + step[..., None, :], 0.0), _K_MAX)  # np.clip
        centres = s2 * np.arange(pr) + 0.5 * s2
        I = np.arange(NR)
        if pr == 1:
            return np.broadcast_to(k[..., 0, :, :], Vraw.shape[:-1])
        pos = np.clip(np.searchsorted(centres, I) - 1, 0, pr - 2)
        t = np.clip((I - centres[pos]) / s2, 0.0, 1.0)[:, None]
        return (1 - t) * k[..., pos, 0, :] + t * k[..., pos + 1, 0, :]

    def _smooth_keep_length(self, Vraw):
        """Step 6: the square filter S, then the thread length it took restored.

        The filter rounds the folds' creases, which alone shortens the axial threads by
        10-40 % at strong compression (the paper's buckling mesh keeps thread lengths).
        We add back the filtered surface's own fine detail, ``V = S(P') + k (S(P') -
        S(S(P')))`` with a gain k in [0, 5], solved by Newton per patch row and refined
        column so that the axial threads over each patch row are as long as before
        filtering, and interpolated linearly along the axis between patch rows. This
        restores the folds' amplitude without moving the surface's mean and without
        bringing back the kinks.
        """
        if self.smoothing_passes == 0:
            return Vraw
        Vs = self._smooth(Vraw)
        D = Vs - self._smooth(Vs)
        k = self._gain(Vraw, Vs, D)
        return Vs + k[..., None] * D

    def _check_points(self, points) -> NDArray[np.float64]:
        P = np.asarray(points, dtype=np.float64)
        nr, nc = self.control_shape
        if P.shape == (nr * nc, 3):
            P = P.reshape(nr, nc, 3)
        if P.shape != (nr, nc, 3):
            raise ValueError(
                f"control_points must be ({nr}, {nc}, 3) or ({nr * nc}, 3), got {P.shape}"
            )
        if not np.all(np.isfinite(P)):
            raise ValueError("control_points must be finite")
        return P

    def evaluate_modes(self, control_points: ArrayLike) -> BucklingModes:
        """Evaluate the buckling mesh and return every intermediate (steps 1-6).

        Parameters
        ----------
        control_points : (nr, nc, 3) or (nr * nc, 3) float, cm: the posed control points.
        """
        return self._modes(self._check_points(control_points).copy())

    def _modes(self, P, normals=None):
        """Steps 1-6 on P (..., nr, nc, 3) (modified in place); ``normals``: optional
        reference normals (see :meth:`evaluate_many`)."""
        lead = P.shape[:-3]
        nr, nc = self.control_shape
        NR, NC = self.grid_shape

        raw = self._control_normals_raw(P)
        if normals is not None:
            # The control mesh's own normal, plus the reference at its rest magnitude: on
            # a smooth mesh about the same direction, where the mesh crumples and its own
            # normal swings or flips, the reference's.
            raw = raw + (self._m0c / _NORMAL_FLOOR)[..., None] * normals
        Nc = _soft_unit(raw, self._m0c)

        # Step 4: axis-aligned folds, middle columns pushed out to keep horizontal threads.
        odd = self._odd_cols
        left, right = np.take(P, self._jl[odd], axis=-2), np.take(P, self._jr[odd], axis=-2)
        d = _norm(right - left)
        # Along the reference normal where one is given: the control mesh's own turns fast
        # where it crumples (an armpit), and the rise, up to half a thread, with it.
        Nodd = np.take(Nc if normals is None else normals, odd, axis=-2)
        h_now = np.einsum("...k,...k->...", np.take(P, odd, axis=-2) - 0.5 * (left + right), Nodd)
        h_new = np.sqrt(np.maximum(0.25 * (self._L0_mid**2 - d**2), 0.0))
        delta = np.maximum(h_new - h_now, 0.0)
        P[..., odd, :] += delta[..., None] * Nodd

        # Step 1: cardinal spline with distance-dependent tension.
        tau_u = self._tension(
            _norm(np.take(P, self._jp, axis=-2) - np.take(P, self._jm, axis=-2)), self._d0_u
        )
        C = self._u_pass(P, tau_u)
        tau_v = self._tension(
            _norm(np.take(C, self._ip, axis=-3) - np.take(C, self._im, axis=-3)), self._d0_v
        )
        Ps = self._v_pass(C, tau_v)

        # Step 2: diamond mode on the six triangles of the black points.
        Qf = P.reshape(*lead, nr * nc, 3).copy()
        Ncf = Nc.reshape(*lead, nr * nc, 3)
        Qf[..., self._white_idx, :] -= self._depth[..., None] * np.take(
            Ncf, self._white_idx, axis=-2
        )
        Pd = self._along(self._diamond, Qf, -2)

        Pf = P.reshape(*lead, nr * nc, 3)
        nd = self._pn
        Lv = _norm(P[..., 1:, :, :] - P[..., :-1, :, :])
        s_ax = Lv[..., self._vrows, self._vcols].sum(axis=-1) / self._Lv0_patch
        alpha_p = np.sqrt(1.0 - np.minimum(s_ax, 1.0) ** 2)

        # Step 3: twist mode, per patch.
        U = np.take(Pf, nd[6], axis=-2) - np.take(Pf, nd[4], axis=-2)
        V = np.take(Pf, nd[2], axis=-2) - np.take(Pf, nd[8], axis=-2)
        Np = np.take(Ncf, nd[5], axis=-2)
        nU, nV = _norm(U), _norm(V)
        Uh = U / np.maximum(nU, _EPS)[..., None]
        Vp = _cross(Np, Uh)
        theta = np.arctan2(np.einsum("...k,...k->...", V, Uh), np.einsum("...k,...k->...", V, Vp))
        dA_vec = np.take(Pf, nd[3], axis=-2) - np.take(Pf, nd[7], axis=-2)
        dB_vec = np.take(Pf, nd[1], axis=-2) - np.take(Pf, nd[9], axis=-2)
        dA, dB = _norm(dA_vec), _norm(dB_vec)
        eA, eB = dA / self._dA0, dB / self._dB0
        ok = (nU > _EPS) & (nV > _EPS) & (dA > _EPS) & (dB > _EPS)
        ratio = np.where(theta > 0, eA / np.maximum(eB, _EPS), eB / np.maximum(eA, _EPS))
        ratio = np.sqrt(np.maximum(ratio, 1.0))
        if self.keep_area:
            S = 0.5 * _norm(_cross(dA_vec, dB_vec))
            ratio = np.minimum(ratio, np.maximum(self._S0 / np.maximum(S, _EPS), 1.0))
        spacing = np.where(
            theta > 0,
            _norm(_cross(dA_vec, np.take(Pf, nd[9], axis=-2) - np.take(Pf, nd[7], axis=-2)))
            / np.maximum(dA, _EPS),
            _norm(_cross(dB_vec, np.take(Pf, nd[7], axis=-2) - np.take(Pf, nd[9], axis=-2)))
            / np.maximum(dB, _EPS),
        )
        m = np.interp(ratio, _RATIO_TABLE, _M_TABLE)
        h = np.where(ok, m * spacing / np.pi, 0.0)
        hA = np.where(theta > 0, h, 0.0)
        hB = np.where(theta < 0, h, 0.0)

        coef = self._along(self._blend, np.stack([alpha_p, hA, hB], axis=-1), -2)
        alpha, beta = coef[..., 0], coef[..., 1] * self._fA + coef[..., 2] * self._fB

        Ns = _soft_unit(self._grid_normals_raw(Ps), self._m0).reshape(*lead, NR * NC, 3)
        Psf = Ps.reshape(*lead, NR * NC, 3)
        Dt = beta[..., None] * Ns
        Vout = Psf + alpha[..., None] * (Pd - Psf) + Dt  # step 5
        Vout = self._smooth_keep_length(Vout.reshape(*lead, NR, NC, 3))  # step 6
        Vout = Vout.reshape(*lead, NR * NC, 3)
        if self.keep_area:
            Vout = self._cap_area(Vout, Psf)
        return BucklingModes(Vout, Psf, Pd, Dt, Ns, alpha, beta, P)

    def _patch_areas(self, X):
        """(..., pr * pc) areas of the refined triangles of each patch of X (..., NV, 3),
        by slices of the vertex grid (the triangles of :meth:`_build_faces`)."""
        NR, NC = self.grid_shape
        pr, pc = self.n_patches
        s = self.subdiv
        G = X.reshape(*X.shape[:-2], NR, NC, 3)
        if self.periodic:
            G = np.concatenate([G, G[..., :1, :]], axis=-2)
        a, b = G[..., :-1, :-1, :], G[..., :-1, 1:, :]
        c, d = G[..., 1:, :-1, :], G[..., 1:, 1:, :]
        ba, ca, da = b - a, c - a, d - a
        slashed = _norm(_cross(ba, da)) + _norm(_cross(da, ca))
        other = _norm(_cross(ba, ca)) + _norm(_cross(d - b, c - b))
        area = 0.5 * np.where(self._slash, slashed, other)
        return (
            area.reshape(*area.shape[:-2], pr, 2 * s, pc, 2 * s)
            .sum(axis=(-3, -1))
            .reshape(*area.shape[:-2], pr * pc)
        )

    def _cap_area(self, V, Ps):
        """``keep_area``: folds that give a patch about the cloth it has at rest, no more.
        Per patch, with A, A_s and A_0 the areas of the folded surface V, of the spline
        P_s under it and at rest: where A > A_0, the folds' displacement ``V - P_s`` is
        scaled by ``sqrt((A_0 - A_s) / (A - A_s))`` (clipped to [0, 1]; a fold's extra
        area grows about as its amplitude squared), interpolated to the vertices as the
        modes' coefficients are (so a patch next to an unscaled one keeps a little
        more). Where the patch is compressed its folds stay; where they would give back
        more than the compression took (several modes over one patch, step 6's gain)
        they are made shallower. Continuous in V (no switch: the scale is 1 where
        A = A_0)."""
        A, A_s = self._patch_areas(np.stack([V, Ps]))  # one pass for both
        A_0 = self._A0p
        k = np.sqrt(np.clip((A_0 - A_s) / np.maximum(A - A_s, _EPS), 0.0, 1.0))
        k = np.where(A > A_0, k, 1.0)
        kv = self._along(self._blend, k[..., None], -2)[..., 0]
        return Ps + kv[..., None] * (V - Ps)

    # Per-mesh constants of the evaluation (the rest is the topology's).
    _STACKED = (
        "_N0c",
        "_m0c",
        "_L0_mid",
        "_d0_u",
        "_d0_v",
        "_depth",
        "_Lv0_patch",
        "_dA0",
        "_dB0",
        "_S0",
        "_N0",
        "_m0",
        "_A0p",
    )

    def _topology(self):
        return (
            self.control_shape,
            self.periodic,
            self.subdiv,
            self.smoothing_passes,
            self.tension_gain,
            self.length_iterations,
            self.keep_area,
        )

    @classmethod
    def stacks(cls, meshes: list[BucklingMesh]) -> list[tuple[list[int], BucklingMesh]]:
        """The meshes grouped by topology, in order of first appearance: ``(indices,
        stack(those meshes))`` per group, for :meth:`evaluate_many`."""
        groups: dict[tuple, list[int]] = {}
        for i, m in enumerate(meshes):
            groups.setdefault(m._topology(), []).append(i)
        return [(idx, cls.stack([meshes[i] for i in idx])) for idx in groups.values()]

    @classmethod
    def stack(cls, meshes: list[BucklingMesh]) -> BucklingMesh:
        """One object evaluating several meshes of the same topology (control shape,
        periodicity, subdiv, filter, tension) at once: ``stack(ms).evaluate_many(P)`` with
        P (len(ms), nr, nc, 3) gives, mesh by mesh, what each ``evaluate`` gives."""
        first = meshes[0]
        if any(m._topology() != first._topology() for m in meshes):
            raise ValueError("stack: the meshes differ in topology")
        out = copy.copy(first)
        for name in cls._STACKED:
            setattr(out, name, np.stack([getattr(m, name) for m in meshes]))
        return out

    @property
    def rest_normals(self) -> NDArray[np.float64]:
        """(nr, nc, 3) unit normals of the rest control mesh (outside of the fabric)."""
        return self._N0c.copy()

    def evaluate_many(
        self, control_points: ArrayLike, normals: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """Refined vertices (..., NV, 3) for control points (..., nr, nc, 3) in one pass:
        several poses of this mesh, or on a :meth:`stack` one set per stacked mesh (the
        leading axis then has their number). The same numbers as :meth:`evaluate` each.

        ``normals``: optional (..., nr, nc, 3) unit reference normals of the posed control
        mesh (e.g. :attr:`rest_normals` carried by the skinning). The normal along which
        the white points fold (step 2) and the middle columns rise (step 4) is then the
        control mesh's own plus the reference, so that it turns continuously with the
        pose where the control mesh crumples (its own normal would flip there)."""
        if normals is not None:
            Nr = np.asarray(normals, dtype=np.float64)
            if Nr.shape != np.shape(control_points) or not np.all(np.isfinite(Nr)):
                raise ValueError(f"normals must be finite, shaped as control_points: {Nr.shape}")
            normals = Nr
        P = np.array(control_points, dtype=np.float64)
        if P.ndim < 4 or P.shape[-3:] != (*self.control_shape, 3):
            raise ValueError(
                f"control_points must be (..., {self.control_shape[0]}, "
                f"{self.control_shape[1]}, 3), got {P.shape}"
            )
        if not np.all(np.isfinite(P)):
            raise ValueError("control_points must be finite")
        return self._modes(P, normals).V

    def evaluate(self, control_points: ArrayLike) -> NDArray[np.float64]:
        """Refined buckling-mesh vertices for posed control points (Sec. 5.3, steps 1-6).

        Parameters
        ----------
        control_points : (nr, nc, 3) or (nr * nc, 3) float, cm.

        Returns
        -------
        (NV, 3) float64, cm; triangles in :attr:`faces`.
        """
        return self.evaluate_modes(control_points).V
