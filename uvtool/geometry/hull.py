"""Convex hulls of planar point sets (the packer turns each chart by its hull's edges)."""

import numpy as np


def convex_hull_2d(P):
    """Indices of the convex hull's vertices, counter-clockwise, collinear points left out.

    Andrew's monotone chain over the points that can be on the hull: those outside the
    polygon of the extreme points in eight directions (Akl and Toussaint 1978) are kept, the
    rest are inside it, so the chain's Python loop runs over about the boundary of a chart,
    not its interior (a 1M-vertex grid chart: a few thousand points). Written here rather
    than taken from ``scipy.spatial.ConvexHull``, whose import costs every process 0.2 s and
    16 MB for hulls of a few thousand points.

    Parameters
    ----------
    P : (k, 2) float64

    Returns
    -------
    (h,) int64
        Starting at the lowest-x (then lowest-y) point.

    Raises
    ------
    ValueError
        If the points span no area (fewer than 3, collinear or coincident).
    """
    P = np.asarray(P, dtype=np.float64)
    if len(P) < 3:
        raise ValueError("fewer than 3 points have no 2D hull")
    idx = _candidates(P)
    Q = P[idx]
    order = np.lexsort((Q[:, 1], Q[:, 0]))
    pts = Q[order].tolist()
    ids = idx[order].tolist()

    def chain(seq):
        out = []
        for k in seq:
            x, y = pts[k]
            while len(out) >= 2:
                (ax, ay), (bx, by) = pts[out[-2]], pts[out[-1]]
                if (bx - ax) * (y - ay) - (by - ay) * (x - ax) > 0:  # a left turn: keep b
                    break
                out.pop()
            out.append(k)
        return out

    lower = chain(range(len(pts)))
    upper = chain(range(len(pts) - 1, -1, -1))
    hull = lower[:-1] + upper[:-1]
    if len(hull) < 3:
        raise ValueError("the points are collinear or coincident")
    return np.array([ids[k] for k in hull], dtype=np.int64)


def _candidates(P):
    """Indices of the points not strictly inside the polygon of the 8-direction extremes."""
    if len(P) < 64:
        return np.arange(len(P))
    D = np.stack([P[:, 0], P[:, 0] + P[:, 1], P[:, 1], P[:, 1] - P[:, 0],
                  -P[:, 0], -P[:, 0] - P[:, 1], -P[:, 1], P[:, 0] - P[:, 1]], axis=1)
    E = P[np.argmax(D, axis=0)]  # counter-clockwise extremes: right, up-right, up, ...
    inside = np.ones(len(P), dtype=bool)
    for a, b in zip(E, np.roll(E, -1, axis=0)):
        if np.array_equal(a, b):
            continue
        # strictly left of every edge a -> b (a margin for rounding keeps near-edge points)
        cross = (b[0] - a[0]) * (P[:, 1] - a[1]) - (b[1] - a[1]) * (P[:, 0] - a[0])
        scale = abs(b[0] - a[0]) + abs(b[1] - a[1])
        inside &= cross > 1e-12 * scale * (np.abs(P).max() + 1.0)
    return np.flatnonzero(~inside)


def polygon_area(P):
    """Unsigned area of a simple polygon (shoelace), vertices (h, 2) in order."""
    x, y = P[:, 0], P[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
