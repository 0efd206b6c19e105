"""Collisions of the posed fold mesh with the body (steps 4-6 of
:class:`usdgarment.dress.Dressing`; Sec. 6.2 leaves the collision response open).

Every response is built from one smooth ramp of the signed distance d (:func:`ramp`:
``clearance - d`` deep inside, 0 beyond ``clearance + width``, a quadratic between, so it
is C1 and 1-Lipschitz in d and never snaps), saturated smoothly at ``PUSH_CAP``
(:func:`capped`):

- :func:`field_push`: rest-space points pushed along fixed unit directions by the ramp of
  the rest body's distance field (step 2b's control points, step 4's second round);
- :func:`rest_push` (step 4): the fold vertices mapped back to rest space by their own
  blended skinning transforms, pushed along the field gradient at their rest place
  (its envelope over the panel grid, :func:`smooth_amount`), mapped forward;
- :func:`posed_pass` (step 5): the vertices near the posed body, pushed along the
  pseudonormal of their exact local signed distance (``PosedSurface``), a few rounds;
- :func:`exact_pass` (step 6): libigl's winding number on the posed body, whatever is
  inside to its closest surface point plus the clearance.

The displacements of steps 4 and 5 go through the caller's ``weld`` (the seams,
:func:`usdgarment.dress.seams.welded`) so the garment stays closed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from usdgarment.body.distance_field import DistanceField

__all__ = [
    "POSED_ROUNDS",
    "PUSH_CAP",
    "REQUERY_CM",
    "RELEASE",
    "SLOPE",
    "capped",
    "exact_pass",
    "field_push",
    "medial_depth",
    "OWN_RANGE",
    "ownness",
    "posed_pass",
    "ramp",
    "rest_push",
    "shadow_push",
    "smooth_amount",
]

# cm: the rest-space push-outs of steps 2b and 4 saturate smoothly at about this depth
# (deeper "inside" in rest space is mostly inverse skinning's error; step 5 checks the
# posed body itself).
PUSH_CAP = 1.5
POSED_ROUNDS = 4  # step 5's rounds, each on what the last one moved
REQUERY_CM = 0.5  # step 4 moves beyond which step 5's screen asks the k-d tree again
# Step 5's release (posed_pass): the fall-off of the allowed push with the depth, and
# the default fraction of the medial depth below which nothing is pushed.
SLOPE = 2.0
RELEASE = 0.95
# Step 5's own-ness (:func:`ownness`): the cosine of two skin-weight vectors below which
# a body part is foreign to a fold vertex, and above which it is its own.
OWN_RANGE = (0.3, 0.7)

Weld = Callable[[NDArray[np.float64]], NDArray[np.float64]]


def capped(x: NDArray) -> NDArray[np.float64]:
    """``PUSH_CAP tanh(x / PUSH_CAP)``: x for small pushes, at most the cap for deep ones
    (smooth, 1-Lipschitz).

    Parameters
    ----------
    x : (n,) push-out amounts, cm (>= 0 in use).

    Returns
    -------
    (n,) the capped amounts, cm.

    Examples
    --------
    >>> capped(np.array([0.01, 9.0])).round(3).tolist()
    [0.01, 1.5]
    >>> bool(capped(np.array([9.0]))[0] < PUSH_CAP)
    True
    """
    return PUSH_CAP * np.tanh(x / PUSH_CAP)


def ramp(d: NDArray, clearance: float, width: float) -> NDArray[np.float64]:
    """Push-out amount (cm) for a signed distance d (cm): ``clearance - d`` below
    ``clearance - width``, 0 above ``clearance + width``, a quadratic between (C1,
    1-Lipschitz in d, and d + ramp(d) >= clearance - width / 4 wherever it acts).

    Parameters
    ----------
    d : (n,) signed distances to the body, cm (negative inside).
    clearance, width : cm; the distance aimed at and the half width of the quadratic.

    Returns
    -------
    (n,) push-out amounts, cm, >= 0.

    Examples
    --------
    >>> ramp(np.array([-1.0, 0.2, 1.0]), 0.2, 0.1).round(3).tolist()
    [1.2, 0.025, 0.0]
    """
    x = clearance + width - d
    return np.where(x >= 2.0 * width, x - width, np.where(x > 0.0, x * x / (4.0 * width), 0.0))


def field_push(
    field: DistanceField,
    q: NDArray[np.float64],
    G: NDArray[np.float64],
    clearance: float,
    width: float,
) -> NDArray[np.float64]:
    """(n, 3) rest-space displacements of rest-space points q (n, 3) cm: the capped ramp
    of their field distance along the unit directions G (n, 3) (the field gradient at
    each point's rest place: fixed, so the push turns continuously with the pose; the
    gradient at q switches across the medial axis of the body, where inverse skinning
    takes armpit cloth with the arm raised); 0 outside the field's box, which reaches
    beyond the body by more than the ramp.

    Examples
    --------
    The field of a sphere of radius 10 cm (sampled analytically every cm); a point 0.5
    cm inside goes out past the surface, one 4 cm outside stays:

    >>> x = np.arange(-15.0, 16.0)
    >>> X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    >>> field = DistanceField(np.sqrt(X**2 + Y**2 + Z**2) - 10.0, [-15.0] * 3, 1.0)
    >>> q = np.array([[9.5, 0, 0], [0, 14.0, 0]])
    >>> G = np.array([[1.0, 0, 0], [0, 1, 0]])  # the outward directions
    >>> D = field_push(field, q, G, clearance=0.2, width=0.1)
    >>> np.linalg.norm(q + D, axis=1).round(2).tolist(), D[1].tolist()
    ([10.15, 14.0], [0.0, 0.0, 0.0])
    """
    lo, hi = field.bounds
    out = np.zeros_like(q)
    inb = np.flatnonzero(np.all((q > lo) & (q < hi), axis=1))
    if len(inb) == 0:
        return out
    r = capped(ramp(field.sample(np.take(q, inb, axis=0)), clearance, width))
    out[inb] = r[:, None] * np.take(G, inb, axis=0)
    return out


def medial_depth(
    field: DistanceField,
    points: NDArray[np.float64],
    normals: NDArray[np.float64],
    *,
    reach: float = 15.0,
    step: float = 0.2,
    floor: float = 1.0,
) -> NDArray[np.float64]:
    """Per body surface point, the depth below it of the body's medial surface: the
    largest inner distance ``-field(p - s n)`` along the inward normal, s in [0, reach]
    (cm; for a limb of radius r, about r), at least ``floor`` cm (the field's voxel
    blurs thinner parts). A point of a thin part (a hand, a forearm) that is deeper
    than this inside it is nearer that part's other side.

    Parameters
    ----------
    field : the rest body's distance field; points, normals : (n, 3) rest surface points
        (cm) and their unit outward normals.

    Returns
    -------
    (n,) medial depths, cm, >= ``floor``.

    Examples
    --------
    On a sphere of radius 10 cm, the depth of its centre:

    >>> x = np.arange(-15.0, 16.0)
    >>> X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    >>> field = DistanceField(np.sqrt(X**2 + Y**2 + Z**2) - 10.0, [-15.0] * 3, 1.0)
    >>> P = np.array([[10.0, 0, 0], [0, 0, -10]])
    >>> medial_depth(field, P, P / 10.0).round(1).tolist()
    [10.0, 10.0]
    """
    s = np.arange(0.0, reach + 0.5 * step, step)
    out = np.zeros(len(points))
    for a in range(0, len(points), 4096):
        P, N = points[a : a + 4096], normals[a : a + 4096]
        Q = P[:, None, :] - s[None, :, None] * N[:, None, :]
        d = field.sample(Q.reshape(-1, 3)).reshape(len(P), len(s))
        out[a : a + 4096] = -d.min(axis=1)
    return np.maximum(out, floor)


def ownness(
    weights: NDArray[np.float64], body_weights: NDArray[np.float64]
) -> NDArray[np.float64]:
    """How much the body point under a fold vertex belongs to the vertex's own part, in
    [0, 1]: the cosine of the vertex's skin-weight vector with the body point's (rows of
    weights and body_weights, (n, J)), through a smoothstep over ``OWN_RANGE`` (C1, and
    exactly 0 for a foreign part such as a forearm over torso cloth, exactly 1 for the
    torso under it).

    Returns
    -------
    (n,) own-ness in [0, 1].

    Examples
    --------
    Skinned to the other joint (foreign), then to the same one (own):

    >>> ownness(np.eye(2), np.eye(2)[::-1]).tolist(), ownness(np.eye(2), np.eye(2)).tolist()
    ([0.0, 0.0], [1.0, 1.0])
    """
    dot = np.einsum("ij,ij->i", weights, body_weights)
    norm = np.sqrt(np.einsum("ij,ij->i", weights, weights))
    norm *= np.sqrt(np.einsum("ij,ij->i", body_weights, body_weights))
    c = dot / np.maximum(norm, 1e-12)
    lo, hi = OWN_RANGE
    x = np.clip((c - lo) / (hi - lo), 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def smooth_amount(
    amount: NDArray[np.float64],
    grid_shapes: Sequence[tuple[int, int]],
    vertex_offsets: NDArray[np.int64],
) -> NDArray[np.float64]:
    """The smooth envelope over each panel's (NR, NC) vertex grid of a push-out amount
    per vertex (n,): the 3 x 3 maximum, then the 5 x 5 mean, never below the amount
    itself (both filters are Lipschitz in their input: no switch).

    Parameters
    ----------
    amount : (n,) push-out amounts, cm, the panels' vertices one after the other.
    grid_shapes : (NR, NC) per panel, row-major vertex grids.
    vertex_offsets : (P+1,) start of each panel's vertices in ``amount``.

    Returns
    -------
    (n,) the envelope, cm.

    Examples
    --------
    One push in the middle of a 7 x 7 grid spreads over the grid, smoothly:

    >>> a = np.zeros(49)
    >>> a[24] = 1.0
    >>> s = smooth_amount(a, [(7, 7)], np.array([0, 49]))
    >>> int((s > 0).sum()), float(s.max()), bool(np.all(s >= a))
    (49, 1.0, True)
    """
    out = amount.copy()
    for i, shape in enumerate(grid_shapes):
        s = slice(vertex_offsets[i], vertex_offsets[i + 1])
        G = amount[s].reshape(shape)
        rows, cols = np.flatnonzero(G.any(axis=1)), np.flatnonzero(G.any(axis=0))
        if len(rows) == 0:
            continue
        r0, r1 = max(rows[0] - 4, 0), min(rows[-1] + 5, G.shape[0])
        c0, c1 = max(cols[0] - 4, 0), min(cols[-1] + 5, G.shape[1])
        g = G[r0:r1, c0:c1]
        env = ndimage.uniform_filter(ndimage.maximum_filter(g, size=3), 5, mode="nearest")
        H = G.copy()
        H[r0:r1, c0:c1] = np.maximum(env, g)
        out[s] = H.ravel()
    return out


def rest_push(
    V: NDArray[np.float64],
    L: NDArray[np.float64],
    t: NDArray[np.float64],
    Linv: NDArray[np.float64],
    field: DistanceField,
    grad: NDArray[np.float64],
    clearance: float,
    width: float,
    *,
    smooth: Callable[[NDArray], NDArray] | None,
    weld: Weld,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Step 4: the fold vertices V (n, 3) cm in rest space (each through its own blended
    transform: ``p @ L + t``, Linv the inverse of L), pushed out along the field gradient
    at their rest place ``grad`` (n, 3) by the capped :func:`ramp` of their distance
    (``smooth``: its envelope over the panel grid, :func:`smooth_amount`), then once more
    by the ramp of what is left (:func:`field_push`), and mapped forward through ``weld``.

    Returns
    -------
    The new V, and the indices of the vertices it moved by more than ``REQUERY_CM``.

    Examples
    --------
    Identity transforms (the rest pose) and the field of a sphere of radius 10 cm: a
    vertex 0.5 cm inside ends about the clearance outside, one 4 cm outside stays:

    >>> x = np.arange(-15.0, 16.0)
    >>> X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    >>> field = DistanceField(np.sqrt(X**2 + Y**2 + Z**2) - 10.0, [-15.0] * 3, 1.0)
    >>> V = np.array([[9.5, 0, 0], [0, 14.0, 0]])
    >>> L, t = np.tile(np.eye(3), (2, 1, 1)), np.zeros((2, 3))
    >>> W, far = rest_push(
    ...     V, L, t, L, field, V / np.linalg.norm(V, axis=1, keepdims=True), 0.2, 0.1,
    ...     smooth=None, weld=lambda D: D,
    ... )
    >>> np.linalg.norm(W, axis=1).round(2).tolist(), far.tolist()
    ([10.21, 14.0], [0])
    """
    q = np.einsum("nj,nji->ni", V - t, Linv)
    lo, hi = field.bounds  # beyond the box (10 cm round the body) no push
    inb = np.flatnonzero(np.all((q > lo) & (q < hi), axis=1))
    d = field.sample(np.take(q, inb, axis=0))
    near = inb[d < clearance + width]
    if len(near) == 0:
        return V, near
    amount = np.zeros(len(V))
    amount[near] = capped(ramp(d[d < clearance + width], clearance, width))
    if smooth is not None:
        amount = smooth(amount)
    moved = np.flatnonzero(amount > 0.0)
    G = np.take(grad, moved, axis=0)
    qm = np.take(q, moved, axis=0) + amount[moved, None] * G
    qm += field_push(field, qm, G, clearance, width)
    D = np.zeros_like(V)
    Lm = np.take(L, moved, axis=0)
    D[moved] = np.einsum("nj,nji->ni", qm - np.take(q, moved, axis=0), Lm)
    D = weld(D)
    # The vertices moved far enough for their nearest posed body vertex (step 5's
    # screen) to be asked again; the others keep the one found before the move.
    far = np.flatnonzero(np.einsum("ij,ij->i", D, D) > REQUERY_CM**2)
    return V + D, far


