"""A mirror-symmetric sketch gives a mirror-symmetric garment mesh.

The 2D quality triangulation of a symmetric outline is not symmetric, and the developable
approximation amplifies the difference (it is equivariant under mirroring to 2 mm, but
depends on the mesh): the shirt's left and right underarm seams came out 22.5 and 18.3 cm
on the patterns. So when every stroke of a sketch has a mirror partner (x -> -x), the
garment's x >= 0 half (the body's left) is kept and mirrored onto the other side:

1. vertices within ``snap`` of the mid-plane x = 0 move onto it (no slivers when cutting),
   unless that would lay a whole triangle into the plane, and so does a seam within
   ``2 snap`` of it (a centre front seam, which the 3D relaxation leaves a few mm off);
2. faces across the plane are clipped to x >= 0 (new vertices on the crossing edges,
   interpolated), faces on the other side dropped;
3. the half is mirrored: vertices on x = 0 are shared, the others copied with x -> -x,
   faces reversed; a mirrored face takes the panel that the original mesh has at its
   place (its partner panel: sleeve_right_front for sleeve_left_front, front for front);
4. seams and darts of the half are mirrored with their partner's name and panels, pins
   too.

Returns None (the caller keeps the garment as it is) when the half cannot be mirrored
cleanly: a seam that crosses the mid-plane, or panels whose partners do not pair up.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from usdgarment.sketch.garment_mesh import GarmentMesh, Seam
from usdgarment.sketch.strokes import Sketch

__all__ = ["mirror_symmetric", "sketch_is_mirror_symmetric"]


def sketch_is_mirror_symmetric(sketch: Sketch, tol: float = 0.01) -> bool:
    """Whether every stroke has a partner of the same kind, side and pin whose points are
    its own mirrored (x -> -x) within ``tol`` cm, in either order (itself for a stroke
    across the middle).

    Example
    -------
    >>> import numpy as np
    >>> import usdgarment as ug
    >>> corners = np.array([[-20.0, 90], [20, 90], [15, 110], [-15, 110]])  # a skirt, cm
    >>> sketch = ug.Sketch.from_arrays(
    ...     "skirt", [("contour", "front", corners[[i, (i + 1) % 4]]) for i in range(4)]
    ... )
    >>> sketch_is_mirror_symmetric(sketch)  # every stroke has its x -> -x image
    True
    """
    strokes = sketch.strokes
    for s in strokes:
        M = np.asarray(s.points, float) * [-1.0, 1.0]
        found = False
        for t in strokes:
            if (t.kind, t.side, t.pin) != (s.kind, s.side, s.pin) or len(t.points) != len(M):
                continue
            T = np.asarray(t.points, float)
            if np.abs(T - M).max() <= tol or np.abs(T[::-1] - M).max() <= tol:
                found = True
                break
        if not found:
            return False
    return True


def mirror_symmetric(g: GarmentMesh, snap: float) -> GarmentMesh | None:
    """The garment's x >= 0 half and its mirror image, welded on x = 0 (module docstring).

    Parameters
    ----------
    g : the garment (cm), made from a mirror-symmetric sketch.
    snap : cm; vertices nearer than this to x = 0 are moved onto it first.

    Example
    -------
    >>> import usdgarment as ug
    >>> from usdgarment.body import cached_distance_field
    >>> from usdgarment.sketch import sketch_garment as ug_sketch_garment
    >>> scene = ug.load(ug.example("skirt"))
    >>> body = scene.body
    >>> field = cached_distance_field(body.points, body.faces, 1.0, cache_dir=None)
    >>> garment = ug_sketch_garment(scene.sketches[0], field, body.points)
    >>> mirrored = mirror_symmetric(garment, snap=0.6)  # the skirt is drawn symmetric
    >>> mirrored is not None and len(mirrored.F) == len(garment.F)
    True
    """
    V = g.V.copy()
    F = g.F
    n = len(V)
    for s in g.seams:  # a seam drawn on the middle (a centre front) lies on it exactly
        on = np.unique(s.edges)
        if np.abs(V[on, 0]).max() < 2.0 * snap:
            V[on, 0] = 0.0
    _snap(V, F, snap)
    sgn = np.sign(V[:, 0]).astype(np.int64)
    fs = sgn[F]
    keep = np.all(fs >= 0, axis=1)
    cross = np.any(fs > 0, axis=1) & np.any(fs < 0, axis=1)

    new_pts: list[NDArray] = []
    new_of: dict[tuple[int, int], int] = {}
    pinned = np.zeros(n, bool)
    pinned[g.pinned] = True
    new_pinned: list[bool] = []

    def split(a: int, b: int) -> int:
        key = (min(a, b), max(a, b))
        if key not in new_of:
            t = V[a, 0] / (V[a, 0] - V[b, 0])
            p = V[a] + t * (V[b] - V[a])
            p[0] = 0.0
            new_of[key] = n + len(new_pts)
            new_pts.append(p)
            new_pinned.append(bool(pinned[a] and pinned[b]))
        return new_of[key]

    faces = [F[keep]]
    panels = [g.panel[keep]]
    for f in np.flatnonzero(cross):
        tri = F[f]
        poly = []
        for k in range(3):
            u, v = int(tri[k]), int(tri[(k + 1) % 3])
            if sgn[u] >= 0:
                poly.append(u)
            if sgn[u] * sgn[v] < 0:
                poly.append(split(u, v))
        for k in range(1, len(poly) - 1):
            faces.append(np.array([[poly[0], poly[k], poly[k + 1]]], np.int64))
            panels.append(np.array([g.panel[f]], np.int64))
    Fh = np.concatenate(faces)
    Ph = np.concatenate(panels)
    Vall = np.vstack([V] + [np.array(new_pts).reshape(-1, 3)])
    pin_all = np.concatenate([pinned, np.array(new_pinned, bool)])

    # Compact the half, then mirror it.
    used = np.unique(Fh)
    half = np.full(len(Vall), -1, np.int64)
    half[used] = np.arange(len(used))
    Vh = Vall[used]
    on_mid = Vh[:, 0] == 0.0
    mirror = np.empty(len(Vh), np.int64)
    mirror[on_mid] = np.flatnonzero(on_mid)
    off = np.flatnonzero(~on_mid)
    mirror[off] = len(Vh) + np.arange(len(off))
    Vm = Vh[off] * [-1.0, 1.0, 1.0]
    Vfull = np.vstack([Vh, Vm])
    Fh = half[Fh]
    flat = np.all(on_mid[Fh], axis=1)  # in the mid-plane itself: its own mirror image
    Fm = mirror[Fh[~flat]][:, ::-1]

    partner = _partner_panels(g, Vh, Fh, Ph)
    if partner is None:
        return None
    seams = _mirror_seams(g, half, mirror, sgn, partner, Vfull)
    if seams is None:
        return None
    pin_h = np.flatnonzero(pin_all[used])
    pins = np.unique(np.concatenate([pin_h, mirror[pin_h]]))
    return GarmentMesh(
        Vfull,
        np.vstack([Fh, Fm]),
        np.concatenate([Ph, partner[Ph[~flat]]]),
        g.panel_names,
        tuple(seams),
        pins.astype(np.int64),
    )


def _snap(V: NDArray, F: NDArray, snap: float) -> None:
    """Move vertices within ``snap`` of x = 0 onto it, nearest first, skipping any that
    would put a whole triangle into the plane (in place)."""
    zero = V[:, 0] == 0.0
    cand = np.flatnonzero((np.abs(V[:, 0]) < snap) & ~zero)
    cand = cand[np.argsort(np.abs(V[cand, 0]), kind="stable")]
    faces_of: dict[int, list[int]] = {}
    for f in np.flatnonzero(np.isin(F, cand).any(axis=1)):
        for v in F[f]:
            faces_of.setdefault(int(v), []).append(int(f))
    for v in cand:
        if all(np.count_nonzero(zero[F[f]]) < 2 for f in faces_of.get(int(v), [])):
            zero[v] = True
            V[v, 0] = 0.0


def _partner_panels(g: GarmentMesh, Vh, Fh, Ph) -> NDArray[np.int64] | None:
    """Per panel id, the panel the original mesh has where the mirrored half puts it."""
    tree = cKDTree(g.V[g.F].mean(axis=1))
    _, near = tree.query(Vh[Fh].mean(axis=1) * [-1.0, 1.0, 1.0])
    P = len(g.panel_names)
    votes = np.zeros((P, P))
    np.add.at(votes, (Ph, g.panel[near]), 1.0)
    best = np.argmax(votes, axis=1)
    present = np.unique(Ph)
    partner = np.full(P, -1, np.int64)
    for p in present:
        q = int(best[p])
        if partner[p] not in (-1, q) or partner[q] not in (-1, p):
            return None
        partner[p], partner[q] = q, p
    if np.any(partner < 0):
        return None
    return partner


def _mirror_seams(g, half, mirror, sgn, partner, Vfull):
    """The half's seams and darts and their mirror images, named after their partners."""
    out: list[Seam] = []
    pending = []
    for s in g.seams:
        E = s.edges
        side = sgn[E]
        if np.all(side <= 0) and np.any(side < 0):
            continue  # on the other side: made again by mirroring its partner
        if np.any(side > 0) and np.any(side < 0):
            return None  # crosses the mid-plane: not handled
        Eh = half[E]
        if np.any(Eh < 0):
            return None
        out.append(Seam(s.name, s.kind, s.panels, Eh))
        if np.any(side > 0):  # one on the mid-plane is its own mirror image
            pending.append((s, Eh))
    others = [t for t in g.seams if np.all(sgn[t.edges] <= 0) and np.any(sgn[t.edges] < 0)]
    for s, Eh in pending:
        Em = mirror[Eh]
        a, b = sorted((int(partner[s.panels[0]]), int(partner[s.panels[1]])))
        pm = (a, b)
        mid = 0.5 * (Vfull[Em[:, 0]] + Vfull[Em[:, 1]])
        best, name = np.inf, None
        for t in others:
            if t.kind != s.kind or list(pm) != sorted(t.panels):
                continue
            tm = 0.5 * (g.V[t.edges[:, 0]] + g.V[t.edges[:, 1]])
            d = float(cKDTree(tm).query(mid)[0].mean())
            if d < best:
                best, name = d, t.name
        if name is None:
            return None
        out.append(Seam(name, s.kind, pm, Em))
    order = {t.name: i for i, t in enumerate(g.seams)}
    if sorted(order) != sorted(s.name for s in out):
        return None
    return sorted(out, key=lambda s: order[s.name])
