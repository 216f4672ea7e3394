"""Orthogonal projection onto the best-fit plane: the exact map of a planar disk.

A planar or nearly planar chart (a CAD face, a floor, a gentle height field) needs no
linear solve: projecting it along its mean normal keeps it isometric up to the cosine of
each face's tilt. xatlas does the same for its planar charts. `uvtool.param.slim.start_map`
tries it first and keeps it only where SLIM would stop at once (its energy within SLIM's
tolerance of an isometry's).
"""

import numpy as np

#: faces tilted more than this from the mean normal (radians) rule the projection out at
#: once: the tilt costs a symmetric Dirichlet energy of about 4 (1 - cos t)^2 per face, far
#: above any tolerance a map is accepted at
MAX_TILT = 0.35


def mean_normal(V, F):
    """Area-weighted mean unit normal (3,) and each face's unit normal (m, 3); the mean is zero
    when the face normals cancel (a closed or folded surface)."""
    V = np.asarray(V, dtype=np.float64)
    N = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    total = N.sum(axis=0)
    norm = np.linalg.norm(total)
    length = np.linalg.norm(N, axis=1, keepdims=True)
    unit = np.divide(N, length, out=np.zeros_like(N), where=length > 0)
    return (total / norm if norm > 0 else np.zeros(3)), unit


def projection(V, F):
    """Orthogonal projection onto the plane through the centroid normal to the mean normal.

    The in-plane axes are the principal directions of the projected vertices (u the longer),
    signed so that faces wound counter-clockwise about the mean normal stay counter-clockwise.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64

    Returns
    -------
    UV : (n, 2) float64

    Raises
    ------
    ValueError
        If the face normals cancel (no mean normal: a closed or folded surface).
    """
    V = np.asarray(V, dtype=np.float64)
    n, _ = mean_normal(V, F)
    if not n.any():
        raise ValueError("projection: the face normals cancel (no plane to project on)")
    return _project(V, n)


def _project(V, n):
    # any orthonormal basis of the plane, then its principal axes (deterministic up to sign)
    a = np.eye(3)[int(np.argmin(np.abs(n)))]
    e1 = np.cross(n, a)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    X = V - V.mean(axis=0)
    P = np.stack([X @ e1, X @ e2], axis=1)
    w, R = np.linalg.eigh(P.T @ P)
    u = R[:, 1] if R[np.argmax(np.abs(R[:, 1])), 1] > 0 else -R[:, 1]  # the longer axis
    v = np.array([-u[1], u[0]])  # u turned by +90 degrees: the orientation of (e1, e2)
    return P @ np.stack([u, v], axis=1)


def nearly_planar(V, F, max_tilt=MAX_TILT):
    """The projection (n, 2) if every face is within `max_tilt` of the mean normal, else None."""
    V = np.asarray(V, dtype=np.float64)
    n, unit = mean_normal(V, F)
    if not n.any() or (unit @ n).min() < np.cos(max_tilt):
        return None
    return _project(V, n)
