"""Piecewise developable approximation of a garment, iterated (paper Sec. 4, 4.1-4.3)."""

import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment.develop._mesh import (
    angle_defects,
    check_edges,
    check_mesh,
    check_panels,
    face_normals,
    interior_vertices,
    panel_rings,
    ring_matrix,
)
from usdgarment.develop.glue import Glue
from usdgarment.develop.local_fit import _check_plane_test, _check_rings, fit_normals
from usdgarment.develop.transform import _transform

log = logging.getLogger(__name__)

#: Default neighbourhood of the Eq. 1 fit (``rings=None``): a ring count per panel,
#: ``clip(round(√m_p / RINGS_PER_WIDTH), RINGS_MIN, RINGS_MAX)`` with m_p the panel's
#: face count (see ``_mesh.panel_rings``), so that a neighbourhood covers about the same
#: share of every panel (the paper says "several rings"; the measurements behind the
#: choice: docs/develop/README.md, "Neighbourhood size").
RINGS_PER_WIDTH = 8.0
RINGS_MIN = 2
RINGS_MAX = 6

#: Iterations callers use when they author none (the bundled examples author theirs in
#: ``garment:iterations``); the public default of ``iterations`` stays 1.
DEFAULT_ITERATIONS = 15

#: Re-solves of the glue per iteration that add newly penetrating vertices (body=...).
_BODY_PASSES = 3

Callback = Callable[[int, NDArray[np.float64], dict[str, Any]], None]


