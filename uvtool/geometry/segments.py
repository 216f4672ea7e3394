"""Segment intersection in the plane: the test behind every "does a UV boundary cross itself"."""

import numpy as np
from scipy.spatial import cKDTree


def segments_intersect(p1, p2, q1, q2):
    """Proper or touching intersection test of segment pairs, vectorized."""

    def orient(a, b, c):
        return np.sign((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))

    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)
    colinear = (d1 == 0) & (d2 == 0) & (d3 == 0) & (d4 == 0)
    if colinear.any():
        lo = np.minimum(p1, p2)
        hi = np.maximum(p1, p2)
        qlo = np.minimum(q1, q2)
        qhi = np.maximum(q1, q2)
        overlap = np.all((lo <= qhi) & (qlo <= hi), axis=1)
        proper |= colinear & overlap
    return proper


def edge_crossings(P, E):
    """Number of pairs of edges that cross or touch, edges sharing an endpoint excluded.

    Candidate pairs come from a k-d tree on edge midpoints: two segments that meet have
    midpoints no farther apart than the longest edge.

    Parameters
    ----------
    P : (k, 2) float64
        Points.
    E : (e, 2) int64
        Edges as pairs of point ids.

    Returns
    -------
    int
    """
    E = np.asarray(E, dtype=np.int64).reshape(-1, 2)
    if len(E) < 3:
        return 0
    A, B = P[E[:, 0]], P[E[:, 1]]
    mid = 0.5 * (A + B)
    r = float(np.max(np.linalg.norm(B - A, axis=1)))
    pairs = cKDTree(mid).query_pairs(r * (1 + 1e-9), output_type="ndarray")
    if len(pairs) == 0:
        return 0
    i, j = pairs[:, 0], pairs[:, 1]
    share = (E[i, 0] == E[j, 0]) | (E[i, 0] == E[j, 1]) | (E[i, 1] == E[j, 0]) | (E[i, 1] == E[j, 1])
    i, j = i[~share], j[~share]
    return int(np.sum(segments_intersect(A[i], B[i], A[j], B[j])))
