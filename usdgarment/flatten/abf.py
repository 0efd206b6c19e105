"""ABF++ unfolding of one garment panel into its sewing pattern (paper Sec. 4.4).

Sheffer, Lévy, Mogilnitsky, Bogomyakov, "ABF++: fast and robust angle based flattening",
ACM TOG 24(2), 2005 (SLMB05), building on Sheffer & de Sturler's ABF (2001).
"""

import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from usdgarment.flatten._border import refine
from usdgarment.flatten._layout import (
    far_pair,
    layout_by_propagation,
    layout_from_angles,
    place,
    tutte,
)
from usdgarment.flatten._mesh import DiskTopology, check_panel, corner_angles, signed_areas
from usdgarment.flatten._solve import SPDSolver, one_blas_thread

log = logging.getLogger(__name__)

__all__ = ["ABFInfo", "abf", "true_size"]

# KKT residual (radians) below which the angles are laid out by propagation: its error
# grows with the residual times the search depth (at most a few hundred triangles).
_PROPAGATE_BELOW = 1e-8


@dataclass(frozen=True)
class ABFInfo:
    """How ``abf`` got its pattern.

    Attributes
    ----------
    method : "abf++" (converged angles), "abf++ (not converged)" (the best angles after
        ``max_iterations``, used because they still give a flip-free layout), "lscm"
        (layout from the 3D angles, SLMB05 Sec. 5 with beta = 3D angles) or "tutte"
        (convex, always flip-free) when the earlier ones flipped a triangle.
    iterations : Newton iterations done.
    residual : KKT residual (radians) of the returned angles: max of |constraints| and
        |grad L| / (2 w) (the lowest seen over the iterations).
    converged : residual <= tolerance.
    clamped : optimal angles raised to ``min_angle`` or lowered to pi - ``min_angle``.
    angles : (3m,) flattened corner angles (radians), corner ``3 t + k`` = ``F[t, k]``.

    Examples
    --------
    >>> import numpy as np
    >>> UV, info = abf([[0, 0, 0], [2, 0, 0], [0, 1, 1]], [[0, 1, 2]], return_info=True)
    >>> info.method, info.converged, bool(np.isclose(info.angles.sum(), np.pi))
    ('abf++', True, True)
    """

    method: str
    iterations: int
    residual: float
    converged: bool
    clamped: int
    angles: NDArray[np.float64]


def _check_direction(direction) -> NDArray[np.float64] | None:
    if direction is None:
        return None
    d = np.asarray(direction, dtype=np.float64)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or not np.linalg.norm(d) > 0:
        raise ValueError(f"direction must be a finite non-zero (3,) vector, got {direction!r}")
    return d


def _check_sewn(sewn, n: int) -> NDArray[np.int64] | None:
    if sewn is None:
        return None
    held = np.asarray(sewn)
    if held.size and (
        held.ndim != 2
        or held.shape[1] != 2
        or not np.issubdtype(held.dtype, np.integer)
        or held.min() < 0
        or held.max() >= n
    ):
        raise ValueError(f"sewn must be a (k,2) int array of vertex pairs of V, got {sewn!r}")
    return held.reshape(-1, 2).astype(np.int64)


def _optimal_angles(phi, topo, min_angle):
    """Clamped 3D angles, rescaled to sum to 2 pi around interior vertices (ABF, Sheffer &
    de Sturler 2001)."""
    beta = np.clip(phi, min_angle, np.pi - min_angle)
    clamped = int(np.count_nonzero(beta != phi))
    wheel = np.bincount(topo.corner_vertex, weights=beta, minlength=topo.n)
    scale = np.where(topo.boundary, 1.0, 2 * np.pi / np.where(wheel > 0, wheel, 1.0))
    return beta * scale[topo.corner_vertex], clamped


def _constraints(alpha, topo):
    """(C1, C2): triangle sums - pi (m,), then wheel sums - 2 pi and log-sine (planarity)
    residuals at the interior vertices (2k,)."""
    n, inner = topo.n, topo.interior
    c1 = alpha.reshape(-1, 3).sum(1) - np.pi
    wheel = np.bincount(topo.corner_vertex, weights=alpha, minlength=n)[inner] - 2 * np.pi
    ls = np.log(np.sin(alpha))
    length = (
        np.bincount(topo.next_of, weights=ls, minlength=n)
        - np.bincount(topo.prev_of, weights=ls, minlength=n)
    )[inner]
    return c1, np.concatenate([wheel, length])


