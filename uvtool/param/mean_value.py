"""Floater's mean value coordinates with a fixed boundary."""

import numpy as np
import scipy.sparse as sp

from ..geometry.measures import edge_lengths
from .common import fixed_boundary_map


def mean_value_laplacian(V, F):
    """Non-symmetric Laplacian of Floater's mean value weights, (n, n) csr.

    ``w_ij = (tan(a/2) + tan(b/2)) / |x_j - x_i|`` with a, b the angles at x_i of
    the two triangles beside edge ij (Floater 2003). Rows sum to zero; all
    weights are positive, so with a convex boundary the map is bijective.
    """
    n = len(V)
    L = edge_lengths(V, F)  # L[:, k]: edge opposite corner k
    rows, cols, vals = [], [], []
    for k in range(3):
        i, j, l = F[:, k], F[:, (k + 1) % 3], F[:, (k + 2) % 3]
        lij, lil, opp = L[:, (k + 2) % 3], L[:, (k + 1) % 3], L[:, k]
        denom = 2 * lij * lil
        cos = np.divide(lij ** 2 + lil ** 2 - opp ** 2, denom, out=np.ones_like(denom), where=denom > 0)
        cos = np.clip(cos, -1.0, 1.0)
        tan_half = np.sqrt(np.maximum(1 - cos, 0) / np.maximum(1 + cos, 1e-300))
        for other, length in ((j, lij), (l, lil)):
            rows.append(i)
            cols.append(other)
            vals.append(np.divide(tan_half, length, out=np.zeros_like(length), where=length > 0))
    W = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
    d = np.asarray(W.sum(axis=1)).ravel()
    return (sp.diags(d) - W).tocsr()


def mean_value(V, F, boundary="circle", boundary_uv=None, loop=None):
    """Mean value parameterization (Floater 2003).

    Positive weights that reproduce planar meshes: with a convex boundary it is
    always bijective, and a planar mesh with its own boundary is reproduced.

    Returns
    -------
    UV : (n, 2) float64
    """
    return fixed_boundary_map(mean_value_laplacian(V, F), V, F, boundary, boundary_uv, loop, spd=False)
