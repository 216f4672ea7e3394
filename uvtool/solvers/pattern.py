"""Sparse matrices assembled from COO triplets into a fixed pattern, for refactorizations."""

import numpy as np
import scipy.sparse as sp

from ..sorting import unique_inverse


class TripletPattern:
    """Sum COO triplets with a fixed pattern into CSC storage, fast and repeatably.

    Built once from the row and column indices; `csc` then turns a new value
    array into a matrix with exactly the same pattern (explicit zeros kept), as
    `SPDSolver.refactor` needs.
    """

    def __init__(self, rows, cols, n):
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        key = cols * n + rows  # column-major order is CSC order
        uniq, self._slot = unique_inverse(key)
        self.n = n
        self.indices = (uniq % n).astype(np.int32)
        c = uniq // n
        self.indptr = np.searchsorted(c, np.arange(n + 1)).astype(np.int32)

    def csc(self, vals):
        """The (n, n) csc matrix with these triplet values summed into the pattern."""
        return self.from_data(np.bincount(self._slot, weights=vals, minlength=len(self.indices)))

    def from_data(self, data):
        """The (n, n) csc matrix with `data` already in slot (CSC) order."""
        return sp.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))

    def gather_matrix(self, weights, groups, n_groups):
        """Sparse (slots, n_groups) matrix M with ``M @ p`` = the data of ``sum_g p_g * weights_g``.

        For triplets whose values are a per-group scalar times fixed weights
        (``vals = p[groups] * weights``), this turns re-assembly into one sparse
        matrix-vector product.
        """
        return sp.csr_matrix((weights, (self._slot, groups)), shape=(len(self.indices), n_groups))
