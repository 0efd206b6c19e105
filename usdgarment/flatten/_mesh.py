"""Private mesh helpers for the flattening stage: input checks, disk topology, angles."""

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from usdgarment.geometry.mesh import corner_angles as _corner_angles
from usdgarment.geometry.mesh import signed_areas as signed_areas  # used across flatten/
from usdgarment.geometry.mesh import validate_mesh


def check_panel(V: ArrayLike, F: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Coerce and validate a panel ``(V, F)``; raise ValueError naming the argument."""
    return validate_mesh(V, F, distinct=True, all_used=True)


class DiskTopology:
    """Corner/half-edge tables of a consistently oriented disk-topology triangle mesh.

    Corner ``c = 3 t + k`` is vertex ``F[t, k]``; its half-edge runs from ``F[t, k]`` to
    ``F[t, k+1]``. Raises ValueError (naming ``F``) unless the mesh is one connected,
    edge-manifold, consistently oriented disk with a single boundary loop.
    """

    def __init__(self, F: NDArray[np.int64], n: int):
        m = len(F)
        self.n, self.m = n, m
        a = F.ravel()
        b = F[:, [1, 2, 0]].ravel()
        key = a * n + b
        order = np.argsort(key, kind="stable")
        if np.any(key[order][1:] == key[order][:-1]):
            raise ValueError(
                "F is not an edge-manifold, consistently oriented mesh "
                "(a directed edge is used twice)"
            )
        opp = np.searchsorted(key[order], b * n + a)
        opp = np.minimum(opp, len(key) - 1)
        has_twin = key[order][opp] == b * n + a
        nb = int(np.count_nonzero(~has_twin))
        if nb == 0:
            raise ValueError("F is a closed surface; flattening needs a disk (cut it open)")
        bsrc, bdst = a[~has_twin], b[~has_twin]
        if len(np.unique(bsrc)) != nb:
            raise ValueError("F has a non-manifold boundary vertex (two boundary fans)")
        self.boundary = np.zeros(n, bool)
        self.boundary[bsrc] = True
        self.bnext = np.full(n, -1, np.int64)
        self.bnext[bsrc] = bdst
        n_edges = (3 * m + nb) // 2
        if n - n_edges + m != 1:
            raise ValueError(f"F is not a disk: Euler characteristic {n - n_edges + m} != 1")
        g = sp.coo_matrix((np.ones(3 * m), (a, b)), shape=(n, n))
        ncomp, _ = sp.csgraph.connected_components(g, directed=False)
        if ncomp != 1:
            raise ValueError(f"F has {ncomp} connected components; flatten each on its own")
        loops, _ = sp.csgraph.connected_components(
            sp.coo_matrix((np.ones(nb), (bsrc, bdst)), shape=(n, n)), directed=False
        )
        if loops - (n - nb) != 1:
            raise ValueError(f"F has {loops - (n - nb)} boundary loops; a disk has one")
        self.corner_vertex = a
        # For corner c = (t, k): the vertex whose "next" corner is c, and whose "prev" is c.
        self.next_of = F[:, [2, 0, 1]].ravel()
        self.prev_of = F[:, [1, 2, 0]].ravel()
        self.interior = np.flatnonzero(~self.boundary)
        self.row = np.full(n, -1, np.int64)
        self.row[self.interior] = np.arange(len(self.interior))

    def boundary_loop(self) -> NDArray[np.int64]:
        """Boundary vertices in order, interior on the left (counter-clockwise)."""
        start = int(np.flatnonzero(self.boundary)[0])
        loop = [start]
        v = int(self.bnext[start])
        while v != start:
            loop.append(v)
            v = int(self.bnext[v])
        return np.asarray(loop, np.int64)


def corner_angles(P: NDArray[np.float64], F: NDArray[np.int64]) -> NDArray[np.float64]:
    """(3m,) interior angle at each corner ``3 t + k``, radians."""
    return _corner_angles(P, F).ravel()