class _VertexJacobian:
    """J2, the Jacobian of the interior-vertex constraints (2k x 3m), and its transpose.

    The pattern is fixed (rows: wheel then log-sine constraints; a corner's column holds
    its wheel row and the log-sine rows of the two other vertices of its triangle, so no
    entry repeats): both CSR structures are built once and each call only gathers the
    values into them.
    """

    def __init__(self, topo):
        k = len(topo.interior)
        c = np.arange(3 * topo.m)
        rw, rn, rp = topo.row[topo.corner_vertex], topo.row[topo.next_of], topo.row[topo.prev_of]
        self.mw, self.mn, self.mp = rw >= 0, rn >= 0, rp >= 0
        rows = np.concatenate([rw[self.mw], k + rn[self.mn], k + rp[self.mp]])
        cols = np.concatenate([c[self.mw], c[self.mn], c[self.mp]])
        self.shape = (2 * k, 3 * topo.m)
        self.ones = np.ones(np.count_nonzero(self.mw))
        # Entry numbers (1-based, exact in float64) give each CSR slot its source entry.
        label = np.arange(1, len(rows) + 1, dtype=np.float64)
        pat = sp.csr_matrix((label, (rows, cols)), shape=self.shape)
        patT = sp.csr_matrix((label, (cols, rows)), shape=self.shape[::-1])
        self.csr = (pat.indices, pat.indptr, pat.data.astype(np.int64) - 1)
        self.csrT = (patT.indices, patT.indptr, patT.data.astype(np.int64) - 1)

    def __call__(self, alpha):
        """(J2, J2^T) as CSR matrices at the angles ``alpha``."""
        cot = 1.0 / np.tan(alpha)
        data = np.concatenate([self.ones, cot[self.mn], -cot[self.mp]])
        (ind, ptr, src), (indT, ptrT, srcT) = self.csr, self.csrT
        return (
            sp.csr_matrix((data[src], ind, ptr), shape=self.shape),
            sp.csr_matrix((data[srcT], indT, ptrT), shape=self.shape[::-1]),
        )


