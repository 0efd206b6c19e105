"""Glue the moved triangles back into one welded mesh (paper Sec. 4.3, Eq. 3)."""

import logging

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike, NDArray

from usdgarment.develop._mesh import check_mesh

log = logging.getLogger(__name__)


class Glue:
    """Precomputed gluing of one mesh's triangle soups (paper Sec. 4.3, Eq. 3).

    Build once per mesh (topology and pins); call :meth:`solve` once per iteration.

    Eq. 3 minimises ``Σ_j ‖Ṽ_j V_j⁻¹ − I‖²_F`` over the glued vertex positions ṽ of the
    whole garment at once (all panels, vertices welded across seams), where V_j is the
    local frame of the moved triangle j (Sec. 4.2) and Ṽ_j that of the glued one, both
    ``(v4 − v1, v4 − v2, v4 − v3)`` after Sumner and Popović 2004 (SP04): the deformation
    gradient from the moved to the glued triangle should be the identity, so that the
    glued triangle keeps the moved triangle's normal, shape and size.

    The fourth vertex. For the moved triangle v4 = v1 + c/√|c| with c = (v2 − v1) × (v3 −
    v1) (SP04's offset, which scales like an edge). For the glued triangle ṽ4 is an extra
    unknown per triangle, as in SP04, so Eq. 3 stays linear. It appears only in its own
    triangle's three residuals, so it is eliminated exactly per triangle (a 4×4 Schur
    complement) before assembly: the global system has only the n vertex unknowns and
    the same minimiser as the (n + m)-unknown one. The energy is translation invariant,
    and once ṽ4 is free it reduces to the in-plane mismatch ``‖(Ẽ − E)E⁺‖²`` of the
    triangle edges.

    Solver. The x, y and z residuals decouple and share one matrix: the normal equations
    ``K x = b`` with K (n×n, symmetric positive semi-definite, a Laplacian-like pattern)
    and three right-hand sides. Pinned vertices are hard constraints, eliminated from the
    unknowns (``K_ff x_f = b_f − K_fp x_p``). A connected piece with no pinned vertex is
    fixed in translation by holding one vertex during the solve and then shifting the
    piece so that its vertices' mean offset from the moved triangles' corners is zero,
    the energy minimiser closest to the moved triangles. ``K_ff`` is symmetric positive
    definite; its values change every iteration (V_j does), its pattern does not: a
    fill-reducing order of the free unknowns (SuperLU's minimum degree on the pattern of
    ``AᵀA + A``) is computed once per set of fixed vertices, the blocks are cut out of K
    already in that order, and every iteration factors ``K_ff`` once with SuperLU
    (``scipy.sparse.linalg.splu``, symmetric mode, no pivoting, natural order) and solves
    the three right-hand sides with that one factorisation.

    Parameters
    ----------
    F : (m,3) array_like of int, triangles of the welded garment.
    n : int, number of vertices.
    pinned : (p,) array_like of int, optional, vertices kept at given positions.

    Examples
    --------
    Build once for a half cylinder (64 triangles) with vertex 0 pinned; a soup that is
    the mesh's own triangles shifted by 1 cm glues back onto the mesh (Eq. 3 is
    translation invariant and the pin holds the piece), the pin bit for bit.

    >>> import numpy as np
    >>> t, y = np.meshgrid(np.linspace(0, np.pi, 9), np.linspace(0, 8, 5), indexing="ij")
    >>> V = np.c_[5 * np.cos(t.ravel()), y.ravel(), 5 * np.sin(t.ravel())]
    >>> a = (np.arange(8)[:, None] * 5 + np.arange(4)).ravel()
    >>> F = np.r_[np.c_[a, a + 5, a + 6], np.c_[a, a + 6, a + 1]]
    >>> g = Glue(F, len(V), pinned=[0])
    >>> W = g.solve(V[F] + [1.0, 0.0, 0.0], V)
    >>> W.shape, bool(np.abs(W - V).max() < 1e-9), bool((W[0] == V[0]).all())
    ((45, 3), True, True)
    """

    def __init__(self, F: ArrayLike, n: int, pinned: ArrayLike | None = None) -> None:
        F = np.asarray(F, dtype=np.int64)
        if F.ndim != 2 or F.shape[1] != 3 or F.min() < 0 or F.max() >= n:
            raise ValueError(f"F must be an (m,3) array of indices in 0..{n - 1}")
        self.F = F
        self.n = n
        pin = np.zeros(n, bool)
        if pinned is not None and np.size(pinned):
            pidx = np.asarray(pinned)
            if not np.issubdtype(pidx.dtype, np.integer) or pidx.min() < 0 or pidx.max() >= n:
                raise ValueError(f"pinned must hold vertex indices in 0..{n - 1}")
            pin[pidx.ravel()] = True
        used = np.zeros(n, bool)
        used[F.ravel()] = True
        self.used = used
        # Scatter pattern of the 3x3 blocks into one CSR matrix.
        rows = np.repeat(F, 3, axis=1).ravel()
        cols = np.tile(F, (1, 3)).ravel()
        key = rows * n + cols
        uniq, self._inverse = np.unique(key, return_inverse=True)
        urow, ucol = uniq // n, uniq % n
        self._indptr = np.searchsorted(urow, np.arange(n + 1))
        self._indices = ucol
        # Connected pieces; a piece without a pinned vertex gets one held vertex.
        adj = sp.csr_matrix((np.ones(len(uniq)), (urow, ucol)), shape=(n, n))
        ncomp, label = sp.csgraph.connected_components(adj, directed=False)
        self._label = label
        has_pin = np.zeros(ncomp, bool)
        has_pin[label[pin & used]] = True
        first = np.full(ncomp, n)
        np.minimum.at(first, label[used], np.flatnonzero(used))
        free_comp = np.flatnonzero(~has_pin & (first < n))
        self._anchor = first[free_comp]
        self._anchor_comp = free_comp
        self.pinned = pin & used
        fixed = self.pinned.copy()
        fixed[self._anchor] = True
        fixed |= ~used
        self._fixed = fixed
        self._free = np.flatnonzero(~fixed)
        self._fixed_idx = np.flatnonzero(fixed)
        # Where each nonzero of K sits, to cut K_ff and K_fp out of K's data directly.
        self._rows = np.repeat(np.arange(n), np.diff(self._indptr))
        self._diag = np.flatnonzero(self._rows == self._indices)
        # The blocks and order of the usual fixed set (pins and anchors), part of the
        # precompute; another set (a soft term holding a piece) is cut when first met.
        self._blocks_of: dict[bytes, tuple] = {}
        if len(self._free):
            self._blocks_of[self._fixed_idx.tobytes()] = self._cut_blocks(
                self._free, self._fixed_idx
            )

    def matrix(self, P: NDArray[np.float64]) -> tuple[sp.csr_matrix, NDArray[np.float64]]:
        """Normal equations ``(K, b)`` of Eq. 3 for the moved triangles P (m,3,3), cm.

        K is (n,n), b is (n,3) (one column per coordinate); the minimiser solves K x = b.
        """
        v1, v2, v3 = P[:, 0], P[:, 1], P[:, 2]
        c = np.cross(v2 - v1, v3 - v1)
        v4 = v1 + c / np.sqrt(np.linalg.norm(c, axis=1))[:, None]
        f0, f1, f2 = v4 - v1, v4 - v2, v4 - v3  # the columns of the frame V_j
        # Its inverse transposed, A (m,3,3), from the cofactors; the residuals of the
        # glued frame are G x - e_r with G = A D = [-A | A 1] on the unknowns (v1..v4).
        c0, c1, c2 = np.cross(f1, f2), np.cross(f2, f0), np.cross(f0, f1)
        det = np.einsum("ij,ij->i", f0, c0)
        A = np.stack([c0, c1, c2], axis=2) / det[:, None, None]
        a = (c0 + c1 + c2) / det[:, None]
        # GᵀG = [[AᵀA, h4], [h4ᵀ, h44]]; eliminate ṽ4 (the Schur complement).
        h4 = -np.einsum("mki,mk->mi", A, a)
        h44 = np.einsum("ij,ij->i", a, a)
        Hs = np.einsum("mki,mkj->mij", A, A) - h4[:, :, None] * h4[:, None, :] / h44[:, None, None]
        gs = -A.transpose(0, 2, 1) - h4[:, :, None] * a[:, None, :] / h44[:, None, None]
        data = np.bincount(self._inverse, weights=Hs.ravel(), minlength=len(self._indices))
        K = sp.csr_matrix((data, self._indices, self._indptr), shape=(self.n, self.n))
        idx = self.F.ravel()
        b = np.stack(
            [np.bincount(idx, weights=gs[:, :, r].ravel(), minlength=self.n) for r in range(3)],
            axis=1,
        )
        return K, b

    def solve(
        self,
        P: ArrayLike,
        fixed_positions: ArrayLike,
        *,
        soft_weight: ArrayLike | None = None,
        soft_target: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """Glued vertex positions (n,3) in cm for the moved triangles P (m,3,3).

        ``fixed_positions`` (n,3): pinned and unused vertices are copied from it bit for
        bit; the rest of it is ignored.

        ``soft_weight`` (n,) >= 0 and ``soft_target`` (n,3), optional: adds
        ``Σ_i w_i ‖ṽ_i − t_i‖²`` to Eq. 3 (a deviation from the paper, used by
        ``approximate(body=...)`` to keep vertices out of the body). A connected piece
        with a positive weight is held by it and gets no anchor.
        """
        P = np.asarray(P, dtype=np.float64)
        X0 = np.asarray(fixed_positions, dtype=np.float64)
        if P.shape != (len(self.F), 3, 3):
            raise ValueError(f"P must have shape ({len(self.F)},3,3), got {P.shape}")
        if X0.shape != (self.n, 3):
            raise ValueError(f"fixed_positions must have shape ({self.n},3)")
        w = T = None
        if soft_weight is not None:
            w = np.asarray(soft_weight, dtype=np.float64)
            T = np.asarray(soft_target, dtype=np.float64) if soft_target is not None else None
            if w.shape != (self.n,) or not np.all(np.isfinite(w)) or np.any(w < 0):
                raise ValueError(f"soft_weight must be a finite ({self.n},) array >= 0")
            if T is None or T.shape != (self.n, 3) or not np.all(np.isfinite(T)):
                raise ValueError(f"soft_target must be a finite ({self.n},3) array")
        K, b = self.matrix(P)
        return self.solve_normal_equations(K, b, self.corner_mean(P), X0, w, T)

    def corner_mean(self, P: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n,3) mean of the moved triangles' corners at each vertex (cm)."""
        idx = self.F.ravel()
        count = np.bincount(idx, minlength=self.n).astype(np.float64)
        return (
            np.stack(
                [np.bincount(idx, weights=P[:, :, r].ravel(), minlength=self.n) for r in range(3)],
                axis=1,
            )
            / np.maximum(count, 1.0)[:, None]
        )

    def _blocks(self, free, fix, data):
        """``K_ff`` (CSC) and ``K_fp`` (CSR) with K's nonzero values ``data``, and the free
        vertices in the order of their unknowns. The structure of the cut and a fill-reducing
        order of the free unknowns (minimum degree on K_ff's pattern, which does not change
        between iterations) are computed once per set of fixed vertices."""
        key = fix.tobytes()
        if key not in self._blocks_of:
            # keep the usual set's entry and the latest other one
            usual = self._fixed_idx.tobytes()
            self._blocks_of = {k: v for k, v in self._blocks_of.items() if k == usual}
            self._blocks_of[key] = self._cut_blocks(free, fix)
        order, ff, (pf, jf), fp, (pp, jp) = self._blocks_of[key]
        nf = len(free)
        # K is symmetric: the CSR rows of K_ff are its CSC columns
        Kff = sp.csc_matrix((data[ff], jf, pf), shape=(nf, nf))
        Kfp = sp.csr_matrix((data[fp], jp, pp), shape=(nf, len(fix)))
        return Kff, Kfp, order

    def _cut_blocks(self, free, fix):
        n = self.n
        r, c = self._rows, self._indices
        is_free = np.zeros(n, bool)
        is_free[free] = True
        ff = np.flatnonzero(is_free[r] & is_free[c])
        fp = np.flatnonzero(is_free[r] & ~is_free[c])
        new = np.full(n, -1, np.int64)
        new[free] = np.arange(len(free))
        # The ordering from the pattern alone (an M-matrix with it), so that it, and the
        # numbers of every solve, depend on the mesh and the fixed set only.
        rows, cols = new[r[ff]], new[c[ff]]
        pattern = sp.csc_matrix(
            (
                np.where(rows == cols, np.bincount(rows, minlength=len(free))[rows], -1.0),
                (rows, cols),
            ),
            shape=(len(free), len(free)),
        )
        perm_c = spla.splu(
            pattern,
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        ).perm_c
        order = free[np.argsort(perm_c)]
        new[order] = np.arange(len(free))
        new[fix] = np.arange(len(fix))
        ff = ff[np.lexsort((new[c[ff]], new[r[ff]]))]
        fp = fp[np.lexsort((new[c[fp]], new[r[fp]]))]
        return (
            order,
            ff,
            _cut(ff, r, c, new, new, (len(free), len(free))),
            fp,
            _cut(fp, r, c, new, new, (len(free), len(fix))),
        )

    def solve_normal_equations(
        self,
        K: sp.csr_matrix,
        b: NDArray[np.float64],
        corner_mean: NDArray[np.float64],
        X0: NDArray[np.float64],
        w: NDArray[np.float64] | None = None,
        T: NDArray[np.float64] | None = None,
    ) -> NDArray[np.float64]:
        """:meth:`solve` from the parts it computes: ``(K, b)`` of :meth:`matrix` and
        :meth:`corner_mean` of the same moved triangles, ``X0`` the fixed positions (n,3),
        ``w`` (n,) and ``T`` (n,3) the optional soft term (unchecked). For callers that
        solve one matrix several times with different soft terms (``approximate(body=...)``).
        """
        anchor, anchor_comp = self._anchor, self._anchor_comp
        free, fix = self._free, self._fixed_idx
        if K.nnz != len(self._indices):
            raise ValueError("K must be the matrix of this Glue (Glue.matrix)")
        data = K.data
        if w is not None and np.any(w > 0):
            data = data.copy()
            data[self._diag] += w[self._rows[self._diag]]
            b = b + w[:, None] * T
            held = np.zeros(self._label.max() + 1, bool)
            held[self._label[(w > 0) & self.used]] = True
            keep = ~held[anchor_comp]
            anchor, anchor_comp = anchor[keep], anchor_comp[keep]
            fixed = self.pinned | ~self.used
            fixed[anchor] = True
            free, fix = np.flatnonzero(~fixed), np.flatnonzero(fixed)
        X = X0.copy()
        X[anchor] = corner_mean[anchor]
        if len(free):
            Kff, Kfp, order = self._blocks(free, fix, data)
            rhs = b[order] - Kfp @ X[fix]
            lu = spla.splu(
                Kff,
                permc_spec="NATURAL",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
            X[order] = lu.solve(rhs)
        if len(anchor):
            sel = self.used & np.isin(self._label, anchor_comp)
            shift = np.zeros((self._label.max() + 1, 3))
            num = np.bincount(self._label[sel], minlength=len(shift)).astype(np.float64)
            for r in range(3):
                shift[:, r] = np.bincount(
                    self._label[sel],
                    weights=(corner_mean[sel, r] - X[sel, r]),
                    minlength=len(shift),
                )
            shift /= np.maximum(num, 1.0)[:, None]
            X[sel] += shift[self._label[sel]]
        X[self.pinned] = X0[self.pinned]
        X[~self.used] = X0[~self.used]
        return X


def _cut(sel, rows, cols, new_row, new_col, shape):
    """CSR structure (indptr, indices) of the nonzeros ``sel`` renumbered into ``shape``."""
    counts = np.bincount(new_row[rows[sel]], minlength=shape[0])
    return np.concatenate([[0], np.cumsum(counts)]), new_col[cols[sel]]


def glue(
    F: ArrayLike,
    P: ArrayLike,
    V: ArrayLike,
    *,
    pinned: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Glue the triangle soup P (m,3,3) of the mesh ``(V, F)``: Eq. 3 in one solve.

    One-shot form of :class:`Glue` (see there for the method). ``V`` (n,3) in cm gives
    the positions of the pinned vertices, which are kept bit for bit.

    Parameters
    ----------
    F : (m,3) array_like of int, triangles.
    P : (m,3,3) array_like of float, the moved triangles (Sec. 4.2), cm.
    V : (n,3) array_like of float, vertex positions in cm (only the pinned ones used).
    pinned : (p,) array_like of int, optional, vertices that keep their place.

    Returns
    -------
    (n,3) float64 glued vertex positions in cm.

    Examples
    --------
    The unmoved soup of a half cylinder glues back to the mesh: with no pin the piece is
    placed at zero mean offset from the soup's corners.

    >>> import numpy as np
    >>> t, y = np.meshgrid(np.linspace(0, np.pi, 9), np.linspace(0, 8, 5), indexing="ij")
    >>> V = np.c_[5 * np.cos(t.ravel()), y.ravel(), 5 * np.sin(t.ravel())]
    >>> a = (np.arange(8)[:, None] * 5 + np.arange(4)).ravel()
    >>> F = np.r_[np.c_[a, a + 5, a + 6], np.c_[a, a + 6, a + 1]]
    >>> G = glue(F, V[F], V)
    >>> G.shape, bool(np.allclose(G, V))
    ((45, 3), True)
    """
    V, F = check_mesh(V, F)
    return Glue(F, len(V), pinned).solve(P, V)
