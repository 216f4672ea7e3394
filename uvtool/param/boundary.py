"""Placing a boundary loop on a convex curve by chord length."""

import numpy as np

from ..topology import boundary_loops


def _chord_parameter(V, loop):
    """Cumulative chord length at each loop vertex, normalized to [0, 1)."""
    P = V[loop]
    seg = np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1)
    total = seg.sum()
    if not total > 0:
        return np.arange(len(loop)) / len(loop)
    return np.concatenate([[0.0], np.cumsum(seg)[:-1]]) / total


def boundary_to_circle(V, loop):
    """Unit-circle positions of a boundary loop by chord length, counter-clockwise, (k, 2)."""
    t = 2 * np.pi * _chord_parameter(V, loop)
    return np.stack([np.cos(t), np.sin(t)], axis=1)


#: outward bow of each side of the "square" boundary, as a fraction of the side length
SQUARE_BOW = 0.01


def boundary_to_square(V, loop, bow=SQUARE_BOW):
    """Positions on a unit square's perimeter by chord length, counter-clockwise, (k, 2).

    The loop's start goes to corner (0, 0); corners sit at quarter lengths. Each
    side is bowed outward by `bow` (a parabola of that height at its middle) so
    the boundary polygon is *strictly* convex: on a straight side, an interior
    edge joining two vertices of the same side would collapse the faces it cuts
    off, and Tutte's theorem (bijectivity) needs strict convexity there.
    """
    s = 4 * _chord_parameter(V, loop)
    side = np.minimum(np.floor(s).astype(int), 3)
    f = s - side
    corners = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1], [0, 0]])
    outward = np.array([[0.0, -1], [1, 0], [0, 1], [-1, 0]])
    P = corners[side] + f[:, None] * (corners[side + 1] - corners[side])
    return P + (bow * 4 * f * (1 - f))[:, None] * outward[side]


SHAPES = {"circle": boundary_to_circle, "square": boundary_to_square}


def map_boundary(V, F, shape="circle"):
    """The longest boundary loop and its positions on a convex `shape`.

    Returns
    -------
    loop : (k,) int64
    positions : (k, 2) float64
    """
    loops = boundary_loops(F)
    if not loops:
        raise ValueError("mesh has no boundary")
    loop = loops[0]
    return loop, SHAPES[shape](V, loop)