def posed_pass(
    V: NDArray[np.float64],
    surface,
    dist: NDArray[np.float64],
    j: NDArray[np.int64],
    *,
    screen: float,
    reach: float,
    clearance: float,
    width: float,
    weld: Weld,
    medial: NDArray[np.float64] | None = None,
    release: float = RELEASE,
) -> tuple[NDArray[np.float64], bool, NDArray[np.int64]]:
    """Step 5 on the posed body ``surface`` (a ``PosedSurface`` with this pose's geometry
    and k-d tree set).

    Parameters
    ----------
    V : (n, 3) fold vertices, cm (moved in place and returned).
    dist, j : (n, 1) distance to and index of every vertex's nearest posed body vertex
        within ``reach`` cm (inf / out of range beyond).
    screen : cm; the vertices less than this above their nearest body vertex's tangent
        plane are the ones asked (the ramp acts below ``clearance + width``).
    medial : (n_points,) the body's :func:`medial_depth` per vertex, or None.
    release : with ``medial``, a vertex deeper than ``release`` times the medial depth
        at its closest point is not pushed, and the total push of every vertex is at most
        ``SLOPE (release * medial - depth)`` (smoothly: :func:`ramp` of that) at the depth
        it is first seen at. Where a thin part (a forearm) sinks through the cloth, the push
        falls to 0 before the vertex reaches the part's middle, where the closest side
        (and the pseudonormal) turns over: the response stays a continuous, 1-Lipschitz
        function of the depth instead of jumping by the part's thickness; the vertex
        stays inside that part meanwhile (``SLOPE``-Lipschitz in the depth).

    Returns
    -------
    The moved V; whether the posed body was seen intersecting itself near the garment
    (the two one-rings disagreeing on the sign where the vertices end up); the indices
    of the vertices whose push the release limited (left inside a thin part on purpose).

    Examples
    --------
    A sphere of radius 10 cm as the posed body; a vertex 0.2 cm inside it ends at least
    ``clearance - width / 4`` outside, one far away is not asked:

    >>> import trimesh
    >>> from usdgarment.dress._posed_surface import PosedSurface
    >>> m = trimesh.creation.icosphere(subdivisions=2, radius=10.0)
    >>> B, F = np.asarray(m.vertices), np.asarray(m.faces, np.int64)
    >>> S = PosedSurface(F, len(B))
    >>> S.set_points(B)
    >>> V = np.array([[0.3, 0.2, 9.8], [0.0, 0.0, 20.0]])
    >>> dist, j = S.nearest(V, 1, 5.0)
    >>> W, overlaps, limited = posed_pass(
    ...     V.copy(), S, dist, j, screen=0.35, reach=5.0, clearance=0.2, width=0.1,
    ...     weld=lambda D: D,
    ... )
    >>> bool(S.signed_distance(W[:1], k=2)[0][0] > 0.17), W[1].tolist(), overlaps
    (True, [0.0, 0.0, 20.0], False)
    """
    S = surface
    B, Nv = S.points, S.vertex_normals
    j1 = np.minimum(j[:, 0], len(B) - 1)
    s = np.einsum("ij,ij->i", V - np.take(B, j1, axis=0), np.take(Nv, j1, axis=0))
    idx = np.flatnonzero(np.isfinite(dist[:, 0]) & (s < screen))
    # The two nearest vertices of the screened ones.
    nearest = S.nearest(V[idx], 2, reach)[1]
    overlaps = False
    allowance = None
    limited = np.zeros(len(V), bool)
    for _ in range(POSED_ROUNDS):
        if len(idx) == 0:
            break
        if medial is None:
            d, _, N = S.signed_distance(V[idx], k=2, nearest=nearest)
        else:
            d, _, N, m = S.signed_distance(V[idx], k=2, nearest=nearest, values=medial)
        # Seen intersecting itself where the vertices are now (after the pushes).
        overlaps = S.conflicts > 0
        ok = np.isfinite(d)
        push = np.zeros(len(idx))
        push[ok] = capped(ramp(d[ok], clearance, width))
        if medial is not None:
            if allowance is None:
                allowance = np.full(len(V), np.nan)
            # Set from the depth each vertex is first seen at.
            new = ok & np.isnan(allowance[idx])
            allowance[idx[new]] = ramp(-SLOPE * (release * m[new] + d[new]), 0.0, width)
            a = allowance[idx]
            limited[idx[push > a]] = True
            push = np.where(np.isnan(a), push, np.minimum(push, a))
            allowance[idx] = a - push
        act = push > 0.0
        if not act.any():
            break
        # The smooth ramp along the pseudonormal: no snap to the closest point.
        D = np.zeros_like(V)
        D[idx[act]] = push[act, None] * N[act]
        D = weld(D)
        V += D
        # Asked again: what moved by more than half a millimetre. A vertex moved less
        # was in the ramp's tail and is now where a second push would be below 0.4 mm.
        idx = np.flatnonzero(np.einsum("ij,ij->i", D, D) > 0.05**2)
        nearest = None
    return V, overlaps, np.flatnonzero(limited)


