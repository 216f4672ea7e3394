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


def boundary_to_square(V, loop):
    """Positions on the unit square's perimeter by chord length, counter-clockwise, (k, 2).

    The loop's start goes to corner (0, 0); corners sit at quarter lengths, so a
    vertex lands on each corner only if one happens to be there (the boundary
    polygon then cuts the corner with a chord, still convex).
    """
    s = 4 * _chord_parameter(V, loop)
    side = np.minimum(np.floor(s).astype(int), 3)
    f = s - side
    corners = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1], [0, 0]])
    return corners[side] + f[:, None] * (corners[side + 1] - corners[side])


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
