"""Segment intersection in the plane: the test behind every "does a UV boundary cross itself"."""

import numpy as np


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
