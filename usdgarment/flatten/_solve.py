"""Private sparse solves of the flattening stage: symmetric positive definite systems
factored by SuperLU in a bandwidth-reducing order.

SuperLU's own column orderings (COLAMD, minimum degree) depend on the input labelling and
its partial pivoting can undo them: on a mesh whose vertices are shuffled they fill in
tens of times more than on the same mesh in scan order. Here the matrix is first put in
the reverse Cuthill-McKee order of its graph (George & Liu 1981; computed once per
sparsity pattern), then factored with minimum degree on A^T + A and no pivoting (the
matrices are SPD), which makes the cost independent of how the mesh was numbered.
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray
from scipy.sparse.csgraph import reverse_cuthill_mckee
from threadpoolctl import ThreadpoolController

_BLAS: ThreadpoolController | None = None


def one_blas_thread():
    """Context manager: BLAS on one thread while it lasts (process-wide), for SuperLU's
    small supernodes, on which threaded BLAS only adds overhead (docs/flatten/).

    Examples
    --------
    >>> from threadpoolctl import threadpool_info
    >>> with one_blas_thread():
    ...     all(p["num_threads"] == 1 for p in threadpool_info() if p["user_api"] == "blas")
    True
    """
    global _BLAS
    if _BLAS is None:
        _BLAS = ThreadpoolController()
    return _BLAS.limit(limits=1, user_api="blas")


def fill_order(M: sp.spmatrix) -> NDArray[np.int64]:
    """(n,) reverse Cuthill-McKee order of the symmetric sparse matrix ``M``'s graph."""
    return np.asarray(reverse_cuthill_mckee(sp.csr_matrix(M), symmetric_mode=True), np.int64)


class SPDSolver:
    """``solve(b)`` for the sparse symmetric positive definite (or Hermitian) ``M``.

    ``order``: a ``fill_order`` of a matrix with the same pattern, reused across calls
    (e.g. the Newton steps of ABF++, whose reduced system keeps its pattern).
    """

    def __init__(self, M: sp.spmatrix, order: NDArray[np.int64] | None = None):
        M = sp.csr_matrix(M)
        self.order = fill_order(M) if order is None else order
        Mp = M[self.order][:, self.order].tocsc()
        self._lu = spla.splu(
            Mp, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
        )

    def solve(self, b: NDArray) -> NDArray:
        x = self._lu.solve(np.ascontiguousarray(b[self.order]))
        out = np.empty_like(x)
        out[self.order] = x
        return out
