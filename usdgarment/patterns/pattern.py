"""One sewing pattern per panel: true-size outline split into cut line, seams and darts.

Paper Sec. 4.4 (patterns from the unfolded panels) and Sec. 6.1 ("we first rotate the
pattern so that the vertical axis corresponds to the major axis of the associated body
part"): ``make_pattern`` takes the flattened panel (``usdgarment.flatten.abf``), turns it so
that its grain line is vertical and labels every piece of its border.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from usdgarment.geometry import nearest_on_polyline as _nearest_on_polyline
from usdgarment.geometry import signed_areas
from usdgarment.sketch.garment_mesh import GarmentMesh

SEGMENT_KINDS = ("cut", "seam", "dart")


@dataclass(frozen=True, eq=False)
class Segment:
    """A run of pattern border with one meaning.

    Attributes
    ----------
    kind : "cut" (garment border: hem, neck, ...), "seam" (sewn to another panel) or
        "dart" (one leg of a dart opened inside this panel).
    vertices : (k+1,) int64, local pattern vertices in loop order (k border edges).
    loop : index into ``Pattern.loops``.
    name : the seam's or dart's name (``Seam.name``); "" for a cut line.
    other : for a seam, the name of the panel it joins; for a dart, this panel; "" else.
    leg : for a dart, 1 for the leg traversed from the garment border towards the apex,
        2 for the leg coming back; 0 otherwise.

    Examples
    --------
    Two flat 10 x 30 cm panels, mirror images through x = 0 sewn along it (their own
    xy is an exact flattening):

    >>> import numpy as np
    >>> from usdgarment.patterns import make_pattern
    >>> from usdgarment.sketch import GarmentMesh, Seam
    >>> V = np.array([[-10.0, 0, 0], [0, 0, 0], [10, 0, 0], [-10, 30, 0], [0, 30, 0], [10, 30, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    >>> side = Seam("side", "seam", (0, 1), np.array([[1, 4]]))
    >>> g = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("left", "right"), (side,))
    >>> left, right = (make_pattern(g, p, g.split_panel(p).V[:, :2]) for p in (0, 1))
    >>> [(s.kind, s.name, s.other, s.vertices.tolist()) for s in left.segments]
    [('seam', 'side', 'right', [1, 2]), ('cut', '', '', [2, 3, 0, 1])]
    """

    kind: str
    vertices: NDArray[np.int64]
    loop: int
    name: str = ""
    other: str = ""
    leg: int = 0


@dataclass(frozen=True, eq=False)
class Pattern:
    """The sewing pattern of one panel, true size, grain line along +y.

    Attributes
    ----------
    name : panel name (``GarmentMesh.panel_names[panel]``).
    panel : panel id.
    UV : (n,2) float64, pattern positions in cm; 2D area = 3D area when the input UV was
        area-normalised (``abf`` does that); bounding box minimum at (0, 0).
    F : (m,3) int64, triangles indexing UV, counter-clockwise (positive area).
    V : (n,3) float64, the 3D position (cm) of each pattern vertex.
    vertices : (n,) int64, garment vertex each pattern vertex copies.
    faces : (m,) int64, garment face each pattern triangle is.
    loops : border loops, (k,) int64 local vertex indices each, in order with the
        pattern on the left; ``loops[0]`` is the outer outline (counter-clockwise).
    segments : the border split into labelled runs, in loop order.
    angle : rotation (radians, counter-clockwise) applied to the input UV.
    mirrored : whether the input UV was mirrored (u -> -u) first because it was
        clockwise, so that the pattern shows the outside of the garment.

    Examples
    --------
    Two flat 10 x 30 cm panels, mirror images through x = 0 sewn along it (their own
    xy is an exact flattening):

    >>> import numpy as np
    >>> from usdgarment.patterns import make_pattern
    >>> from usdgarment.sketch import GarmentMesh, Seam
    >>> V = np.array([[-10.0, 0, 0], [0, 0, 0], [10, 0, 0], [-10, 30, 0], [0, 30, 0], [10, 30, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    >>> side = Seam("side", "seam", (0, 1), np.array([[1, 4]]))
    >>> g = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("left", "right"), (side,))
    >>> left, right = (make_pattern(g, p, g.split_panel(p).V[:, :2]) for p in (0, 1))
    >>> left.name, left.area, left.size.tolist(), left.F.shape
    ('left', 300.0, [10.0, 30.0], (2, 3))
    >>> [len(loop) for loop in left.loops], bool(left.UV.min() == 0)
    ([4], True)
    """

    name: str
    panel: int
    UV: NDArray[np.float64]
    F: NDArray[np.int64]
    V: NDArray[np.float64]
    vertices: NDArray[np.int64]
    faces: NDArray[np.int64]
    loops: tuple[NDArray[np.int64], ...]
    segments: tuple[Segment, ...]
    angle: float = 0.0
    mirrored: bool = False

    @property
    def area(self) -> float:
        """2D area of the pattern in cm^2."""
        return float(signed_areas(self.F, self.UV).sum())

    @property
    def size(self) -> NDArray[np.float64]:
        """(2,) width and height of the pattern's bounding box in cm."""
        return self.UV.max(axis=0) - self.UV.min(axis=0)

    def direction_from_3d(self, direction: ArrayLike) -> NDArray[np.float64]:
        """Unit (2,) pattern direction that best maps onto the 3D ``direction`` (least
        squares through the per-triangle Jacobians, area weighted)."""
        return _from_3d(self.V, self.F, self.UV, np.asarray(direction, dtype=np.float64))

    def outline(self, loop: int = 0) -> NDArray[np.float64]:
        """(k,2) cm, the points of border loop ``loop`` in order (not closed)."""
        return self.UV[self.loops[loop]]

    def border_partner(self, P: ArrayLike) -> NDArray[np.object_]:
        """(k,) the seam partner (``Segment.other``, "" if none) of the outer outline's
        edge nearest to each pattern point of P (k,2) cm."""
        P = np.asarray(P, dtype=np.float64).reshape(-1, 2)
        loop = self.loops[0]
        other = np.full(len(loop), "", dtype=object)
        pos = {int(v): i for i, v in enumerate(loop)}
        for sg in self.segments:
            if sg.loop == 0 and sg.kind == "seam":
                other[[pos[int(v)] for v in sg.vertices[:-1]]] = sg.other
        return other[_nearest_on_polyline(P, self.UV[loop], closed=True)[1]]


def make_pattern(
    garment: GarmentMesh, p: int, UV: ArrayLike, *, grain: ArrayLike | None = None
) -> Pattern:
    """Build the sewing pattern of panel ``p`` from its flattening.

    Parameters
    ----------
    garment : the garment; its seams and darts label the border.
    p : panel id.
    UV : (n,2) float, the flattened panel in cm, one row per vertex of
        ``garment.split_panel(p)`` (as ``usdgarment.flatten.abf`` returns it).
    grain : the grain direction (the body-part axis, Sec. 6.1), either a (3,) direction
        in garment space (mapped into the pattern through the per-triangle Jacobians of
        the flattening, area weighted) or a (2,) direction in the frame of ``UV``. When
        None, the pattern's principal axis (largest second moment of area) is used, with
        its sign chosen so that it points up the garment (+y in 3D; +x, then +z
        for a horizontal axis).

    Returns
    -------
    Pattern whose grain line is +y, translated so its bounding box starts at (0, 0).

    Raises
    ------
    ValueError
        if ``p`` or ``UV`` or ``grain`` is malformed, the flattening has zero area, or the
        panel border is not a set of simple loops.

    Examples
    --------
    A flat 20 x 20 cm panel with a 10 cm dart down from the middle of its top border
    (closed: its own xy is the flattening):

    >>> import numpy as np
    >>> from usdgarment.patterns import make_pattern
    >>> from usdgarment.sketch import GarmentMesh, Seam
    >>> x, y = (c.ravel() for c in np.meshgrid([0.0, 10, 20], [0.0, 10, 20]))
    >>> a = np.array([0, 1, 3, 4])
    >>> F = np.r_[np.c_[a, a + 1, a + 4], np.c_[a, a + 4, a + 3]]
    >>> dart = Seam("dart", "dart", (0, 0), np.array([[7, 4]]))
    >>> g = GarmentMesh(np.c_[x, y, 0 * x], F, np.zeros(8, int), ("front",), (dart,))
    >>> p = make_pattern(g, 0, g.split_panel(0).V[:, :2], grain=[0, 1])
    >>> p.name, p.area, p.size.tolist(), len(p.UV)
    ('front', 400.0, [20.0, 20.0], 10)
    >>> [(s.kind, s.leg) for s in p.segments]
    [('dart', 1), ('dart', 2), ('cut', 0)]
    """
    if not 0 <= int(p) < len(garment.panel_names):
        raise ValueError(f"p={p} is not a panel id (0..{len(garment.panel_names) - 1})")
    p = int(p)
    pm = garment.split_panel(p)
    if len(pm.F) == 0:
        raise ValueError(f"panel {p} has no faces")
    UV = np.array(UV, dtype=np.float64)
    if UV.shape != (len(pm.V), 2):
        raise ValueError(f"UV must have shape ({len(pm.V)},2) for panel {p}, got {UV.shape}")
    if not np.isfinite(UV).all():
        raise ValueError("UV must be finite")
    F = pm.F.astype(np.int64)
    g2 = None
    if grain is not None:
        g = np.asarray(grain, dtype=np.float64).ravel()
        if g.shape not in ((2,), (3,)) or not np.isfinite(g).all() or not np.any(g):
            raise ValueError(f"grain must be a nonzero (2,) or (3,) direction, got {grain!r}")
        if len(g) == 2:
            g2 = g
    total = signed_areas(F, UV).sum()
    if total == 0.0:
        raise ValueError("UV has zero area")
    mirrored = bool(total < 0.0)
    if mirrored:
        UV[:, 0] = -UV[:, 0]
        if g2 is not None:
            g2 = g2 * np.array([-1.0, 1.0])
    if grain is None:
        g2 = _principal_axis(UV, F)
        # Point it up the garment (+y in 3D); if it is horizontal, along +x, then +z.
        g3 = _to_3d(pm.V, F, UV, g2)
        tol = 1e-9 * np.linalg.norm(g3)
        lead = next((g3[k] for k in (1, 0, 2) if abs(g3[k]) > tol), 0.0)
        if lead < 0.0:
            g2 = -g2
    elif g2 is None:
        g2 = _from_3d(pm.V, F, UV, np.asarray(grain, dtype=np.float64).ravel())
    angle = float(np.pi / 2 - np.arctan2(g2[1], g2[0]))
    c, s = np.cos(angle), np.sin(angle)
    UV = UV @ np.array([[c, s], [-s, c]])
    UV -= UV.min(axis=0)
    loops = _border_loops(F, len(UV))
    loops.sort(key=lambda lp: (-abs(_loop_area(UV[lp])), int(lp.min())))
    codes = [
        _edge_codes(garment, p, pm.vertices[lp], pm.vertices[np.roll(lp, -1)]) for lp in loops
    ]
    loops, codes = zip(
        *(_start_at_change(lp, cd) for lp, cd in zip(loops, codes, strict=True)), strict=True
    )
    segments = tuple(
        seg
        for i, (lp, cd) in enumerate(zip(loops, codes, strict=True))
        for seg in _segments(garment, p, i, lp, cd)
    )
    return Pattern(
        name=garment.panel_names[p],
        panel=p,
        UV=UV,
        F=F,
        V=pm.V,
        vertices=pm.vertices.astype(np.int64),
        faces=pm.faces.astype(np.int64),
        loops=tuple(loops),
        segments=segments,
        angle=angle,
        mirrored=mirrored,
    )


def _loop_area(P: NDArray) -> float:
    Q = np.roll(P, -1, axis=0)
    return float(0.5 * np.sum(P[:, 0] * Q[:, 1] - Q[:, 0] * P[:, 1]))


def _jacobians(V: NDArray, F: NDArray, UV: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Per face: S_s, S_t (m,3) of the map pattern -> 3D and the 3D area (m,)."""
    q1, q2, q3 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    s = UV[F, 0]
    t = UV[F, 1]
    a2 = signed_areas(F, UV)
    ok = np.abs(a2) > 1e-12 * max(np.abs(a2).max(), 1e-300)
    d = np.where(ok, 2.0 * a2, 1.0)[:, None]
    Ss = (
        q1 * (t[:, 1] - t[:, 2])[:, None]
        + q2 * (t[:, 2] - t[:, 0])[:, None]
        + q3 * (t[:, 0] - t[:, 1])[:, None]
    ) / d
    St = (
        q1 * (s[:, 2] - s[:, 1])[:, None]
        + q2 * (s[:, 0] - s[:, 2])[:, None]
        + q3 * (s[:, 1] - s[:, 0])[:, None]
    ) / d
    w = 0.5 * np.linalg.norm(np.cross(q2 - q1, q3 - q1), axis=1) * ok
    return Ss, St, w


def _to_3d(V: NDArray, F: NDArray, UV: NDArray, g2: NDArray) -> NDArray[np.float64]:
    """Area-weighted 3D image of the pattern direction ``g2``."""
    Ss, St, w = _jacobians(V, F, UV)
    return (w[:, None] * (Ss * g2[0] + St * g2[1])).sum(axis=0)


def _from_3d(V: NDArray, F: NDArray, UV: NDArray, g3: NDArray) -> NDArray[np.float64]:
    """Unit pattern direction best mapping onto the 3D direction ``g3`` (least squares)."""
    Ss, St, w = _jacobians(V, F, UV)
    g3 = g3 / np.linalg.norm(g3)
    # Per face solve J x = g3 in the least-squares sense: x = (J^T J)^-1 J^T g3.
    a, b, c = (Ss * Ss).sum(1), (Ss * St).sum(1), (St * St).sum(1)
    r0, r1 = Ss @ g3, St @ g3
    det = a * c - b * b
    good = (det > 0) & (w > 0)
    det = np.where(good, det, 1.0)
    x = np.stack([(c * r0 - b * r1) / det, (a * r1 - b * r0) / det], axis=1)
    g2 = (w[good, None] * x[good]).sum(axis=0)
    n = np.linalg.norm(g2)
    if not n > 0:
        raise ValueError(f"grain {g3.tolist()} is normal to the panel; it has no 2D direction")
    return g2 / n


def _principal_axis(UV: NDArray, F: NDArray) -> NDArray[np.float64]:
    """Unit axis of the largest second moment of area of the 2D triangles."""
    A = signed_areas(F, UV)
    P = UV[F]  # (m,3,2)
    s = P.sum(axis=1)
    # Exact per-triangle integral of x x^T: A/12 (sum_i v_i v_i^T + s s^T).
    M = (
        A[:, None, None] / 12.0 * (np.einsum("mki,mkj->mij", P, P) + s[:, :, None] * s[:, None, :])
    ).sum(0)
    At = A.sum()
    mu = (A[:, None] * s / 3.0).sum(axis=0) / At
    C = M / At - np.outer(mu, mu)
    _, vecs = np.linalg.eigh(C)
    g = vecs[:, -1]
    # eigh's sign is arbitrary; fix one so the result does not depend on it.
    return g if (g[1], g[0]) >= (0.0, 0.0) else -g


def _border_loops(F: NDArray, n: int) -> list[NDArray[np.int64]]:
    """Border loops of an oriented triangle mesh, each following its half-edges."""
    a = F.ravel()
    b = F[:, [1, 2, 0]].ravel()
    key = np.minimum(a, b) * n + np.maximum(a, b)
    uniq, inv, count = np.unique(key, return_inverse=True, return_counts=True)
    border = count[inv] == 1
    ba, bb = a[border], b[border]
    if len(ba) == 0:
        raise ValueError("the panel has no border (closed surface); it cannot be a pattern")
    if len(np.unique(ba)) != len(ba):
        raise ValueError("the panel border touches itself at a vertex (not a set of simple loops)")
    nxt = np.full(n, -1, np.int64)
    nxt[ba] = bb
    seen = np.zeros(n, bool)
    loops = []
    for start in np.sort(ba):
        if seen[start]:
            continue
        loop = [start]
        seen[start] = True
        v = nxt[start]
        while v != start:
            if v < 0 or seen[v]:
                raise ValueError("the panel border is not a set of closed loops")
            seen[v] = True
            loop.append(v)
            v = nxt[v]
        loops.append(np.array(loop, np.int64))
    return loops


def _edge_codes(garment: GarmentMesh, p: int, ga: NDArray, gb: NDArray) -> NDArray[np.int64]:
    """Label of each directed border edge ga->gb (garment vertices).

    -1: cut line; 3 s: seam ``garment.seams[s]``; 3 s + 1 / 3 s + 2: dart s, leg 1 / 2.
    """
    n = len(garment.V)
    codes = np.full(len(ga), -1, np.int64)
    edge_key = np.minimum(ga, gb) * n + np.maximum(ga, gb)
    for si in range(len(garment.seams) - 1, -1, -1):  # earlier seams win on a shared edge
        seam = garment.seams[si]
        if p not in seam.panels or len(seam.edges) == 0:
            continue
        E = np.asarray(seam.edges, dtype=np.int64).reshape(-1, 2)
        hit = np.isin(edge_key, np.minimum(E[:, 0], E[:, 1]) * n + np.maximum(E[:, 0], E[:, 1]))
        if seam.kind == "dart":
            pos = np.full(n, -1, np.int64)
            chain = _chain(E)
            pos[chain] = np.arange(len(chain))
            towards_apex = pos[gb] > pos[ga]
            codes[hit] = 3 * si + np.where(towards_apex[hit], 1, 2)
        else:
            codes[hit] = 3 * si
    return codes


def _chain(E: NDArray[np.int64]) -> NDArray[np.int64]:
    """Vertex sequence of an ordered edge chain, starting at the start of ``E[0]``."""
    if len(E) == 1:
        return E[0].copy()
    first = E[0] if E[0, 1] in E[1] else E[0, ::-1]
    seq = [first[0], first[1]]
    for e in E[1:]:
        seq.append(e[1] if e[0] == seq[-1] else e[0])
    return np.array(seq, np.int64)


def _start_at_change(loop: NDArray, codes: NDArray) -> tuple[NDArray, NDArray]:
    """Rotate a loop so it starts where its label changes (segments then never wrap)."""
    change = np.flatnonzero(codes != np.roll(codes, 1))
    k = int(change[0]) if len(change) else 0
    return np.roll(loop, -k), np.roll(codes, -k)


def _segments(
    garment: GarmentMesh, p: int, li: int, loop: NDArray, codes: NDArray
) -> list[Segment]:
    bounds = np.flatnonzero(np.diff(codes)) + 1
    starts = np.concatenate([[0], bounds])
    ends = np.concatenate([bounds, [len(codes)]])
    closed = np.concatenate([loop, loop[:1]])
    out = []
    for s0, s1 in zip(starts, ends, strict=True):
        code = int(codes[s0])
        verts = closed[s0 : s1 + 1].copy()
        if code < 0:
            out.append(Segment("cut", verts, li))
            continue
        seam = garment.seams[code // 3]
        if seam.kind == "dart":
            out.append(Segment("dart", verts, li, seam.name, garment.panel_names[p], code % 3))
        else:
            q = seam.panels[1] if seam.panels[0] == p else seam.panels[0]
            out.append(Segment("seam", verts, li, seam.name, garment.panel_names[q]))
    return out
