"""A minimal OBJ reader that keeps the file's vertex list exactly.

trimesh splits an OBJ into one mesh per material (``usemtl``) and duplicates the
shared vertices when it joins them again, and with textures it re-packs the UVs
of several materials into one atlas. Both break the vertex-order contract and the
UVs `stats` must measure, so OBJ geometry is read here: ``v`` in file order,
``vt`` as written, and ``f`` with ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn`` corners,
1-based or negative indices, polygons fan-triangulated.
"""

import numpy as np

from ..errors import InputError


def _floats(rows, width, what, path):
    try:
        A = np.array([r.split()[1:width + 1] for r in rows], dtype=np.float64)
    except ValueError:
        raise InputError(f"malformed {what} line (expected {width} numbers)", path) from None
    if A.ndim != 2 or A.shape[1] != width:
        raise InputError(f"malformed {what} line (expected {width} numbers)", path)
    return A


def _short(i):
    text = str(i)
    return text if len(text) <= 24 else text[:10] + "..." + f" ({len(text)} digits)"


def read_obj(path):
    """Parse an OBJ file.

    Returns
    -------
    V : (n, 3) float64
    F : (m, 3) int64
    UV : (k, 2) float64 or None
    FUV : (m, 3) int64 or None
        Per-corner vt indices, when every face corner has one.
    """
    with open(path, "rb") as fh:
        text = fh.read().decode("utf-8", errors="replace")
    # a trailing backslash continues a statement on the next line
    text = text.replace("\\\r\n", " ").replace("\\\n", " ")
    v_rows, vt_rows, faces = [], [], []
    for lineno, line in enumerate(text.splitlines(), 1):
        if line.startswith("v "):
            v_rows.append(line)
        elif line.startswith("vt "):
            vt_rows.append(line)
        elif line.startswith("f "):
            faces.append((lineno, line.split()[1:]))
    if not faces:
        raise InputError("no faces in file", path)
    V = _floats(v_rows, 3, "v", path) if v_rows else np.zeros((0, 3))
    UV = _floats(vt_rows, 2, "vt", path) if vt_rows else None
    n, k = len(V), 0 if UV is None else len(UV)
    tris, tuv = [], []
    has_uv = UV is not None
    for lineno, corners in faces:
        if len(corners) < 3:
            raise InputError(f"face with fewer than 3 corners on line {lineno}", path)
        vi, ti = [], []
        for c in corners:
            parts = c.split("/")
            try:
                a = int(parts[0])
                t = int(parts[1]) if len(parts) > 1 and parts[1] else None
            except ValueError:
                raise InputError(f"malformed face corner {c!r} on line {lineno}", path) from None
            if a == 0 or t == 0:
                raise InputError(f"face index 0 on line {lineno} (OBJ indices start at 1)", path)
            # checked here, as Python ints: an index of 10**30 must not reach numpy
            if not -n <= a <= n:
                raise InputError(f"face index {_short(a)} out of range on line {lineno} (vertices: {n})", path)
            if t is not None and not -k <= t <= k:
                raise InputError(f"texture coordinate index {_short(t)} out of range on line {lineno} (vt: {k})",
                                 path)
            vi.append(a - 1 if a > 0 else n + a)
            if t is None:
                has_uv = False
            else:
                ti.append(t - 1 if t > 0 else k + t)
        for j in range(1, len(vi) - 1):  # fan triangulation
            tris.append((vi[0], vi[j], vi[j + 1]))
            if has_uv:
                tuv.append((ti[0], ti[j], ti[j + 1]))
    F = np.array(tris, dtype=np.int64)
    if F.min() < 0 or F.max() >= n:
        raise InputError(f"face indices out of range (vertices: {n})", path)
    FUV = None
    if has_uv and len(tuv) == len(F):
        FUV = np.array(tuv, dtype=np.int64)
        if FUV.min() < 0 or FUV.max() >= k:
            raise InputError(f"texture coordinate indices out of range (vt: {k})", path)
    return V, F, (UV if FUV is not None else None), FUV
