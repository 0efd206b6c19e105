"""The rough garment as one welded triangle mesh with panels, seams and darts (Sec. 3)."""

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True, eq=False)
class Seam:
    """A seam between two panels, or a dart inside one panel (``panels[0] == panels[1]``).

    ``edges`` are (k,2) welded vertex pairs along the seam line, in order along it. For a
    dart the edges run from the panel border to the dart's apex; cutting the panel along
    them opens the dart into two legs that are sewn together again.

    Example
    -------
    >>> import numpy as np
    >>> dart = Seam("waist_dart", "dart", (0, 0), np.array([[3, 7], [7, 9]]))  # border to apex
    >>> dart.kind, dart.panels[0] == dart.panels[1]
    ('dart', True)
    """

    name: str
    kind: str  # "seam" | "dart"
    panels: tuple[int, int]
    edges: NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class GarmentMesh:
    """A garment surface: vertices are shared (welded) across seams and darts.

    Attributes
    ----------
    V : (n,3) float64, vertex positions in cm.
    F : (m,3) int64, triangles, consistently oriented with normals pointing away from the
        body.
    panel : (m,) int64, panel id per face, indexing ``panel_names``.
    panel_names : one name per panel (valid USD prim names).
    seams : the seams between panels and the darts inside panels.
    pinned : (p,) int64, vertices that keep their place (e.g. a waist line).

    Example
    -------
    >>> import numpy as np
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])  # two squares side by side
    >>> seam = Seam("side", "seam", (0, 1), np.array([[1, 4]]))
    >>> g = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("left", "right"), (seam,))
    >>> g.panel_names, len(g.seams), g.pinned.size
    (('left', 'right'), 1, 0)
    """

    V: NDArray[np.float64]
    F: NDArray[np.int64]
    panel: NDArray[np.int64]
    panel_names: tuple[str, ...]
    seams: tuple[Seam, ...] = ()
    pinned: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))

    def with_points(self, V: ArrayLike) -> "GarmentMesh":
        """The same garment with new vertex positions."""
        V = np.asarray(V, dtype=np.float64)
        if V.shape != self.V.shape:
            raise ValueError(f"V has shape {V.shape}, expected {self.V.shape}")
        return GarmentMesh(V, self.F, self.panel, self.panel_names, self.seams, self.pinned)

    def cut_edges(self) -> NDArray[np.int64]:
        """(k,2) vertex pairs (sorted) along which panels are cut: every dart edge, and
        every edge of a seam that has the same panel on both sides (a tube closed onto
        itself, e.g. a pant leg's inner-leg seam).

        Seams between two panels need no listing here: faces of different panels are
        separated anyway.
        """
        darts = [s.edges for s in self.seams if s.kind == "dart" or s.panels[0] == s.panels[1]]
        if not darts:
            return np.zeros((0, 2), np.int64)
        return np.sort(np.concatenate(darts).astype(np.int64), axis=1)

    def split_panel(self, p: int) -> "PanelMesh":
        """Panel ``p`` as its own mesh, cut open along its darts (see ``cut_mesh``)."""
        faces = np.flatnonzero(self.panel == p)
        Vp, Fp, vmap = cut_mesh(self.V, self.F[faces], self.cut_edges())
        return PanelMesh(Vp, Fp, vmap, faces)


@dataclass(frozen=True, eq=False)
class PanelMesh:
    """One panel cut out of a ``GarmentMesh``.

    ``vertices[i]`` is the garment vertex that local vertex ``i`` copies; ``faces[j]`` the
    garment face that local face ``j`` is.

    Example
    -------
    >>> import numpy as np
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])  # two squares side by side
    >>> seam = Seam("side", "seam", (0, 1), np.array([[1, 4]]))
    >>> g = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("left", "right"), (seam,))
    >>> right = g.split_panel(1)
    >>> right.vertices.tolist(), right.faces.tolist()  # garment vertices and faces it copies
    ([1, 2, 5, 4], [2, 3])
    """

    V: NDArray[np.float64]
    F: NDArray[np.int64]
    vertices: NDArray[np.int64]
    faces: NDArray[np.int64]


