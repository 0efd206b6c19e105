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


def approximate(
    V: ArrayLike,
    F: ArrayLike,
    panels: ArrayLike | None = None,
    *,
    iterations: int = 1,
    pinned: ArrayLike | None = None,
    rings: int | None = None,
    cut_edges: ArrayLike | None = None,
    callback: Callback | None = None,
    plane_test: str = "energy",
    body: Any = None,
    clearance: float = 0.0,
) -> NDArray[np.float64]:
    """Make every panel of a welded garment mesh (more) developable; same topology.

    Paper Sec. 4: each iteration fits a developable surface of constant slope to every
    triangle's neighbourhood inside its panel (Sec. 4.1, Eq. 1), moves each triangle onto
    it (Sec. 4.2, Eq. 2) and glues all triangles of all panels back together in one
    sparse least-squares solve (Sec. 4.3, Eq. 3), so seams stay welded by construction.
    More iterations make the panels more developable and move the surface further from
    the input; the user picks the trade-off (see :func:`approximate_with_history`).

    Parameters
    ----------
    V : (n,3) array_like of float, vertex positions in cm.
    F : (m,3) array_like of int, triangles (welded across seams and darts).
    panels : (m,) array_like of int, optional, panel id per face; None means one panel.
        Neighbourhoods never cross from one panel to another.
    iterations : int, number of iterations (>= 0; 0 returns a copy of V).
    pinned : (p,) array_like of int, optional, vertices kept in place bit for bit.
    rings : int or None, vertex rings of triangles in a neighbourhood (>= 1), see
        local_fit; None (default) picks a count per panel from its size (2 to 6, see
        RINGS_PER_WIDTH: a deviation from the paper's fixed count, measured on the
        bundled garments).
    cut_edges : (k,2) array_like of int, optional, edges inside a panel that
        neighbourhoods do not cross (darts: ``GarmentMesh.cut_edges()``).
    callback : callable, optional, ``callback(iteration, V, stats)`` after the input
        (iteration 0) and after every iteration, V (n,3) a copy of the current points;
        stats as in approximate_with_history. The callback may add entries to stats
        (e.g. ``l2_stretch`` after flattening the panels); they stay in the history.
    plane_test : ``"energy"`` (default, the paper's Eq. 1) or ``"angle"``: how the fit
        compares the plane with the best cone (see local_fit). ``"angle"`` stops the
        drift of plane fits (much smaller deviation) but improves the bundled garments
        more slowly: with 5 rings on an earlier sketch the skirt's L2 stretch went
        1.00288/1.00408 -> 1.00061/1.00049 in 12 iterations (deviation max 3.6 cm)
        against 1.00023/1.00021 in 10 with ``"energy"`` (6.5 cm), and the shirt missed
        the targets (back 1.0196 -> 1.0077 in 12).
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

    Returns
    -------
    (n,3) float64 vertex positions in cm.

    Raises
    ------
    ValueError
        On a bad shape, NaN, an index out of range, a repeated vertex in a triangle or a
        degenerate (zero-area) triangle, naming the argument.
    """
    V2, _ = _run(
        V,
        F,
        panels,
        iterations,
        pinned,
        rings,
        cut_edges,
        callback,
        plane_test,
        body,
        clearance,
        stats=False,
    )
    return V2


def approximate_with_history(
    V: ArrayLike,
    F: ArrayLike,
    panels: ArrayLike | None = None,
    *,
    iterations: int = 1,
    pinned: ArrayLike | None = None,
    rings: int | None = None,
    cut_edges: ArrayLike | None = None,
    callback: Callback | None = None,
    plane_test: str = "energy",
    body: Any = None,
    clearance: float = 0.0,
) -> tuple[NDArray[np.float64], list[dict[str, Any]]]:
    """:func:`approximate`, also returning statistics of the input and every iteration.

    Returns
    -------
    V2 : (n,3) float64, vertex positions in cm.
    history : list of ``iterations + 1`` dicts (entry 0 is the input) with
        ``iteration``; ``angle_defect_rms`` (radians, RMS of 2π minus the angle sum over
        the vertices interior to a panel: not on a border, seam or dart);
        ``angle_defect_max`` (radians); ``angle_defect_rms_panel`` (dict panel id -> RMS,
        NaN for a panel without interior vertices); ``deviation_max`` and
        ``deviation_rms`` (cm, distance of each vertex from the input);
        ``interior_vertices``; and, for iterations >= 1, ``plane_fraction`` (share of
        triangles fitted by a plane), ``seconds`` (time of the iteration) and, with a
        body, ``body_distance_min`` (cm).
    """
    return _run(
        V,
        F,
        panels,
        iterations,
        pinned,
        rings,
        cut_edges,
        callback,
        plane_test,
        body,
        clearance,
        stats=True,
    )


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


def _run(
    V,
    F,
    panels,
    iterations,
    pinned,
    rings,
    cut_edges,
    callback,
    plane_test,
    body,
    clearance,
    stats,
):
    V0, F = check_mesh(V, F)
    n = len(V0)
    panels = check_panels(panels, len(F))
    pin_idx = _check_pinned(pinned, n)
    cut = check_edges(cut_edges, n, "cut_edges")
    if rings is None:
        rings = panel_rings(panels, RINGS_PER_WIDTH, RINGS_MIN, RINGS_MAX)
    else:
        rings = _check_rings(rings)
    plane_test = _check_plane_test(plane_test)
    clearance = _check_body(body, clearance)
    if isinstance(iterations, bool) or not isinstance(iterations, int | np.integer):
        raise ValueError(f"iterations must be an integer >= 0, got {iterations!r}")
    if iterations < 0:
        raise ValueError(f"iterations must be >= 0, got {iterations}")
    if callback is not None and not callable(callback):
        raise ValueError("callback must be callable")
    want_stats = stats or callback is not None

    # What does not change between iterations: neighbourhoods, glue pattern, pins.
    R = ring_matrix(F, panels, cut, n, rings)
    glue = Glue(F, n, pin_idx)
    pin = np.zeros(n, bool)
    pin[pin_idx] = True
    interior = interior_vertices(F, panels, cut, n) if want_stats else None
    if body is not None:
        tri = V0[F]
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        unit = np.bincount(F.ravel(), weights=np.repeat(area / 3.0, 3), minlength=n)
        unit /= unit[glue.used].mean()
        movable = glue.used & ~pin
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
        fit = fit_normals(face_normals(X, F), R, plane_test)
        moved = _transform(X, F, fit.axis, fit.cos_theta, fit.plane, pin)
        if body is None:
            X = glue.solve(moved.P, V0)
        else:
            K, b = glue.matrix(moved.P)
            corners = glue.corner_mean(moved.P)
            X = glue._solve(K, b, corners, V0, weight, target)
            for _ in range(_BODY_PASSES):
                if not _keep_out(body, clearance, X, active, weight, target, movable, unit):
                    break
                X = glue._solve(K, b, corners, V0, weight, target)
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
    X[pin_idx] = V0[pin_idx]
    return X, (history if stats else [])