def _solve_angles(beta, topo, max_iterations, tolerance):
    """Newton iterations on the ABF Lagrangian with the ABF++ reduced system (SLMB05).

    Minimise E = sum w (alpha - beta)^2, w = 1 / beta^2, subject to C1 (triangle sums),
    C2 (wheel sums and log-sine planarity at interior vertices). Each Newton step on
    L = E + mu1.C1 + mu2.C2 solves

        [Lam  J1^T J2^T] [d_alpha]   [-grad E]
        [J1   0    0   ] [mu1    ] = [-C1    ]
        [J2   0    0   ] [mu2    ]   [-C2    ]

    for the new multipliers. Lam, the Hessian of L in alpha, is diagonal because every
    constraint is a sum of one-angle terms (the log form of the sine constraint makes this
    exact, where SLMB05's product form drops off-diagonal terms). Eliminating d_alpha and
    then the diagonal block D = J1 Lam^-1 J1^T leaves SLMB05's small system in mu2 alone,
    ``J2 Q J2^T mu2 = r`` with Q = Lam^-1 - Lam^-1 J1^T D^-1 J1 Lam^-1 (3x3 blocks), a
    sparse symmetric positive definite system: factored on the first step, then solved by
    conjugate gradients preconditioned with the last factorisation (refactored when those
    do not converge in a few iterations).
    """
    m = topo.m
    k = len(topo.interior)
    w = 1.0 / beta**2
    J2of = _VertexJacobian(topo)
    # Q's CSR structure: 3x3 blocks on the diagonal, stored row-major.
    qc = 3 * np.repeat(np.arange(m), 9) + np.tile(np.arange(3), 3 * m)
    qptr = np.arange(0, 9 * m + 1, 3)
    alpha = beta.copy()
    solver = None  # the reduced system's last factorisation (its order: one pattern)
    factored = 0
    mu1 = np.zeros(m)
    mu2 = np.zeros(2 * k)
    residual = np.inf
    best = (np.inf, alpha)
    it = 0
    for it in range(max_iterations + 1):
        c1, c2 = _constraints(alpha, topo)
        J2, J2T = J2of(alpha)
        g = 2.0 * w * (alpha - beta)
        grad = g + np.repeat(mu1, 3) + J2T @ mu2
        residual = max(
            np.abs(c1).max(), np.abs(c2).max() if k else 0.0, np.abs(grad / (2 * w)).max()
        )
        if residual < best[0]:
            best = (residual, alpha)
        if residual <= tolerance or it == max_iterations:
            break
        s2 = np.sin(alpha) ** 2
        mus = mu2[k:]
        hn = np.zeros(3 * m)
        hn[J2of.mn] -= mus[topo.row[topo.next_of][J2of.mn]]
        hn[J2of.mp] += mus[topo.row[topo.prev_of][J2of.mp]]
        lam = np.maximum(2.0 * w + hn / s2, w)
        li = 1.0 / lam
        D = li.reshape(m, 3).sum(1)
        y = g * li
        r1 = c1 - y.reshape(m, 3).sum(1)
        if k:
            lb = li.reshape(m, 3)
            Qb = (
                np.einsum("ti,ij->tij", lb, np.eye(3))
                - lb[:, :, None] * lb[:, None, :] / D[:, None, None]
            )
            Q = sp.csr_matrix((Qb.ravel(), qc, qptr), shape=(3 * m, 3 * m))
            z = li * np.repeat(r1 / D, 3)
            rhs = c2 - J2 @ (y + z)
            new = None
            if solver is not None:
                # The last factorisation preconditions conjugate gradients on this step's
                # system (S x computed as J2 (Q (J2^T x)), S never formed); refactor only
                # when that does not converge in a few iterations.
                # Far from the solution the step need not be exact (inexact Newton with
                # a forcing term of order residual^2, which keeps quadratic convergence).
                rtol = max(1e-11, min(1e-4, 0.1 * residual**2))
                new = _pcg(_Product(J2, Q, J2T), rhs, solver.solve, mu2, rtol=rtol)
            if new is None:
                solver = SPDSolver(J2 @ Q @ J2T, None if solver is None else solver.order)
                new = solver.solve(rhs)
                factored += 1
            mu2 = new
            j2mu = J2T @ mu2
        else:
            j2mu = np.zeros(3 * m)
        mu1 = (r1 - (j2mu * li).reshape(m, 3).sum(1)) / D
        step = -(g + np.repeat(mu1, 3) + j2mu) * li
        # Keep every angle inside (0, pi): shorten the step before it leaves.
        lo, hi = 0.1 * alpha, alpha + 0.9 * (np.pi - alpha)
        with np.errstate(divide="ignore", invalid="ignore"):
            lim = np.where(
                step < 0, (lo - alpha) / step, np.where(step > 0, (hi - alpha) / step, np.inf)
            )
        s = min(1.0, float(lim.min()))
        log.debug("it %d residual %.3g step %.3g", it, residual, s)
        alpha = alpha + s * step
    log.debug("abf: %d Newton steps, %d factorisations", it, factored)
    # Without convergence the iterates may wander: keep the one nearest to a KKT point.
    return best[1], it, float(best[0])


class _Product:
    """x -> A (B (C x)) for sparse A, B, C."""

    def __init__(self, A, B, C):
        self.A, self.B, self.C = A, B, C

    def __call__(self, x):
        return self.A @ (self.B @ (self.C @ x))


def _pcg(matvec, b, precondition, x0, *, rtol=1e-11, max_iterations=8):
    """Preconditioned conjugate gradients on the SPD system ``matvec(x) = b`` from ``x0``;
    None unless |b - matvec(x)| <= rtol |b| within ``max_iterations``. (np.dot: the
    1-D ``@`` goes through threaded BLAS, ten times slower here on a loaded machine.)"""
    x = x0.copy()
    r = b - matvec(x)
    bound = rtol * float(np.linalg.norm(b))
    z = precondition(r)
    p = z.copy()
    rz = float(np.dot(r, z))
    for _ in range(max_iterations):
        if np.linalg.norm(r) <= bound:
            return x
        Ap = matvec(p)
        a = rz / float(np.dot(p, Ap))
        x += a * p
        r -= a * Ap
        z = precondition(r)
        rz, rz_old = float(np.dot(r, z)), rz
        p = z + (rz / rz_old) * p
    return x if np.linalg.norm(r) <= bound else None


