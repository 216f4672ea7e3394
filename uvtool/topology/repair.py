"""Validation and repairs that never reorder the vertices that remain."""

from dataclasses import dataclass, field

import numpy as np

from ..geometry.measures import doublearea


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


def restore_faces(n_file, F_file, clean, F, UV, FUV, per_vertex=False):
    """A layout of the cleaned mesh as a layout of the file's own faces and vertices.

    Flattened faces get their layout's corners; faces set aside by `clean_mesh` (degenerate)
    are put back on existing texture coordinates, so every written face has valid UVs;
    duplicate faces are left out.

    Parameters
    ----------
    n_file : int
        Number of vertices in the file.
    F_file : (m0, 3) int64
        The file's faces.
    clean : CleanMesh
        ``clean_mesh`` of the file's mesh.
    F : (m, 3) int64
        The clean faces as laid out (indices into ``clean.V``; some may have two corners
        swapped where their winding was repaired).
    UV : (k, 2) float64
    FUV : (m, 3) int64
        Texture-coordinate index of each corner of `F`.
    per_vertex : bool
        One UV per file vertex (a layout without seams, ``FUV == F``): the result's UV index of
        a corner is its vertex index (PLY can then store plain per-vertex s, t).

    Returns
    -------
    F_out : (m1, 3) int64
        The file's faces without duplicates, in file order, indexing the file's vertices.
    UV_out : (k1, 2) float64
    FUV_out : (m1, 3) int64
    """
    F_all = np.array(F_file, dtype=np.int64, copy=True)
    F_all[clean.face_ids] = clean.vertex_ids[F]
    FUV_all = np.zeros((len(F_file), 3), dtype=np.int64)
    FUV_all[clean.face_ids] = FUV
    placed = np.zeros(len(F_file), dtype=bool)
    placed[clean.face_ids] = True
    keep = np.ones(len(F_file), dtype=bool)
    if clean.duplicate_face_ids is not None:
        keep[clean.duplicate_face_ids] = False
    F_all, FUV_all, placed = F_all[keep], FUV_all[keep], placed[keep]
    if per_vertex:
        return F_all, _per_vertex_uvs(n_file, F_all, clean, UV), F_all.copy()
    FUV_all, UV = _setaside_uvs(F_all, FUV_all, placed, UV, n_file)
    return F_all, UV, FUV_all


def _per_vertex_uvs(n_file, F_file, clean, UV):
    """One UV per file vertex: a vertex used only by set-aside faces takes the UV of a corner of
    such a face that has one; one that no written face uses gets (0, 0)."""
    full = np.full((n_file, 2), np.nan)
    full[clean.vertex_ids] = UV
    for _ in range(3):  # propagate across set-aside faces
        corner = full[F_file]
        missing = np.isnan(corner[:, :, 0])
        if not missing.any():
            break
        have = ~missing
        src = np.where(have.any(axis=1), have.argmax(axis=1), -1)
        rows = np.nonzero(missing & (src[:, None] >= 0))
        full[F_file[rows]] = corner[rows[0], src[rows[0]]]
    full[np.isnan(full[:, 0])] = 0.0
    return full


def _setaside_uvs(F_out, FUV, placed, UV, n_file):
    """UV indices for set-aside faces: every corner on one existing texture coordinate.

    A set-aside face takes the texture coordinate of one of its vertices that a flattened
    face uses (so it sits on that chart, with zero area like its 3D image); a face with no
    such vertex gets a new one at the first chart's first coordinate (or (0, 0)).
    """
    if placed.all():
        return FUV, UV
    vt_of = np.full(n_file, -1, dtype=np.int64)
    vt_of[F_out[placed].ravel()[::-1]] = FUV[placed].ravel()[::-1]  # first use wins
    idx = np.flatnonzero(~placed)
    cand = vt_of[F_out[idx]]
    has = cand >= 0
    pick = np.where(has.any(axis=1), cand[np.arange(len(idx)), has.argmax(axis=1)], -1)
    if np.any(pick < 0):
        fallback = UV[:1] if len(UV) else np.zeros((1, 2))
        UV = np.vstack([UV, fallback])
        pick[pick < 0] = len(UV) - 1
    FUV = FUV.copy()
    FUV[idx] = pick[:, None]
    return FUV, UV
