"""Validation and repairs that never reorder the vertices that remain."""

from dataclasses import dataclass, field

import numpy as np

from ..operators.geometry import doublearea


@dataclass
class CleanMesh:
    """A mesh with unusable faces set aside and unreferenced vertices compacted.

    Attributes
    ----------
    V : (n', 3) float64
        Referenced vertices, in their original relative order.
    F : (m', 3) int64
        Kept faces, indexing `V`.
    vertex_ids : (n',) int64
        Original index of each vertex of `V`.
    face_ids : (m',) int64
        Original index of each kept face.
    duplicate_face_ids : (d,) int64
        Original index of each face that repeats an earlier face (to leave out of
        the output, unlike degenerate faces, which keep valid UVs there).
    repairs : list of dict
        One entry per kind of repair, with a count and the first affected ids.
    """

    V: np.ndarray
    F: np.ndarray
    vertex_ids: np.ndarray
    face_ids: np.ndarray
    duplicate_face_ids: np.ndarray = None
    repairs: list = field(default_factory=list)


def normalize_positions(V, path=None):
    """Centre the mesh and scale it to unit bounding-box extent, for robust arithmetic.

    Areas and cotangents of meshes with coordinates near 1e+-100 overflow or
    underflow double precision; every result uvtool computes is invariant to this
    similarity (the output keeps the file's own coordinates).

    Returns
    -------
    Vn : (n, 3) float64
    center : (3,) float64
    extent : float
        Largest side of the bounding box; ``V = Vn * extent + center``.
    """
    from ..errors import InputError

    lo, hi = V.min(axis=0), V.max(axis=0)
    with np.errstate(over="ignore", invalid="ignore"):
        extent = float(np.max(hi - lo))
        center = 0.5 * lo + 0.5 * hi
    if not np.isfinite(extent):
        raise InputError("coordinate range overflows double precision", path)
    if extent <= 0:
        raise InputError("all vertices coincide", path)
    return (V - center) / extent, center, extent


def _entry(kind, ids, what):
    ids = np.asarray(ids)
    return {"repair": kind, "count": int(len(ids)), "first_ids": ids[:10].tolist(), "detail": what}


def clean_mesh(V, F, area_tol=1e-14):
    """Set aside degenerate and duplicate faces; drop unreferenced vertices.

    Faces are set aside (in this order) when they repeat a vertex index, when their
    area is below ``area_tol * diag^2`` (diag: bounding-box diagonal), or when they
    repeat an earlier face's vertex set. Vertices no kept face references are
    removed, the rest keep their order. Callers put degenerate faces back into
    outputs (with valid UVs) and leave duplicates out.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64

    Returns
    -------
    CleanMesh
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    repairs = []
    keep = np.ones(len(F), dtype=bool)

    repeated = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])
    if repeated.any():
        repairs.append(_entry("set_aside_faces_repeated_vertex", np.flatnonzero(repeated),
                              "faces that use one vertex twice (not flattened; kept in the output)"))
    keep &= ~repeated

    diag = float(np.linalg.norm(V.max(axis=0) - V.min(axis=0))) if len(V) else 0.0
    zero = keep & (doublearea(V, F) <= area_tol * max(diag, 1e-300) ** 2)
    if zero.any():
        repairs.append(_entry("set_aside_faces_zero_area", np.flatnonzero(zero),
                              "faces of (near) zero area (not flattened; kept in the output)"))
    keep &= ~zero

    idx = np.flatnonzero(keep)
    duplicates = np.zeros(0, dtype=np.int64)
    if len(idx):
        key = np.sort(F[idx], axis=1)
        _, first = np.unique(key, axis=0, return_index=True)
        dup = np.ones(len(idx), dtype=bool)
        dup[first] = False
        if dup.any():
            duplicates = idx[dup]
            repairs.append(_entry("dropped_faces_duplicate", duplicates,
                                  "faces repeating another face's vertices (left out of the output)"))
            keep[duplicates] = False

    face_ids = np.flatnonzero(keep)
    used = np.zeros(len(V), dtype=bool)
    used[F[face_ids].ravel()] = True
    vertex_ids = np.flatnonzero(used)
    unused = np.flatnonzero(~used)
    if len(unused):
        repairs.append(_entry("ignored_unreferenced_vertices", unused,
                              "vertices no face uses (kept in the output, UV (0, 0))"))
    remap = -np.ones(len(V), dtype=np.int64)
    remap[vertex_ids] = np.arange(len(vertex_ids))
    return CleanMesh(V=V[vertex_ids], F=remap[F[face_ids]], vertex_ids=vertex_ids,
                     face_ids=face_ids, duplicate_face_ids=duplicates, repairs=repairs)
