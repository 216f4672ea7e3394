"""Reading meshes, keeping vertex order and count as in the file (PLY through trimesh)."""

import os
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .formats import MESH_READERS, extension
from .gltf import read_gltf_asset
from .obj import read_obj, read_obj_asset
from .off import read_off
from .stl import read_stl


@dataclass
class MeshData:
    """A mesh as read from a file.

    Attributes
    ----------
    V : (n, 3) float64
        Vertex positions, in file order (for STL, three per facet as stored).
    F : (m, 3) int64
        Triangles (polygons fan-triangulated by trimesh).
    UV : (k, 2) float64 or None
        Texture coordinates, if the file has them.
    FUV : (m, 3) int64 or None
        Per-corner indices into UV.
    path : str
    notes : list of dict
        What reading changed, e.g. welded STL vertices.
    asset : uvtool.io.obj_asset.ObjAsset or None
        With ``read_mesh(..., asset=True)`` of an OBJ: the rest of the file (statements,
        polygons, normals), for `uvtool.io.obj_asset.write_obj_asset`.
    """

    V: np.ndarray
    F: np.ndarray
    UV: np.ndarray = None
    FUV: np.ndarray = None
    path: str = ""
    notes: list = field(default_factory=list)
    asset: object = None


def _check_file(path):
    if not os.path.exists(path):
        raise InputError("file not found", path)
    if os.path.isdir(path):
        raise InputError("is a directory, not a mesh file", path)
    if not os.access(path, os.R_OK):
        raise InputError("file is not readable (permission denied)", path)
    ext = extension(path)
    if ext not in MESH_READERS:
        known = ", ".join(sorted(MESH_READERS))
        raise InputError(f"unknown mesh format {ext or '(no extension)'!r}; expected one of {known}", path)
    if os.path.getsize(path) == 0:
        raise InputError("file is empty", path)
    file_type = MESH_READERS[ext]
    if file_type in ("obj", "off"):
        with open(path, "rb") as fh:
            if b"\x00" in fh.read(1 << 16):
                raise InputError(f"not a text {file_type.upper()} file (it holds binary data)", path)
    return file_type


def _load(path, file_type, **kwargs):
    import trimesh

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loaded = trimesh.load(path, file_type=file_type, force="mesh", process=False, **kwargs)
    except InputError:
        raise
    except Exception as exc:  # trimesh raises many kinds on malformed input
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"cannot read {file_type.upper()} file: {text[:200]}", path) from None
    if not hasattr(loaded, "faces") or loaded.faces is None or len(loaded.faces) == 0:
        raise InputError("no faces in file", path)
    return loaded