def abf(
    V: ArrayLike,
    F: ArrayLike,
    *,
    max_iterations: int = 30,
    tolerance: float = 1e-10,
    min_angle: float = np.radians(1.0),
    direction: ArrayLike | None = None,
    border_lengths: bool = False,
    sewn: ArrayLike | None = None,
    true_area: bool = True,
    return_info: bool = False,
) -> NDArray[np.float64] | tuple[NDArray[np.float64], ABFInfo]:
    """Unfold one disk-topology panel into the plane with ABF++ (paper Sec. 4.4, SLMB05).

    The unknowns are the 3m corner angles alpha of the pattern. ABF minimises
    ``E = sum_c (alpha_c - beta_c)^2 / beta_c^2`` over corners c, where beta are the
    optimal angles: the 3D angles, clamped to [min_angle, pi - min_angle] for
    near-degenerate triangles (the count is logged and reported) and, around each
    interior vertex, scaled to sum to 2 pi. Constraints: every triangle's angles sum to
    pi; at each interior vertex the wheel sums to 2 pi and the sine (planarity)
    constraint ``sum log sin alpha_next - sum log sin alpha_prev = 0`` holds (the ABF
    constraints of SLMB05, the sine one in log form). Boundary vertices, including the two
    lips of every dart slit, carry no vertex constraint, so darts open as wedges. Newton
    steps on the Lagrangian use the ABF++ reduced system (see ``_solve_angles``).
    Positions follow from converged angles (KKT residual at most 1e-8 rad) triangle by
    triangle along a breadth-first tree of the faces, without a linear solve (the angles
    are consistent, so the layout is exact to round-off; ``layout_by_propagation``), and
    otherwise from the least-squares reconstruction of SLMB05 Sec. 5 with two pinned
    vertices, which spreads the inconsistency of unconverged angles.

    The pattern is then scaled so its area equals the 3D area, its area centroid is put at
    the origin and it is rotated so that ``direction`` (or, without it, the pattern's
    principal axis) points along +y. Triangles keep the orientation of ``F``: a triangle
    counter-clockwise seen from its normal side is counter-clockwise in the pattern.

    If the angles do not converge within ``max_iterations``, a warning is logged and the
    best angles are still used when their layout has no flipped triangle; otherwise (or on
    a flipped layout) the pattern falls back to the layout from the 3D angles (LSCM-like),
    then to a Tutte embedding, which never flips. ``return_info`` tells which was used.

    With ``border_lengths=True`` the layout is then refined so that every sewn border
    edge (``sewn``; without it, every border edge) keeps its 3D length and, with
    ``true_area``, the pattern keeps the 3D area (an as-rigid-as-possible local/global
    iteration with a heavily weighted border-length term and one scale of the triangles'
    rest shapes solved for the area, ``usdgarment.flatten._border``): the two sides of a
    seam of a nearly developable garment then come out the same length and the piece true
    size, which ABF++ alone does not give (its near-conformal scale drifts along the
    border by a few percent, Sec. 4.4), and holding the border alone does not give either
    (the interior area drifts: a piece of positive curvature comes out small). ``method``
    gets " + border + area". Where the area cannot be held without flipping a triangle (a
    border held all round that encloses less than the 3D area) the border alone is held
    (" + border", no area rescale); a refinement that flips even so is dropped; both with a
    warning.

    Parameters
    ----------
    V : (n,3) float array, panel vertices in cm; every vertex used by ``F``.
    F : (m,3) int array, triangles of one connected, consistently oriented disk (a dart
        is a slit: its edges are boundary edges).
    max_iterations : Newton iterations at most.
    tolerance : KKT residual (radians) below which the angles count as converged.
    min_angle : smallest optimal angle (radians), for near-degenerate triangles.
    direction : optional (3,) vector (e.g. the grain / body-part axis) to point along +y.
    border_lengths : refine the layout so that border (seam) edges keep their 3D lengths.
    sewn : optional (k,2) int array, vertex pairs of the border edges that are sewn (seams,
        dart legs), the ones ``border_lengths`` holds; the rest of the border is free.
    true_area : with ``border_lengths``, also hold the pattern area at the 3D area.
    return_info : also return an ``ABFInfo``.

    Returns
    -------
    UV : (n,2) float64, pattern positions in the units of V (cm), true size.
    info : ``ABFInfo``, only with ``return_info=True``.

    Raises
    ------
    ValueError
        On malformed arrays or when ``F`` is not a disk (closed, holes, several parts,
        non-manifold or inconsistently oriented).

    Examples
    --------
    A half cylinder of radius 5 cm (64 triangles) is developable: it unrolls with every
    edge at its 3D length and every triangle counter-clockwise.

    >>> import numpy as np
    >>> t, y = np.meshgrid(np.linspace(0, np.pi, 9), np.linspace(0, 8, 5), indexing="ij")
    >>> V = np.c_[5 * np.cos(t.ravel()), y.ravel(), 5 * np.sin(t.ravel())]
    >>> a = (np.arange(8)[:, None] * 5 + np.arange(4)).ravel()
    >>> F = np.r_[np.c_[a, a + 5, a + 6], np.c_[a, a + 6, a + 1]]
    >>> from usdgarment.geometry import signed_areas
    >>> UV, info = abf(V, F, return_info=True)
    >>> UV.shape, info.method, info.converged
    ((45, 2), 'abf++', True)
    >>> E = F[:, [0, 1]]
    >>> ratio = np.linalg.norm(np.diff(UV[E], axis=1), axis=2) / np.linalg.norm(
    ...     np.diff(V[E], axis=1), axis=2)
    >>> bool(np.allclose(ratio, 1)), bool((signed_areas(F, UV) > 0).all())
    (True, True)
    """
    with one_blas_thread():
        return _abf(
            V,
            F,
            max_iterations,
            tolerance,
            min_angle,
            direction,
            border_lengths,
            sewn,
            true_area,
            return_info,
        )