class Approximation:
    """Piecewise developable approximation of one welded garment mesh, precomputed
    (paper Sec. 4, 4.1-4.3): build once, :meth:`solve` for any number of iterations.

    Paper Sec. 4: each iteration fits a developable surface of constant slope to every
    triangle's neighbourhood inside its panel (Sec. 4.1, Eq. 1), moves each triangle onto
    it (Sec. 4.2, Eq. 2) and glues all triangles of all panels back together in one
    sparse least-squares solve (Sec. 4.3, Eq. 3), so seams stay welded by construction.
    More iterations make the panels more developable and move the surface further from
    the input; the user picks the trade-off (the history of :meth:`solve`).

    What does not change between iterations is computed here, once: the checked mesh,
    the neighbourhoods (a sparse 0/1 matrix), the glue's pattern, pins and fill-reducing
    order, the interior vertices and the body's weights (after the precompute/solve split
    of gpytoolbox's ``fixed_dof_solve_precompute``).

    Parameters
    ----------
    V : (n,3) array_like of float, vertex positions in cm.
    F : (m,3) array_like of int, triangles (welded across seams and darts).
    panels : (m,) array_like of int, optional, panel id per face; None means one panel.
        Neighbourhoods never cross from one panel to another.
    pinned : (p,) array_like of int, optional, vertices kept in place bit for bit.
    rings : int or None, vertex rings of triangles in a neighbourhood (>= 1), see
        local_fit; None (default) picks a count per panel from its size (2 to 6, see
        RINGS_PER_WIDTH: a deviation from the paper's fixed count, measured on the
        bundled garments).
    cut_edges : (k,2) array_like of int, optional, edges inside a panel that
        neighbourhoods do not cross (darts: ``GarmentMesh.cut_edges()``).
    plane_test : ``"energy"`` (default, the paper's Eq. 1) or ``"angle"``: how the fit
        compares the plane with the best cone (see local_fit; the measurements of both
        on the bundled garments are in docs/develop/README.md).
    body : object with ``sample(P) -> (k,)`` signed distances (cm, negative inside) and
        ``gradient(P) -> (k,3)``, optional (the pipeline's ``DistanceField``). A deviation
        from the paper, which has no body in Sec. 4 (without one the approximation gains
        part of its developability by sinking into the body). With a body, every vertex
        closer than ``clearance`` after a glue gets the soft target "pushed out along the
        gradient to the clearance" (weight: its vertex area over the mean vertex area,
        about one Eq. 3 triangle term) from then on, and the glue is solved again (up to 3
        times per iteration). Measurements: docs/develop/README.md, "Keeping the body
        out".
    clearance : float, cm, the smallest distance to the body kept with ``body``.

    Raises
    ------
    ValueError
        On a bad shape, NaN, an index out of range, a repeated vertex in a triangle or a
        degenerate (zero-area) triangle, naming the argument.

    Examples
    --------
    >>> import numpy as np
    >>> u, v = np.meshgrid(np.linspace(0, 1, 9), np.linspace(0, 1, 9), indexing="ij")
    >>> V = np.column_stack([10 * u.ravel(), 10 * v.ravel(), np.sin(3 * u.ravel()) * v.ravel()])
    >>> i = np.arange(81).reshape(9, 9)
    >>> a, b, c, d = i[:-1, :-1].ravel(), i[1:, :-1].ravel(), i[1:, 1:].ravel(), i[:-1, 1:].ravel()
    >>> F = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    >>> job = Approximation(V, F, pinned=[0])
    >>> V3, history = job.solve(3)
    >>> rms = [h["angle_defect_rms"] for h in history]
    >>> V3.shape, len(history), bool(rms[3] < rms[0])
    ((81, 3), 4, True)
    """

    def __init__(
        self,
        V: ArrayLike,
        F: ArrayLike,
        panels: ArrayLike | None = None,
        *,
        pinned: ArrayLike | None = None,
        rings: int | None = None,
        cut_edges: ArrayLike | None = None,
        plane_test: str = "energy",
        body: Any = None,
        clearance: float = 0.0,
    ) -> None:
        V0, F = check_mesh(V, F)
        n = len(V0)
        self.V0, self.F = V0, F
        self.panels = check_panels(panels, len(F))
        self.pinned = _check_pinned(pinned, n)
        cut = check_edges(cut_edges, n, "cut_edges")
        if rings is None:
            rings = panel_rings(self.panels, RINGS_PER_WIDTH, RINGS_MIN, RINGS_MAX)
        else:
            rings = _check_rings(rings)
        self.plane_test = _check_plane_test(plane_test)
        self.clearance = _check_body(body, clearance)
        self.body = body
        self._R = ring_matrix(F, self.panels, cut, n, rings)
        self._glue = Glue(F, n, self.pinned)
        self._pin = np.zeros(n, bool)
        self._pin[self.pinned] = True
        self._cut = cut
        self._interior: NDArray[np.bool_] | None = None
        if body is not None:
            tri = V0[F]
            area = 0.5 * np.linalg.norm(
                np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1
            )
            unit = np.bincount(F.ravel(), weights=np.repeat(area / 3.0, 3), minlength=n)
            self._unit = unit / unit[self._glue.used].mean()
            self._movable = self._glue.used & ~self._pin

    @property
    def interior(self) -> NDArray[np.bool_]:
        """(n,) mask of the vertices interior to a panel (not on a border, seam or dart)."""
        if self._interior is None:
            self._interior = interior_vertices(self.F, self.panels, self._cut, len(self.V0))
        return self._interior

    def solve(
        self, iterations: int = 1, *, callback: Callback | None = None
    ) -> tuple[NDArray[np.float64], list[dict[str, Any]]]:
        """Run ``iterations`` iterations from the input mesh; the points and the history.

        Parameters
        ----------
        iterations : int, number of iterations (>= 0; 0 returns a copy of V).
        callback : callable, optional, ``callback(iteration, V, stats)`` after the input
            (iteration 0) and after every iteration, V (n,3) a copy of the current points;
            stats as in the history. The callback may add entries to stats (e.g.
            ``l2_stretch`` after flattening the panels); they stay in the history.

        Returns
        -------
        V2 : (n,3) float64, vertex positions in cm.
        history : list of ``iterations + 1`` dicts (entry 0 is the input) with
            ``iteration``; ``angle_defect_rms`` (radians, RMS of 2π minus the angle sum over
            the vertices interior to a panel: not on a border, seam or dart);
            ``angle_defect_max`` (radians); ``angle_defect_rms_panel`` (dict panel id ->
            RMS, NaN for a panel without interior vertices); ``deviation_max`` and
            ``deviation_rms`` (cm, distance of each vertex from the input);
            ``interior_vertices``; and, for iterations >= 1, ``plane_fraction`` (share of
            triangles fitted by a plane), ``seconds`` (time of the iteration) and, with a
            body, ``body_distance_min`` (cm).
        """
        return self._solve(iterations, callback, stats=True)

    def _solve(self, iterations, callback, *, stats):
        if isinstance(iterations, bool) or not isinstance(iterations, int | np.integer):
            raise ValueError(f"iterations must be an integer >= 0, got {iterations!r}")
        if iterations < 0:
            raise ValueError(f"iterations must be >= 0, got {iterations}")
        if callback is not None and not callable(callback):
            raise ValueError("callback must be callable")
        want_stats = stats or callback is not None
        V0, F, panels, glue, body = self.V0, self.F, self.panels, self._glue, self.body
        interior = self.interior if want_stats else None
        if body is not None:
            n = len(V0)
            active = np.zeros(n, bool)
            weight = np.zeros(n)
            target = V0.copy()

        history = []
        if want_stats:
            s = _stats(V0, V0, F, panels, interior)
            s["iteration"] = 0
            history.append(s)
            if callback is not None:
                callback(0, V0.copy(), s)
        X = V0.copy()
        for it in range(1, int(iterations) + 1):
            t0 = time.perf_counter()
            fit = fit_normals(face_normals(X, F), self._R, self.plane_test)
            moved = _transform(X, F, fit.axis, fit.cos_theta, fit.plane, self._pin)
            if body is None:
                X = glue.solve(moved.P, V0)
            else:
                K, b = glue.matrix(moved.P)
                corners = glue.corner_mean(moved.P)
                X = glue.solve_normal_equations(K, b, corners, V0, weight, target)
                for _ in range(_BODY_PASSES):
                    if not _keep_out(
                        body, self.clearance, X, active, weight, target, self._movable, self._unit
                    ):
                        break
                    X = glue.solve_normal_equations(K, b, corners, V0, weight, target)
            if not np.all(np.isfinite(X)):
                raise FloatingPointError(f"gluing produced non-finite positions in iteration {it}")
            seconds = time.perf_counter() - t0
            log.info("developable approximation iteration %d: %.3f s", it, seconds)
            if want_stats:
                s = _stats(X, V0, F, panels, interior)
                s.update(iteration=it, plane_fraction=float(fit.plane.mean()), seconds=seconds)
                if body is not None:
                    s["body_distance_min"] = float(np.min(body.sample(X[glue.used])))
                history.append(s)
                if callback is not None:
                    callback(it, X.copy(), s)
        X[self.pinned] = V0[self.pinned]
        return X, (history if stats else [])