def cut_mesh(
    V: ArrayLike, F: ArrayLike, cut: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """Compact the mesh ``(V, F)`` and cut it open along the edges ``cut``.

    Two face corners at one vertex stay one vertex when they are connected through faces
    sharing an edge at that vertex that is not in ``cut``; otherwise each fan of faces gets
    its own copy of the vertex. Vertices of ``V`` that ``F`` does not use are dropped.

    Returns ``(V2, F2, vmap)`` with ``V2 = V[vmap]``.

    Example
    -------
    >>> import numpy as np
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
    >>> V2, F2, source = cut_mesh(V, F, np.array([[1, 4]]))  # cut along the middle edge
    >>> len(V2), source.tolist()  # vertices 1 and 4 are doubled
    (8, [0, 1, 4, 3, 1, 2, 5, 4])
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    cut = np.asarray(cut, dtype=np.int64).reshape(-1, 2)
    m = len(F)
    corner = np.arange(3 * m).reshape(m, 3)
    # Half-edges (a, b) with the corners of a and b in their face.
    a = F.ravel()
    b = F[:, [1, 2, 0]].ravel()
    ca = corner.ravel()
    cb = corner[:, [1, 2, 0]].ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    n = int(F.max()) + 1 if m else 0
    key = lo * max(n, 1) + hi
    order = np.argsort(key, kind="stable")
    ks = key[order]
    same = np.flatnonzero(ks[1:] == ks[:-1])
    h1, h2 = order[same], order[same + 1]
    if len(cut):
        cutkey = np.unique(np.sort(cut, axis=1) @ np.array([max(n, 1), 1]))
        keep = ~np.isin(key[h1], cutkey)
        h1, h2 = h1[keep], h2[keep]
    # Opposite half-edges: a1 == b2 and b1 == a2 for consistently oriented faces; match
    # corners by vertex to be safe about orientation.
    c1a, c1b, c2a, c2b = ca[h1], cb[h1], ca[h2], cb[h2]
    same_dir = a[h1] == a[h2]
    rows = np.concatenate([c1a, c1b])
    cols = np.concatenate([np.where(same_dir, c2a, c2b), np.where(same_dir, c2b, c2a)])
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * m, 3 * m))
    ncomp, label = sp.csgraph.connected_components(graph, directed=False)
    # Number the new vertices by first appearance so the result is deterministic.
    _, first = np.unique(label, return_index=True)
    rank = np.empty(ncomp, np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(ncomp)
    F2 = rank[label].reshape(m, 3)
    vmap = np.empty(ncomp, np.int64)
    vmap[F2.ravel()] = F.ravel()
    return V[vmap], F2, vmap


def disk_report(garment: GarmentMesh, p: int) -> tuple[bool, int, int]:
    """Whether panel ``p``, cut open along its darts, is a topological disk.

    Returns ``(is_disk, euler_characteristic, boundary_loops)``; a disk has Euler
    characteristic ``V - E + F = 1`` and exactly one boundary loop.

    Example
    -------
    >>> import numpy as np
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]])
    >>> F = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])  # two squares side by side
    >>> seam = Seam("side", "seam", (0, 1), np.array([[1, 4]]))
    >>> g = GarmentMesh(V, F, np.array([0, 0, 1, 1]), ("left", "right"), (seam,))
    >>> disk_report(g, 0)  # a disk: Euler characteristic 1, one boundary loop
    (True, 1, 1)
    """
    Fp = garment.split_panel(p).F
    if len(Fp) == 0:
        return False, 0, 0
    n = int(Fp.max()) + 1
    E = np.sort(np.stack([Fp, np.roll(Fp, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
    key, count = np.unique(E[:, 0] * n + E[:, 1], return_counts=True)
    chi = len(np.unique(Fp)) - len(key) + len(Fp)
    b = key[count == 1]
    loops = 0
    if len(b):
        g = sp.coo_matrix((np.ones(len(b)), (b // n, b % n)), shape=(n, n))
        _, lab = sp.csgraph.connected_components(g, directed=False)
        loops = len(np.unique(lab[np.concatenate([b // n, b % n])]))
    return bool(chi == 1 and loops == 1 and count.max() <= 2), int(chi), int(loops)
