"""Mass matrices."""

import numpy as np
import scipy.sparse as sp

from ..geometry.measures import doublearea


def mass_matrix(V, F, kind="lumped", n=None):
    """Vertex mass matrix M (units of area), symmetric positive (semi-)definite.

    Parameters
    ----------
    V : (n, 2|3) float64
    F : (m, 3) int64
    kind : {"lumped", "full"}
        ``lumped``: diagonal, one third of the area of each incident face
        (barycentric lumping). ``full``: the linear finite element (Galerkin) mass
        matrix, ``A/6`` on the diagonal and ``A/12`` off it for each face.
    n : int, optional

    Returns
    -------
    M : (n, n) scipy.sparse.csr_matrix
    """
    n = len(V) if n is None else n
    A = 0.5 * doublearea(V, F)
    if kind == "lumped":
        d = np.bincount(F.ravel(), weights=np.repeat(A / 3.0, 3), minlength=n)
        return sp.diags(d).tocsr()
    if kind == "full":
        I = np.repeat(F, 3, axis=1).ravel()
        J = np.tile(F, (1, 3)).ravel()
        local = np.array([2.0, 1, 1, 1, 2, 1, 1, 1, 2]) / 12.0
        W = (A[:, None] * local[None, :]).ravel()
        return sp.coo_matrix((W, (I, J)), shape=(n, n)).tocsr()
    raise ValueError(f"unknown mass matrix kind {kind!r}")


def face_mass_matrix(V, F, dim=3):
    """Diagonal face-area matrix M_F of size (dim*m, dim*m), matching `gradient`'s row layout."""
    A = 0.5 * doublearea(V, F)
    return sp.diags(np.tile(A, dim)).tocsr()