def approximate(
    V: ArrayLike,
    F: ArrayLike,
    panels: ArrayLike | None = None,
    *,
    iterations: int = 1,
    callback: Callback | None = None,
    **options: Any,
) -> NDArray[np.float64]:
    """Make every panel of a welded garment mesh (more) developable; same topology.

    One call of :class:`Approximation` (paper Sec. 4.1-4.3; the method, the options and
    the errors are documented there): ``Approximation(V, F, panels, **options)
    .solve(iterations, callback=callback)`` without the statistics.

    Parameters
    ----------
    V : (n,3) vertex positions in cm; F : (m,3) triangles; panels : (m,) panel ids.
    iterations : int >= 0; callback : as in :meth:`Approximation.solve`.
    options : ``pinned``, ``rings``, ``cut_edges``, ``plane_test``, ``body``,
        ``clearance`` of :class:`Approximation`.

    Returns
    -------
    (n,3) float64 vertex positions in cm.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0.2], [0, 1, 0], [0.5, 0.5, 0.4]])
    >>> F = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    >>> approximate(V, F, iterations=2, pinned=[0, 1, 2, 3]).shape
    (5, 3)
    """
    return Approximation(V, F, panels, **options)._solve(iterations, callback, stats=False)[0]


def approximate_with_history(
    V: ArrayLike,
    F: ArrayLike,
    panels: ArrayLike | None = None,
    *,
    iterations: int = 1,
    callback: Callback | None = None,
    **options: Any,
) -> tuple[NDArray[np.float64], list[dict[str, Any]]]:
    """:func:`approximate`, also returning the statistics of the input and every iteration
    (``Approximation(V, F, panels, **options).solve(iterations, callback=callback)``; the
    history is described in :meth:`Approximation.solve`).

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0.2], [0, 1, 0], [0.5, 0.5, 0.4]])
    >>> F = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    >>> V2, history = approximate_with_history(V, F, iterations=2, pinned=[0, 1, 2, 3])
    >>> [h["iteration"] for h in history]
    [0, 1, 2]
    """
    return Approximation(V, F, panels, **options).solve(iterations, callback=callback)