def read_mesh(path, with_uv=False, asset=False):
    """Read a triangle mesh, keeping its vertex order and count as in the file.

    OBJ is parsed by `uvtool.io.obj` (trimesh splits OBJs per material, which
    reorders and duplicates vertices), OFF by `uvtool.io.off` (which holds the body to
    the header's counts), STL by `uvtool.io.stl`, glTF by `uvtool.io.gltf` (every mesh
    once, in world coordinates, vertex data block after block as stored); PLY goes through
    trimesh with ``process=False``.

    Parameters
    ----------
    path : str or path-like
        OBJ, PLY, OFF, STL, GLB or glTF file.
    with_uv : bool
        Also read texture coordinates (per corner, so seams are kept).
    asset : bool
        For an OBJ or glTF, also keep the rest of the file in ``MeshData.asset``
        (`uvtool.io.obj_asset.ObjAsset`, `uvtool.io.gltf.GltfAsset`; V, F, UV and FUV are
        the same either way). Other formats ignore it.

    Returns
    -------
    MeshData

    Raises
    ------
    InputError
        Missing, unreadable, empty or malformed file; unknown format; no faces;
        non-finite coordinates (or, with `with_uv`, texture coordinates); face indices
        out of range.
    """
    path = os.fspath(path)
    file_type = _check_file(path)
    kept = None
    if file_type == "obj":
        V, F, UV, FUV, *kept = read_obj_asset(path) if asset else read_obj(path)
        mesh = None
    elif file_type == "off":
        V, F = read_off(path)
        mesh = None
    elif file_type == "stl":
        V, F = read_stl(path)
        mesh = None
    elif file_type in ("glb", "gltf"):
        V, F, gltf_uv, scene = read_gltf_asset(path)
        kept = [scene] if asset else None
        mesh = None
    else:
        # fix_texture=False: trimesh's PLY reader would otherwise drop unreferenced
        # vertices and split vertices by UV
        mesh = _load(path, file_type, **({"fix_texture": False} if file_type == "ply" else {}))
        V = np.asarray(mesh.vertices, dtype=np.float64)
        F = np.asarray(mesh.faces)
    if F.ndim != 2 or F.shape[1] != 3:
        raise InputError("faces are not triangles", path)
    F = F.astype(np.int64)
    if len(V) == 0:
        raise InputError("no vertices in file", path)
    if F.min() < 0 or F.max() >= len(V):
        raise InputError(f"face indices out of range (vertices: {len(V)}, max index: {int(F.max())})", path)
    bad = ~np.isfinite(V).all(axis=1)
    if bad.any():
        raise InputError(f"{int(bad.sum())} vertices have non-finite coordinates (first: {int(np.argmax(bad))})", path)
    data = MeshData(V=V, F=F, path=path, asset=kept[0] if kept else None)
    if file_type == "stl":
        _weld_stl(data)
    if with_uv:
        if file_type == "obj":
            data.UV, data.FUV = UV, FUV
        elif file_type in ("glb", "gltf"):
            if gltf_uv is not None:
                data.UV, data.FUV = gltf_uv, data.F.copy()
        else:
            corner = _ply_corner_uvs(mesh, len(F)) if file_type == "ply" else None
            uv = getattr(mesh.visual, "uv", None)
            if corner is not None:
                data.UV, data.FUV = _shared_corner_uvs(data.F, corner)
            elif uv is not None and len(uv) == len(V):
                data.UV, data.FUV = np.asarray(uv, dtype=np.float64), data.F.copy()
        if data.UV is not None:
            used = np.unique(data.FUV)
            bad = ~np.isfinite(data.UV[used]).all(axis=1)
            if bad.any():
                raise InputError(f"{int(bad.sum())} texture coordinates used by faces are not finite "
                                 f"(first: vt {int(used[np.argmax(bad)]) + 1})", path)
    return data


def _ply_corner_uvs(mesh, m):
    """Per-corner texture coordinates of a PLY face ``texcoord`` list (6 floats a face), or None."""
    raw = (getattr(mesh, "metadata", None) or {}).get("_ply_raw") or {}
    face = raw.get("face", {}).get("data")
    if face is None or face.dtype.names is None or "texcoord" not in face.dtype.names:
        return None
    tc = face["texcoord"]
    tc = tc["f1"] if tc.dtype.names else tc
    tc = np.asarray(tc, dtype=np.float64)
    if tc.ndim != 2 or tc.shape != (m, 6) or not np.isfinite(tc).all():
        return None
    return tc.reshape(m, 3, 2)


def _shared_corner_uvs(F, corner):
    """UV list and indices from per-corner UVs: corners of one vertex with the same UV share an
    index (so charts stay connected where the file's seams do not cut them), first use first."""
    m = len(F)
    key = np.concatenate([F.reshape(-1, 1).astype(np.float64), corner.reshape(-1, 2)], axis=1)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    order = np.argsort(first, kind="stable")
    rank[order] = np.arange(len(first))
    UV = corner.reshape(-1, 2)[np.sort(first)]
    return UV, rank[inv.ravel()].reshape(m, 3)


def _weld_stl(data):
    """STL stores three vertices per facet; weld exact duplicates, first occurrence first."""
    V, F = data.V, data.F
    uniq, first, inv = np.unique(V, axis=0, return_index=True, return_inverse=True)
    inv = inv.ravel()
    if len(uniq) == len(V):
        return
    order = np.argsort(first)  # keep the order of first appearance
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    data.V = uniq[order]
    data.F = rank[inv][F]
    data.notes.append({"repair": "welded_stl_vertices", "count": int(len(V) - len(uniq)),
                       "detail": f"STL facets share no vertices; {len(V)} corners welded to {len(uniq)} "
                                 "positions (exact duplicates, first-occurrence order)"})