def shadow_push(
    V: NDArray[np.float64],
    B: NDArray[np.float64],
    F: NDArray[np.int64],
    candidates: NDArray[np.int64],
    inward: NDArray[np.float64],
    weights,
    body_weights: NDArray[np.float64],
    clearance: float,
    *,
    weld: Weld,
) -> NDArray[np.float64]:
    """Step 5a: fold vertices behind or inside a *foreign* body part (one they are not
    skinned to: a forearm over torso cloth), seen along their inward direction, go to
    that part's far side, between it and their own body.

    Each candidate vertex casts a ray from where it is along ``inward`` (n, 3) unit (its
    own body's direction); the hits on the posed body (B (m, 3), F (f, 3)) are own or
    foreign by :func:`ownness` >= 1/2 of the hit point's interpolated body weights. If the
    ray meets a foreign part before its own body, the vertex moves along the ray to the
    last foreign exit before the first own hit plus ``clearance`` (at most to the own
    hit less the clearance). The move is the chord of the part the ray crosses, which
    goes to 0 where the ray grazes it: a foreign part that sweeps through the cloth
    carries it round on the own body's side continuously, with no turn-over at the
    part's middle (where the closest side changes). Displacements go through ``weld``.
    V is moved in place and returned.

    Parameters
    ----------
    V : (n, 3) fold vertices, cm; candidates : indices of the ones asked.
    weights : (n, J) their skin weights (dense or sparse); body_weights : (m, J) the
        posed body's per vertex.
    clearance : cm.

    Examples
    --------
    An own sphere of radius 10 cm (joint 0) and a foreign one of radius 3 cm (joint 1)
    between it and a vertex at z = 20 cm: the vertex goes between the two:

    >>> import trimesh
    >>> own = trimesh.creation.icosphere(subdivisions=2, radius=10.0)
    >>> arm = trimesh.creation.icosphere(subdivisions=2, radius=3.0)
    >>> B = np.r_[own.vertices, arm.vertices + [0, 0, 15.0]]
    >>> F = np.r_[own.faces, arm.faces + len(own.vertices)].astype(np.int64)
    >>> BW = np.repeat(np.eye(2), [len(own.vertices), len(arm.vertices)], axis=0)
    >>> V = np.array([[0.3, 0.2, 20.0]])
    >>> inward = np.array([[0.0, 0, -1]])
    >>> W = shadow_push(V, B, F, np.array([0]), inward, np.eye(2)[:1], BW, 0.2, weld=lambda D: D)
    >>> bool(10.0 < W[0, 2] < 12.0)
    True
    """
    import igl

    cand = np.asarray(candidates, np.int64)
    if len(cand) == 0:
        return V
    U = np.take(inward, cand, axis=0)
    cand = cand[np.einsum("ij,ij->i", U, U) > 0.5]
    if len(cand) == 0:
        return V
    U = np.ascontiguousarray(np.take(inward, cand, axis=0))
    B = np.ascontiguousarray(B, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    tree = igl.AABB()
    tree.init(B, F)
    P = np.ascontiguousarray(V[cand])
    hits = tree.intersect_ray(B, F, P, U)
    cnt = np.fromiter(map(len, hits), np.int64, len(hits))
    if cnt.sum() == 0:
        return V
    H = np.array([h for hh in hits for h in hh], dtype=np.float64).reshape(-1, 4)
    ray = np.repeat(np.arange(len(cand)), cnt)
    f, t, bu, bv = H[:, 0].astype(np.int64), H[:, 1], H[:, 2], H[:, 3]
    keep = t > 0.0
    ray, f, t, bu, bv = ray[keep], f[keep], t[keep], bu[keep], bv[keep]
    order = np.lexsort((t, ray))
    ray, f, t, bu, bv = ray[order], f[order], t[order], bu[order], bv[order]
    corners = np.take(F, f, axis=0)
    bary = np.stack([1.0 - bu - bv, bu, bv], axis=1)
    wb = np.einsum("hc,hcj->hj", bary, np.take(body_weights, corners, axis=0))
    wv = weights[cand[ray]]
    wv = wv.toarray() if hasattr(wv, "toarray") else np.asarray(wv)
    own = ownness(wv, wb) >= 0.5
    # Exits: the ray leaves the part there (outward face normal along the ray).
    A = np.take(B, corners[:, 0], axis=0)
    n = np.cross(np.take(B, corners[:, 1], axis=0) - A, np.take(B, corners[:, 2], axis=0) - A)
    leaving = np.einsum("ij,ij->i", n, np.take(U, ray, axis=0)) > 0.0
    # First own hit per ray (inf: none).
    t_own = np.full(len(cand), np.inf)
    np.minimum.at(t_own, ray[own], t[own])
    before = ~own & (t < t_own[ray]) & leaving
    t_out = np.full(len(cand), -np.inf)
    np.maximum.at(t_out, ray[before], t[before])
    go = np.isfinite(t_out) & np.isfinite(t_own)
    if not go.any():
        return V
    move = np.minimum(t_out[go] + clearance, t_own[go] - clearance)
    move = np.maximum(move, 0.0)
    D = np.zeros_like(V)
    D[cand[go]] = move[:, None] * U[go]
    V += weld(D)
    return V


def exact_pass(
    V: NDArray[np.float64],
    B: NDArray[np.float64],
    F: NDArray[np.int64],
    clearance: float,
    skip: NDArray[np.int64] | None = None,
) -> NDArray[np.float64]:
    """Step 6: every vertex of V (n, 3) cm inside the posed body mesh (B (m, 3) cm, F
    (f, 3)) by libigl's fast winding number goes to its closest body point (AABB tree)
    plus the clearance; up to three rounds, on the vertices just moved. Right for any
    closed meshes, unions of overlapping ones included (two trees built per call).
    ``skip``: indices of vertices left where they are (step 5's released ones: their
    closest point is on the far side of a thin part half the time, a jump). V is moved
    in place and returned.

    Examples
    --------
    A vertex 1 cm inside a sphere of radius 10 cm (its flat faces are a little inside
    the sphere) goes to the clearance outside the mesh; one outside stays:

    >>> import trimesh
    >>> m = trimesh.creation.icosphere(subdivisions=2, radius=10.0)
    >>> V = np.array([[0.3, 0.2, 9.0], [0, 0, 15.0]])
    >>> W = exact_pass(V, np.asarray(m.vertices), np.asarray(m.faces), clearance=0.2)
    >>> np.linalg.norm(W, axis=1).round(1).tolist()
    [10.1, 15.0]
    """
    import igl

    B = np.ascontiguousarray(B, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    tree = None
    idx = np.arange(len(V)) if skip is None else np.setdiff1d(np.arange(len(V)), skip)
    for _ in range(3):
        P = np.ascontiguousarray(V[idx])
        inside = np.flatnonzero(igl.fast_winding_number(B, F, P) >= 0.5)
        if len(inside) == 0:
            break
        if tree is None:
            tree = igl.AABB()
            tree.init(B, F)
        _, _, C = tree.squared_distance(B, F, np.ascontiguousarray(P[inside]))
        i = idx[inside]
        out = C - V[i]
        out /= np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-12)
        V[i] = C + clearance * out
        idx = i
    return V
