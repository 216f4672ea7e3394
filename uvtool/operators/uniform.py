"""Graph (uniform-weight) Laplacian."""

import numpy as np
import scipy.sparse as sp


def uniform_laplacian(F, n):
    """Uniform graph Laplacian L = D - A, positive semi-definite, (n, n) csr.

    ``A_ij = 1`` for every mesh edge ij (counted once however many faces share it).
    """
    I = np.concatenate([F[:, 0], F[:, 1], F[:, 2]])
    J = np.concatenate([F[:, 1], F[:, 2], F[:, 0]])
    A = sp.coo_matrix((np.ones(len(I)), (I, J)), shape=(n, n)).tocsr()
    A = A + A.T
    A.data[:] = 1.0
    A.setdiag(0)
    A.eliminate_zeros()
    d = np.asarray(A.sum(axis=1)).ravel()
    return (sp.diags(d) - A).tocsr()