def _abf(
    V,
    F,
    max_iterations,
    tolerance,
    min_angle,
    direction,
    border_lengths,
    sewn,
    true_area,
    return_info,
):
    V, F = check_panel(V, F)
    if not (isinstance(max_iterations, int | np.integer) and max_iterations >= 0):
        raise ValueError(f"max_iterations must be a non-negative int, got {max_iterations!r}")
    if not tolerance > 0:
        raise ValueError(f"tolerance must be positive, got {tolerance!r}")
    if not 0 < min_angle < np.pi / 3:
        raise ValueError(f"min_angle must be in (0, pi/3), got {min_angle!r}")
    d = _check_direction(direction)
    held = _check_sewn(sewn, len(V))
    n, m = len(V), len(F)
    A3 = np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    if not A3.sum() > 0:
        raise ValueError("V: the panel has zero area")
    topo = DiskTopology(F, n)
    phi = corner_angles(V, F)
    beta, clamped = _optimal_angles(phi, topo, min_angle)
    if clamped:
        log.info(
            "abf: clamped %d of %d optimal angles to [%.3g, pi - %.3g] rad",
            clamped,
            3 * m,
            min_angle,
            min_angle,
        )
    pins = far_pair(V)
    method = "abf++"
    try:
        alpha, iters, residual = _solve_angles(beta, topo, max_iterations, tolerance)
        ok = bool(np.all(np.isfinite(alpha)) and np.all((alpha > 0) & (alpha < np.pi)))
    except RuntimeError as exc:  # a singular reduced system
        log.warning("abf: the ABF++ system could not be solved (%s)", exc)
        alpha, iters, residual, ok = beta, 0, np.inf, False
    converged = ok and residual <= tolerance
    UV = None
    if ok and residual <= min(tolerance, _PROPAGATE_BELOW):
        # Converged angles are consistent: lay them out without a solve; the least
        # squares below only where that flips (it never did on the benchmark set).
        UV = layout_by_propagation(F, n, alpha, topo.twin)
        if not np.all(np.isfinite(UV)) or np.any(signed_areas(F, UV) <= 0):
            UV = None
    if ok and UV is None:
        UV = layout_from_angles(F, n, alpha, pins)
        if not converged:
            log.warning(
                "abf: angles did not converge in %d iterations (residual %.3g > %.3g)",
                iters,
                residual,
                tolerance,
            )
            method = "abf++ (not converged)"
        if not np.all(np.isfinite(UV)) or np.any(signed_areas(F, UV) <= 0):
            log.warning("abf: the ABF++ layout has flipped triangles; falling back to LSCM")
            UV = None
    if UV is None:
        method = "lscm"
        UV = layout_from_angles(F, n, np.clip(phi, min_angle, np.pi - min_angle), pins)
        if not np.all(np.isfinite(UV)) or np.any(signed_areas(F, UV) <= 0):
            log.warning("abf: the LSCM layout flips too; falling back to a Tutte embedding")
            method = "tutte"
            UV = tutte(V, F, topo)
    rescale = True
    if border_lengths:
        UV = UV * np.sqrt(A3.sum() / (2.0 * np.abs(signed_areas(F, UV)).sum()))
        refined, what = refine(V, F, UV, held=held, true_area=true_area)
        if refined is not None:
            UV, rescale, method = refined, False, f"{method} + {what}"
    UV = place(V, F, UV, d, rescale=rescale)
    if return_info:
        return UV, ABFInfo(method, iters, residual, converged, clamped, alpha)
    return UV


