"""A numpy bounding volume hierarchy: first hits of many rays where Embree does not install.

The triangles are sorted along a Morton curve of their centroids and cut into leaves of
`LEAF` triangles; the leaves are the bottom row of a complete binary tree (heap order: node
``k`` has children ``2k`` and ``2k + 1``), each node's box the union of its children's. Rays
are traversed breadth first, all together: a list of (ray, node) pairs is tested against the
nodes' boxes and expanded one level at a time, so every step is a few array operations over
all pairs; at the leaves the pairs' triangles are intersected in float64 (Moller and Trumbore
1997). Rays are short in baking (a few percent of the model), so few boxes survive per level.
"""

import numpy as np

#: triangles per leaf
LEAF = 4
#: rays traversed together (bounds the pair lists' memory)
_RAYS = 1 << 15


def _morton(C):
    """30-bit Morton codes of points, quantized in their bounding box."""
    lo, hi = C.min(axis=0), C.max(axis=0)
    q = ((C - lo) / np.where(hi > lo, hi - lo, 1.0) * 1023).astype(np.uint64)
    code = np.zeros(len(C), dtype=np.uint64)
    for b in range(10):
        for a in range(3):
            code |= ((q[:, a] >> np.uint64(b)) & np.uint64(1)) << np.uint64(3 * b + a)
    return code


def ray_triangle(o, d, A, B, C, tmax):
    """Moller-Trumbore intersection of rays with one triangle each, in float64.

    Parameters
    ----------
    o, d : (k, 3) float64
        Ray origins and directions.
    A, B, C : (k, 3) float64
        The triangles' corners.
    tmax : (k,) float64

    Returns
    -------
    t : (k,) float64
        Ray parameter in ``[0, tmax]`` of the hit, inf where the ray misses (edges count as
        inside; a ray in the triangle's plane misses).
    b : (k, 3) float64
        Barycentric coordinates of the hit point.
    """
    e1, e2 = B - A, C - A
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = o - A
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = np.einsum("ij,ij->i", d, q) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        hit = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= tmax)
        return np.where(hit, t, np.inf), np.stack([1 - u - v, u, v], axis=1)


class NumpyBVH:
    """A BVH over one triangle mesh (see the module docstring).

    Parameters
    ----------
    V : (n, 3) float
    F : (m, 3) int
    """

    def __init__(self, V, F):
        V = np.asarray(V, dtype=np.float64)
        F = np.asarray(F, dtype=np.int64)
        self.V, self.F = V, F
        X = V[F]
        order = np.argsort(_morton(X.mean(axis=1)), kind="stable")
        n_leaves = max(1, -(-len(F) // LEAF))
        self.depth = int(np.ceil(np.log2(n_leaves))) if n_leaves > 1 else 0
        P = 1 << self.depth
        tris = np.full(P * LEAF, -1, dtype=np.int64)
        tris[:len(F)] = order
        self.leaf_tris = tris.reshape(P, LEAF)
        # empty leaves and subtrees have NaN boxes: the box test below is False on NaN
        lo = np.full((2 * P, 3), np.nan)
        hi = np.full((2 * P, 3), np.nan)
        real = self.leaf_tris >= 0
        Xl = X[np.maximum(self.leaf_tris, 0)].reshape(P, LEAF * 3, 3)
        big = np.repeat(real, 3, axis=1)[..., None]
        with np.errstate(invalid="ignore"):
            llo = np.where(big, Xl, np.inf).min(axis=1)
            lhi = np.where(big, Xl, -np.inf).max(axis=1)
        llo[~real[:, 0]], lhi[~real[:, 0]] = np.nan, np.nan
        # a little slack: boxes never miss a hit on their faces through rounding
        pad = 1e-9 * max(float(np.abs(V).max()) if len(V) else 1.0, 1.0)
        lo[P:], hi[P:] = llo - pad, lhi + pad
        level = P
        while level > 1:
            par = np.arange(level // 2, level)
            lo[par] = np.fmin(lo[2 * par], lo[2 * par + 1])
            hi[par] = np.fmax(hi[2 * par], hi[2 * par + 1])
            level //= 2
        self.lo, self.hi, self.P = lo, hi, P

    def _boxes(self, o, inv, tmax, node):
        """Whether each (ray, node) pair's ray meets the node's box within [0, tmax]."""
        with np.errstate(invalid="ignore"):
            t1 = (self.lo[node] - o) * inv
            t2 = (self.hi[node] - o) * inv
        near = np.fmax.reduce(np.fmin(t1, t2), axis=1)
        far = np.fmin.reduce(np.fmax(t1, t2), axis=1)
        return (near <= far) & (far >= 0) & (near <= tmax)

    def first_hits(self, origins, directions, tmax):
        """Nearest hit of each ray within ``tmax`` (as `uvtool.rays.embree.EmbreeBackend`)."""
        origins = np.asarray(origins, dtype=np.float64)
        directions = np.asarray(directions, dtype=np.float64)
        tmax = np.asarray(tmax, dtype=np.float64)
        k = len(origins)
        face = np.full(k, -1, dtype=np.int64)
        best = np.full(k, np.inf)
        for s in range(0, k, _RAYS):
            face[s:s + _RAYS], best[s:s + _RAYS] = self._block(origins[s:s + _RAYS], directions[s:s + _RAYS],
                                                               tmax[s:s + _RAYS])
        return face, best

    def _block(self, o, d, tmax):
        with np.errstate(divide="ignore"):
            inv = 1.0 / d
        ray = np.arange(len(o))
        node = np.ones(len(o), dtype=np.int64)
        for _ in range(self.depth + 1):
            keep = self._boxes(o[ray], inv[ray], tmax[ray], node)
            ray, node = ray[keep], node[keep]
            if node.size == 0 or node[0] >= self.P:
                break
            ray = np.repeat(ray, 2)
            node = (2 * node[:, None] + np.array([0, 1])).ravel()
        face = np.full(len(o), -1, dtype=np.int64)
        best = np.full(len(o), np.inf)
        if node.size == 0:
            return face, best
        tri = self.leaf_tris[node - self.P].ravel()
        ray = np.repeat(ray, LEAF)
        ok = tri >= 0
        tri, ray = tri[ok], ray[ok]
        F = self.F[tri]
        t, _ = ray_triangle(o[ray], d[ray], self.V[F[:, 0]], self.V[F[:, 1]], self.V[F[:, 2]], tmax[ray])
        hit = np.isfinite(t)
        ray, tri, t = ray[hit], tri[hit], t[hit]
        # nearest per ray, the lowest face id on a tie (deterministic)
        order = np.lexsort((tri, t, ray))
        ray, tri, t = ray[order], tri[order], t[order]
        if ray.size == 0:
            return face, best
        first = np.r_[True, ray[1:] != ray[:-1]]
        face[ray[first]] = tri[first]
        best[ray[first]] = t[first]
        return face, best
