"""Writers of meshes (OBJ, PLY), reports and text files, each written atomically."""

import json

import numpy as np

from ..errors import InputError
from .atomic import atomic_write
from .seams import split_at_seams


#: lines formatted per `%` operation: one format string over a block of rows is about twice as
#: fast as one per row (docs/benchmarks.md, Scaling, session 8)
_BLOCK = 1000


def _lines(line, values, per_line):
    """Text of `line` (a `%` format of `per_line` fields, ending in a newline) over each row.

    Parameters
    ----------
    line : str
        ``%r`` fields give the shortest round-trip representation of a float (the same text
        as numpy's ``astype(str)``); ``%d`` integers.
    values : list
        The rows' fields, flattened (a plain list: ``ndarray.ravel().tolist()``).
    per_line : int

    Yields
    ------
    str
        Blocks of up to `_BLOCK` lines.
    """
    step = _BLOCK * per_line
    block = line * _BLOCK
    for i in range(0, len(values), step):
        chunk = values[i:i + step]
        yield (block if len(chunk) == step else line * (len(chunk) // per_line)) % tuple(chunk)


def _float_lines(prefix, A):
    A = np.asarray(A, dtype=np.float64)
    k = A.shape[1]
    return _lines(prefix + " %r" * k + "\n", A.ravel().tolist(), k)


def write_obj(path, V, F, UV=None, FUV=None, header=None):
    """Write an OBJ: every ``v`` as given (shortest exact repr), ``vt``, and ``f v/vt``.

    Parameters
    ----------
    V : (n, 3) float64
        Written in order; values round-trip exactly.
    F : (m, 3) int64
    UV : (k, 2) float64, optional
    FUV : (m, 3) int64, optional
        Per-corner indices into UV; defaults to F (one UV per vertex). Seams live
        only here.
    """
    F = np.asarray(F, dtype=np.int64)
    with atomic_write(path) as fh:
        if header:
            fh.write("".join(f"# {line}\n" for line in header.splitlines()))
        fh.writelines(_float_lines("v", V))
        if UV is not None:
            fh.writelines(_float_lines("vt", UV))
            T = F if FUV is None else np.asarray(FUV, dtype=np.int64)
            fh.writelines(_lines("f %d/%d %d/%d %d/%d\n", np.stack([F + 1, T + 1], axis=2).ravel().tolist(), 6))
        else:
            fh.writelines(_lines("f %d %d %d\n", (F + 1).ravel().tolist(), 3))


def write_ply(path, V, F, UV=None, FUV=None):
    """Write a binary little-endian PLY with texture coordinates as vertex properties ``s, t``.

    With seams (``FUV`` not equal to F) the vertices are split where their corners' UVs differ
    (`uvtool.io.seams.split_at_seams`): the file's vertices first, in order, then the copies, so
    that Blender, MeshLab and trimesh, which read per-vertex ``s, t``, all see the atlas.

    Returns
    -------
    notes : list of str
        The vertices added, if any.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    notes = []
    if UV is not None:
        UV = np.asarray(UV, dtype=np.float64)
        if FUV is not None and not np.array_equal(FUV, F):
            src, uv, F = split_at_seams(F, FUV, len(V))
            UV = np.where((uv >= 0)[:, None], UV[np.maximum(uv, 0)], 0.0)
            if len(src) > len(V):
                notes.append(f"PLY: {len(src) - len(V)} vertices added at UV seams (after the file's "
                             f"{len(V)}, whose order is kept)")
            V = V[src]
    vdt = [("x", "<f8"), ("y", "<f8"), ("z", "<f8")] + ([("s", "<f8"), ("t", "<f8")] if UV is not None else [])
    varr = np.zeros(len(V), dtype=vdt)
    varr["x"], varr["y"], varr["z"] = V[:, 0], V[:, 1], V[:, 2]
    if UV is not None:
        varr["s"], varr["t"] = UV[:, 0], UV[:, 1]
    farr = np.zeros(len(F), dtype=[("n", "u1"), ("v", "<i4", 3)])
    farr["n"] = 3
    farr["v"] = F
    head = ["ply", "format binary_little_endian 1.0", "comment written by uvtool",
            f"element vertex {len(V)}", "property double x", "property double y", "property double z"]
    if UV is not None:
        head += ["property double s", "property double t"]
    head += [f"element face {len(F)}", "property list uchar int vertex_indices", "end_header"]
    with atomic_write(path, "wb") as fh:
        fh.write(("\n".join(head) + "\n").encode("ascii"))
        fh.write(varr.tobytes())
        fh.write(farr.tobytes())
    return notes


def write_mesh(path, V, F, UV=None, FUV=None, header=None, texture=None):
    """Write a mesh in the format of `path`'s extension (`uvtool.io.formats.MESH_WRITERS`).

    `header` (text) goes where the format has comments (OBJ); `texture` (a uint8 image) is
    embedded where the format holds one (GLB, where it is required). Formats ignore what they
    cannot hold. Returns the writer's notes (list of str: e.g. vertices added at seams).
    """
    from .formats import MESH_WRITERS, extension

    ext = extension(path)
    if ext not in MESH_WRITERS:
        raise InputError(f"unsupported output format {ext or '(no extension)'!r}; use {', '.join(MESH_WRITERS)}",
                         path)
    entry = MESH_WRITERS[ext]
    given = {"header": header, "texture": texture}
    return entry(path, V, F, UV, FUV, **{k: v for k, v in given.items() if k in entry.options}) or []


def write_text(path, text):
    """Write a text file atomically."""
    with atomic_write(path) as fh:
        fh.write(text)


def write_lines(path, values):
    """Write one value per line, atomically (e.g. a chart id per face)."""
    with atomic_write(path) as fh:
        fh.writelines(f"{v}\n" for v in values)


def write_json(path, obj):
    """Write JSON atomically (sorted keys, so that reruns give identical bytes)."""
    with atomic_write(path) as fh:
        json.dump(obj, fh, indent=2, sort_keys=True, allow_nan=False)
        fh.write("\n")