def true_size(
    V: ArrayLike,
    F: ArrayLike,
    UV: ArrayLike,
    *,
    sewn: ArrayLike | None = None,
    direction: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """A pattern of the panel ``(V, F)`` made true size: from the layout ``UV`` (e.g.
    ``abf``'s), the sewn border edges keep their 3D lengths and the pattern keeps the 3D
    area (the refinement of ``abf(..., border_lengths=True)``, started from ``UV``).

    Both sides of a seam, and both legs of a dart, are the same 3D edges, so they come out
    equally long; the free border (``sewn`` lists only the sewn edges) and the interior
    take up the area. Where that would flip a triangle the sewn edges alone are held (no
    area), then ``UV`` is kept; both with a warning. The result is centred and rotated as
    ``abf`` does (``direction`` along +y).

    Parameters
    ----------
    V : (n,3) cm; F : (m,3) int, one disk panel as for ``abf``.
    UV : (n,2) cm, a flip-free layout of it.
    sewn : (k,2) int vertex pairs, the sewn border edges; None: the whole border.
    direction : optional (3,) vector to point along +y.

    Returns
    -------
    UV : (n,2) float64, cm.

    Raises
    ------
    ValueError
        On malformed arrays (naming the argument), a non-disk ``F``, or a ``UV`` that
        flips a triangle.

    Examples
    --------
    A 10 x 10 cm panel bulging 2 cm (not developable), its sides x = ±5 cm sewn: ABF++
    gets their lengths about 5 % wrong; made true size they keep their 3D lengths and the
    pattern the 3D area.

    >>> import numpy as np
    >>> from usdgarment.geometry import signed_areas, triangle_areas
    >>> u, v = (g.ravel() for g in np.meshgrid(np.linspace(-1, 1, 7), np.linspace(-1, 1, 7),
    ...                                        indexing="ij"))
    >>> V = np.c_[5 * u, 5 * v, 2 * (1 - u**2) * (1 - v**2)]
    >>> a = (np.arange(6)[:, None] * 7 + np.arange(6)).ravel()
    >>> F = np.r_[np.c_[a, a + 7, a + 8], np.c_[a, a + 8, a + 1]]
    >>> side = np.c_[np.arange(6), np.arange(1, 7)]
    >>> sewn = np.r_[side, side + 42]
    >>> def length_error(P):
    ...     L = np.linalg.norm(P[sewn[:, 0]] - P[sewn[:, 1]], axis=1)
    ...     L3 = np.linalg.norm(V[sewn[:, 0]] - V[sewn[:, 1]], axis=1)
    ...     return float(np.abs(L / L3 - 1).max())
    >>> UV = abf(V, F)
    >>> round(length_error(UV), 2)
    0.05
    >>> T = true_size(V, F, UV, sewn=sewn)
    >>> area_ratio = signed_areas(F, T).sum() / triangle_areas(V, F).sum()
    >>> length_error(T) < 1e-3, round(float(area_ratio), 3)
    (True, 1.0)
    """
    with one_blas_thread():
        return _true_size(V, F, UV, sewn, direction)


def _true_size(V, F, UV, sewn, direction):
    V, F = check_panel(V, F)
    DiskTopology(F, len(V))
    U = np.asarray(UV, dtype=np.float64)
    if U.shape != (len(V), 2) or not np.all(np.isfinite(U)):
        raise ValueError(f"UV must be a finite ({len(V)},2) array, got shape {U.shape}")
    if np.any(signed_areas(F, U) <= 0):
        raise ValueError("UV flips a triangle; true_size needs a flip-free layout")
    d = _check_direction(direction)
    # Held ten times as hard as abf's refinement: seams within 0.1 % of their 3D length
    # while the area moves; from a seam-true start 50 iterations hold the seams within
    # 0.05 % on the bundled garments (docs/flatten/README.md).
    refined, _ = refine(
        V,
        F,
        U,
        held=_check_sewn(sewn, len(V)),
        border_weight=1.0e4,
        tolerance=1e-5,
        max_iterations=50,
    )
    if refined is None:
        log.warning("true_size: keeping the given layout")
        refined = U
    return place(V, F, refined, d, rescale=False)
