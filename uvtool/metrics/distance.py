"""Distances between two surfaces: exact point-to-triangle distances, Hausdorff and RMS.

Points sampled on one surface (area-uniform, fixed seed) and its vertices are measured to the
other surface exactly: candidates from a k-d tree over the other's triangle centroids, with a
bound that proves no other triangle is closer (a triangle of centroid c and radius r, the
largest centroid-to-corner distance, is at least ``|q - c| - r`` from q).
"""

import numpy as np

from ..geometry.measures import doublearea


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _segment_d2(P, A, B):
    AB = B - A
    t = np.clip(_dot(P - A, AB) / np.maximum(_dot(AB, AB), 1e-300), 0, 1)
    D = P - A - t * AB
    return _dot(D, D)


def point_triangle_d2(P, A, B, C):
    """Squared distances from points to triangles, row by row, exactly (up to rounding).

    Parameters
    ----------
    P, A, B, C : (k, 3) float64
        Points and triangle corners.

    Returns
    -------
    (k,) float64
        The projection onto the plane when it falls inside the triangle, else the nearest of
        the three edges (degenerate triangles: the edges only).
    """
    P, A, B, C = (np.ascontiguousarray(np.asarray(X, dtype=np.float64).T) for X in (P, A, B, C))
    AB, AC, AP = B - A, C - A, P - A
    n = np.cross(AB, AC, axis=0)
    nn = _dot(n, n)
    ok = nn > 1e-300
    nn_s = np.where(ok, nn, 1.0)
    # barycentric coordinates of the projection
    v = _dot(np.cross(AP, AC, axis=0), n) / nn_s
    w = _dot(np.cross(AB, AP, axis=0), n) / nn_s
    inside = ok & (v >= 0) & (w >= 0) & (v + w <= 1)
    out = _dot(AP, n) ** 2 / nn_s
    o = np.flatnonzero(~inside)
    if len(o):
        Po, Ao, Bo, Co = P[:, o], A[:, o], B[:, o], C[:, o]
        out[o] = np.minimum(np.minimum(_segment_d2(Po, Ao, Bo), _segment_d2(Po, Bo, Co)), _segment_d2(Po, Co, Ao))
    return out


class ClosestDistance:
    """Exact distances from points to a triangle mesh (centroid k-d trees, proved candidates).

    Triangles are grouped by radius (factors of 2); in each group a triangle left out of the k
    nearest centroids is at least ``d_k - R`` from the point (``d_k`` the k-th centroid
    distance, R the group's largest radius): k grows for the points where that bound does not
    exceed the best distance found in all groups.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    """

    def __init__(self, V, F):
        from scipy.spatial import cKDTree

        self.V, self.F = np.asarray(V, dtype=np.float64), np.asarray(F, dtype=np.int64)
        T = self.V[self.F]
        C = T.mean(axis=1)
        r = np.sqrt(((T - C[:, None]) ** 2).sum(axis=2)).max(axis=1)
        level = np.floor(np.log2(np.maximum(r, 1e-300) / max(float(r.max()), 1e-300))).astype(np.int64)
        level = np.maximum(level, -30)
        self.r, self.C = r, C
        self.groups = []
        for lv in np.unique(level):
            faces = np.flatnonzero(level == lv)
            self.groups.append((faces, cKDTree(C[faces]), float(r[faces].max())))

    def _exact(self, P, faces):
        T = self.V[self.F[faces]]
        return point_triangle_d2(P, T[:, 0], T[:, 1], T[:, 2])

    def __call__(self, P, chunk=1 << 14):
        """Distances (q,) from points P (q, 3)."""
        P = np.asarray(P, dtype=np.float64)
        out = np.empty(len(P))
        for s in range(0, len(P), chunk):
            Q = P[s:s + chunk]
            # an upper bound: the exact distance to the triangle of the nearest centroid, per group
            ub = np.full(len(Q), np.inf)
            for faces, tree, _ in self.groups:
                _, i = tree.query(Q, k=1)
                ub = np.minimum(ub, np.sqrt(self._exact(Q, faces[i])))
            best = ub.copy()
            for faces, tree, R in self.groups:
                cand = tree.query_ball_point(Q, ub + R * (1 + 1e-12), return_sorted=False)
                cnt = np.fromiter((len(c) for c in cand), dtype=np.int64, count=len(Q))
                if not cnt.sum():
                    continue
                rows = np.repeat(np.arange(len(Q)), cnt)
                f = faces[np.concatenate([np.asarray(c, dtype=np.int64) for c in cand if len(c)])]
                near = np.linalg.norm(Q[rows] - self.C[f], axis=1) - self.r[f] <= ub[rows]
                rows, f = rows[near], f[near]
                d = np.sqrt(self._exact(Q[rows], f))
                np.minimum.at(best, rows, d)
            out[s:s + chunk] = best
        return out


def sample_surface(V, F, count, seed=0):
    """`count` points uniformly distributed by area on a triangle mesh, (count, 3) float64."""
    rng = np.random.default_rng(seed)
    a = doublearea(V, F)
    f = rng.choice(len(F), size=count, p=a / a.sum())
    r1, r2 = rng.random(count), rng.random(count)
    s = np.sqrt(r1)
    w = np.stack([1 - s, s * (1 - r2), s * r2], axis=1)
    return np.einsum("pk,pkd->pd", w, V[F[f]])


def surface_distance(VA, FA, VB, FB, samples=100_000, seed=0):
    """Symmetric Hausdorff and RMS distances between two triangle meshes.

    Parameters
    ----------
    VA, FA, VB, FB : arrays
        The two meshes ((n, 3) float64, (m, 3) int64).
    samples : int
        Area-uniform points on each surface for the RMS; the maxima also take every vertex.

    Returns
    -------
    dict
        ``rms`` (root mean square over the samples of both directions), ``hausdorff`` (largest
        distance either way), ``a_to_b`` and ``b_to_a`` (each ``rms``, ``max``), ``diagonal``
        (of A's bounding box) and ``rms_relative``, ``hausdorff_relative`` (divided by it).
    """
    out = {}
    sq, mx = [], []
    for name, (V1, F1), (V2, F2) in (("a_to_b", (VA, FA), (VB, FB)), ("b_to_a", (VB, FB), (VA, FA))):
        dist = ClosestDistance(V2, F2)
        d = dist(sample_surface(V1, F1, samples, seed))
        dv = dist(np.asarray(V1, dtype=np.float64)[np.unique(F1)])
        out[name] = {"rms": float(np.sqrt(np.mean(d ** 2))), "max": float(max(d.max(), dv.max()))}
        sq.append(np.mean(d ** 2))
        mx.append(out[name]["max"])
    diag = float(np.linalg.norm(np.ptp(np.asarray(VA)[np.unique(FA)], axis=0)))
    out.update(rms=float(np.sqrt(np.mean(sq))), hausdorff=float(max(mx)), diagonal=diag)
    out.update(rms_relative=out["rms"] / diag, hausdorff_relative=out["hausdorff"] / diag)
    return out
