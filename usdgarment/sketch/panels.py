"""Panels of the rough garment: connected pieces between seams, named and checked (Sec. 3).

"The sketching process outputs a 3D surface mesh, which we cut along the seam and dart
lines." Seams separate panels: a panel is a connected set of faces whose shared edges are
not on a seam. Darts stay inside their panel (``Seam(kind="dart", panels=(p, p))``); a seam
with the same panel on both sides (a tube cut once, such as a pant leg's inner-leg seam)
is kept as ``Seam(kind="seam", panels=(p, p))`` and, like a dart, cut open when the panel
is split (``GarmentMesh.cut_edges``).

Names are deterministic, valid USD identifiers and say where the panel sits on the body:
``[part_][left|right_][front|back]`` where part is ``sleeve`` (over an arm) or ``leg``
(over a leg) and empty over the torso; left and right are the mannequin's (its left is
+x); the side is omitted for a panel holding both front and back faces (a tube). A panel
over the torso that straddles the centre line x = 0 is just ``front``, ``back`` (or
``body`` when it wraps around). Equal names get ``_2``, ``_3`` ... in a stable order.
"""

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from usdgarment.geometry.mesh import edge_keys, face_edges


class Panels(NamedTuple):
    """Panel id per face (m,), in the order of ``names``.

    Example
    -------
    >>> import numpy as np
    >>> V2 = np.array([[0.0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]]) * 10 + [-10, 100]
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])  # two squares, front side
    >>> torso = lambda X: ["torso"] * len(X)
    >>> panels = find_panels(F, 6, np.array([[1, 4]]), np.zeros(4, int), V2, torso)
    >>> [panels.names[p] for p in panels.panel]
    ['right_front', 'right_front', 'left_front', 'left_front']
    """

    panel: NDArray[np.int64]
    names: tuple[str, ...]


def find_panels(
    F: NDArray,
    n_vertices: int,
    cut: NDArray,
    side: NDArray,
    V2: NDArray,
    part_of: Callable[[NDArray], list[str]],
    *,
    centre_tolerance: float = 2.0,
) -> Panels:
    """Split the faces into panels along the seam edges ``cut`` and name them.

    Parameters
    ----------
    F : (m,3) int faces of the welded garment mesh.
    n_vertices : number of vertices of the mesh.
    cut : (k,2) vertex pairs, the seam edges (darts excluded).
    side : (m,) int, 0 for a front face, 1 for a back face.
    V2 : (n,2) view-plane position of every vertex, cm.
    part_of : maps (c,2) view-plane points to their body part (``"torso"``, ``"arm"``,
        ``"leg"``), e.g. ``BodyView.part``.
    centre_tolerance : a panel reaching farther than this (cm) on both sides of x = 0
        straddles the centre line.

    Returns
    -------
    Panels, ids in name order (torso before sleeves before legs, centre before left before
    right, front before back, then by height and x).

    Example
    -------
    >>> import numpy as np
    >>> V2 = np.array([[0.0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]]) * 10 + [-10, 100]
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])  # two squares, front side
    >>> torso = lambda X: ["torso"] * len(X)
    >>> panels = find_panels(F, 6, np.array([[1, 4]]), np.zeros(4, int), V2, torso)
    >>> panels.panel.tolist(), panels.names  # cut at x = 0: the body's right is -x
    ([1, 1, 0, 0], ('left_front', 'right_front'))
    >>> find_panels(F, 6, np.zeros((0, 2), int), np.zeros(4, int), V2, torso).names
    ('front',)
    """
    F = np.asarray(F, np.int64)
    label = _components(F, n_vertices, cut)
    ncomp = int(label.max()) + 1 if len(label) else 0
    P = V2[F]  # (m,3,2)
    e1, e2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) + 1e-12
    cen = P.mean(axis=1)
    w = np.bincount(label, area, ncomp)
    centroid = (
        np.column_stack(
            [
                np.bincount(label, area * cen[:, 0], ncomp),
                np.bincount(label, area * cen[:, 1], ncomp),
            ]
        )
        / w[:, None]
    )
    xmin = np.full(ncomp, np.inf)
    xmax = np.full(ncomp, -np.inf)
    np.minimum.at(xmin, label, P[:, :, 0].min(axis=1))
    np.maximum.at(xmax, label, P[:, :, 0].max(axis=1))
    parts = part_of(centroid)
    names, sort_keys = [], []
    for c in range(ncomp):
        sides = np.unique(side[label == c])
        side_tag = ("front", "back")[int(sides[0])] if len(sides) == 1 else ""
        if xmin[c] < -centre_tolerance and xmax[c] > centre_tolerance:
            lateral = ""
        else:
            lateral = "left" if centroid[c, 0] > 0 else "right"
        p = "torso" if lateral == "" else parts[c]
        if lateral == "":
            name = side_tag or "body"
        else:
            word = {"arm": "sleeve", "leg": "leg"}.get(p, "")
            name = "_".join(t for t in (word, lateral, side_tag) if t)
        names.append(name)
        sort_keys.append(
            (
                {"torso": 0, "arm": 1, "leg": 2}.get(p, 3),
                {"": 0, "left": 1, "right": 2}[lateral],
                {"front": 0, "back": 1, "": 2}[side_tag],
                -float(centroid[c, 1]),
                float(centroid[c, 0]),
            )
        )
    order = sorted(range(ncomp), key=lambda c: sort_keys[c])
    rank = np.empty(ncomp, np.int64)
    rank[order] = np.arange(ncomp)
    final, seen = [], {}
    for c in order:
        base = names[c]
        seen[base] = seen.get(base, 0) + 1
        final.append(base if seen[base] == 1 else f"{base}_{seen[base]}")
    return Panels(rank[label], tuple(final))


def _components(F: NDArray, n_vertices: int, cut: NDArray) -> NDArray[np.int64]:
    """Label (m,) of the connected face components when edges in ``cut`` are not crossed."""
    m = len(F)
    key = edge_keys(face_edges(F), n_vertices).reshape(-1)
    face = np.repeat(np.arange(m), 3)
    order = np.argsort(key, kind="stable")
    ks = key[order]
    same = np.flatnonzero(ks[1:] == ks[:-1])
    f1, f2 = face[order[same]], face[order[same + 1]]
    if len(cut):
        ck = np.unique(edge_keys(np.asarray(cut, np.int64).reshape(-1, 2), n_vertices))
        keep = ~np.isin(ks[same], ck)
        f1, f2 = f1[keep], f2[keep]
    g = sp.coo_matrix((np.ones(len(f1)), (f1, f2)), shape=(m, m))
    return sp.csgraph.connected_components(g, directed=False)[1]
