"""3x3 rotations, vectorized: polar decomposition, rotation vectors (log/exp), consistent branches.

A rotation vector ``w = theta a`` (unit axis ``a``, angle ``theta``) stands for the rotation
by ``theta`` about ``a``; ``w + 2 pi k a`` stands for the same rotation for every integer k,
which is what lets an interpolation turn by more than 180 degrees.
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components


def polar(H):
    """Polar decomposition ``H = R S`` of 3x3 matrices, R a rotation, S symmetric.

    From the SVD ``H = U D V^T``: ``R = U V^T``, ``S = V D V^T``; where ``det H < 0`` the
    smallest singular direction is negated, so R is always a proper rotation (then S has
    one negative eigenvalue).

    Parameters
    ----------
    H : (m, 3, 3) float64

    Returns
    -------
    R, S : (m, 3, 3) float64
    """
    U, D, Vt = np.linalg.svd(H)
    neg = np.linalg.det(U @ Vt) < 0
    U[neg, :, 2] *= -1
    D[neg, 2] *= -1
    R = U @ Vt
    S = np.einsum("mji,mj,mjk->mik", Vt, D, Vt)
    return R, S


def rotation_log(R):
    """Principal rotation vectors of rotations R (m, 3, 3): angles in [0, pi].

    Through unit quaternions (Shepperd's method, stable at every angle, including pi).

    Returns
    -------
    (m, 3) float64
    """
    R = np.asarray(R, dtype=np.float64)
    m = len(R)
    tr = np.trace(R, axis1=1, axis2=2)
    d = np.stack([R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]], axis=1)
    q = np.empty((m, 4))
    # choose the largest of 4 w^2, 4 x^2, 4 y^2, 4 z^2 as the pivot
    piv = np.argmax(np.c_[tr, d], axis=1)
    k = piv == 0
    s = np.sqrt(np.maximum(1.0 + tr[k], 1e-300)) * 2
    q[k] = np.stack([s / 4, (R[k, 2, 1] - R[k, 1, 2]) / s, (R[k, 0, 2] - R[k, 2, 0]) / s,
                     (R[k, 1, 0] - R[k, 0, 1]) / s], axis=1)
    for i in range(3):
        k = piv == i + 1
        j, l = (i + 1) % 3, (i + 2) % 3
        s = np.sqrt(np.maximum(1.0 + 2 * R[k, i, i] - tr[k], 1e-300)) * 2
        qi = np.empty((int(k.sum()), 4))
        qi[:, 0] = (R[k, l, j] - R[k, j, l]) / s
        qi[:, 1 + i] = s / 4
        qi[:, 1 + j] = (R[k, j, i] + R[k, i, j]) / s
        qi[:, 1 + l] = (R[k, l, i] + R[k, i, l]) / s
        q[k] = qi
    q[q[:, 0] < 0] *= -1
    v = q[:, 1:]
    nv = np.linalg.norm(v, axis=1)
    theta = 2 * np.arctan2(nv, q[:, 0])
    axis = np.divide(v, nv[:, None], out=np.zeros_like(v), where=nv[:, None] > 0)
    return axis * theta[:, None]


def rotation_exp(W):
    """Rotations (m, 3, 3) of rotation vectors W (m, 3) (Rodrigues' formula)."""
    W = np.asarray(W, dtype=np.float64)
    theta = np.linalg.norm(W, axis=1)
    a = np.divide(W, theta[:, None], out=np.zeros_like(W), where=theta[:, None] > 0)
    K = np.zeros((len(W), 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -a[:, 2], a[:, 1], -a[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = a[:, 2], -a[:, 1], a[:, 0]
    s, c = np.sin(theta)[:, None, None], np.cos(theta)[:, None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def nearest_branch(W, ref):
    """The branch ``w + 2 pi k a`` of each rotation vector closest to a reference vector.

    Parameters
    ----------
    W : (m, 3) float64
        Rotation vectors (any branch).
    ref : (m, 3) float64

    Returns
    -------
    (m, 3) float64
        Same rotations; ``theta + 2 pi k`` along the same axis with k the integer nearest
        to ``(a . ref - theta) / (2 pi)`` (this minimizes the distance to `ref`).
    """
    theta = np.linalg.norm(W, axis=1)
    a = np.divide(W, theta[:, None], out=np.zeros_like(W), where=theta[:, None] > 0)
    # a zero rotation has no axis: take the reference's, so that 2 pi turns still propagate
    nr = np.linalg.norm(ref, axis=1)
    none = theta == 0
    a[none] = np.divide(ref[none], nr[none, None], out=np.zeros_like(ref[none]), where=nr[none, None] > 0)
    k = np.rint((np.einsum("md,md->m", a, ref) - theta) / (2 * np.pi))
    return a * (theta + 2 * np.pi * k)[:, None]


def consistent_branches(W, adjacency, prior=None):
    """Choose the 2 pi k branch of every face's rotation so that neighbours agree.

    The faces are fixed one at a time in the order of Prim's algorithm on the face graph,
    from one seed per connected component (the face turned least, or with `prior` the one
    closest to its prior): the next face is always the unfixed neighbour of a fixed face
    whose best branch is closest to that face's vector, and it takes that branch. Smooth
    regions are resolved first, so where branches must disagree (a rotation field that
    cannot be lifted continuously around some loop) the seam falls where the rotation
    changes fastest. A part that turned by more than 180 degrees gets angles beyond pi, as
    it actually moved, instead of the short way round triangle by triangle.

    Parameters
    ----------
    W : (m, 3) float64
        Principal rotation vectors (`rotation_log`).
    adjacency : (m, m) scipy.sparse matrix
        Face graph (faces sharing an edge).
    prior : (m, 3) float64, optional
        Vectors the seeds' branches should be closest to (the previous key's choice).

    Returns
    -------
    (m, 3) float64
    """
    import heapq
    import math

    W = np.asarray(W, dtype=np.float64)
    m = len(W)
    ncomp, labels = connected_components(adjacency, directed=False)
    theta = np.linalg.norm(W, axis=1) if prior is None else np.linalg.norm(W - prior, axis=1)
    order = np.lexsort((theta, labels))
    first = np.r_[True, labels[order][1:] != labels[order][:-1]]
    seeds = order[first]
    A = sp.csr_matrix(adjacency)
    indptr, indices = A.indptr, A.indices
    # plain Python floats: per-face work on 3-vectors is far cheaper than numpy calls
    w = W.tolist()
    th = np.linalg.norm(W, axis=1).tolist()
    out = [None] * m
    twopi = 2 * math.pi

    def branch(f, ref):
        t = th[f]
        if t > 0:
            a = [c / t for c in w[f]]
        else:
            nr = math.sqrt(ref[0] ** 2 + ref[1] ** 2 + ref[2] ** 2)
            if nr == 0:
                return [0.0, 0.0, 0.0]
            a = [c / nr for c in ref]
        k = round((a[0] * ref[0] + a[1] * ref[1] + a[2] * ref[2] - t) / twopi)
        s = t + twopi * k
        return [a[0] * s, a[1] * s, a[2] * s]

    def push(heap, f):
        of = out[f]
        for g in indices[indptr[f]:indptr[f + 1]].tolist():
            if out[g] is None:
                b = branch(g, of)
                d = (b[0] - of[0]) ** 2 + (b[1] - of[1]) ** 2 + (b[2] - of[2]) ** 2
                heapq.heappush(heap, (d, g, f))

    for s0 in seeds.tolist():
        out[s0] = branch(s0, prior[s0].tolist()) if prior is not None else list(w[s0])
        heap = []
        push(heap, s0)
        while heap:
            _, g, f = heapq.heappop(heap)
            if out[g] is not None:
                continue
            out[g] = branch(g, out[f])
            push(heap, g)
    return np.array(out, dtype=np.float64).reshape(m, 3)