def _check_pinned(pinned: ArrayLike | None, n: int) -> NDArray[np.int64]:
    if pinned is None:
        return np.zeros(0, np.int64)
    p = np.asarray(pinned)
    if p.size == 0:
        return np.zeros(0, np.int64)
    if p.ndim != 1 or not np.issubdtype(p.dtype, np.integer):
        raise ValueError("pinned must be a 1-D array of integer vertex indices")
    if p.min() < 0 or p.max() >= n:
        raise ValueError(f"pinned indexes vertices outside 0..{n - 1}")
    return np.unique(p.astype(np.int64))


def _stats(V, V0, F, panels, interior) -> dict[str, Any]:
    defect = angle_defects(V, F)
    d = defect[interior]
    dist = np.linalg.norm(V - V0, axis=1)
    # Panel of an interior vertex: all its faces share one panel.
    vpanel = np.zeros(len(V), np.int64)
    vpanel[F.ravel()] = np.repeat(panels, 3)
    per_panel = {}
    for p in np.unique(panels):
        sel = interior & (vpanel == p)
        per_panel[int(p)] = float(np.sqrt(np.mean(defect[sel] ** 2))) if sel.any() else np.nan
    return {
        "angle_defect_rms": float(np.sqrt(np.mean(d**2))) if len(d) else float("nan"),
        "angle_defect_max": float(np.max(np.abs(d))) if len(d) else float("nan"),
        "angle_defect_rms_panel": per_panel,
        "deviation_max": float(dist.max()),
        "deviation_rms": float(np.sqrt(np.mean(dist**2))),
        "interior_vertices": int(interior.sum()),
    }


def _check_body(body: Any, clearance: float) -> float:
    if body is None:
        return 0.0
    for name in ("sample", "gradient"):
        if not callable(getattr(body, name, None)):
            raise ValueError(f"body must have a {name}(P) method (a DistanceField)")
    if isinstance(clearance, bool) or not np.isfinite(clearance):
        raise ValueError(f"clearance must be a finite distance in cm, got {clearance!r}")
    return float(clearance)


def _keep_out(body, clearance, X, active, weight, target, movable, unit):
    """Mark the vertices of X closer than clearance to the body; True if any is new.

    Each gets the soft target "its place pushed out along the field's gradient to the
    clearance" and the weight ``unit`` (vertex area over the mean vertex area).
    """
    d = np.asarray(body.sample(X), dtype=np.float64)
    bad = np.flatnonzero((d < clearance) & movable)
    if len(bad) == 0:
        return False
    g = np.asarray(body.gradient(X[bad]), dtype=np.float64)
    gn = np.linalg.norm(g, axis=1)
    ok = gn > 1e-12
    bad, g, gn = bad[ok], g[ok], gn[ok]
    target[bad] = X[bad] + ((clearance - d[bad]) / gn)[:, None] * g
    new = bool(np.any(~active[bad]))
    active[bad] = True
    weight[bad] = unit[bad]
    return new
