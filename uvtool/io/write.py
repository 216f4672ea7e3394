"""Writing meshes, reports and other files atomically (temporary file, then rename)."""

import contextlib
import json
import os
import tempfile

import numpy as np

from ..errors import InputError


def check_output_path(path):
    """Raise InputError unless `path` can be written: its folder exists and it is not a folder."""
    path = os.fspath(path)
    if os.path.isdir(path):
        raise InputError("output path is a directory", path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InputError("output folder does not exist", path)


@contextlib.contextmanager
def atomic_path(path, suffix=".tmp"):
    """A temporary path beside `path`, renamed over `path` when the block succeeds.

    The block writes the file at the yielded path (by any means: a library that wants a
    file name, say); on any failure the temporary file is removed and `path` is untouched.
    `suffix` ends the temporary name (some writers choose the format by it).
    """
    path = os.fspath(path)
    check_output_path(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=suffix, dir=folder)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_write(path, mode="w"):
    """Open a temporary file beside `path`; rename it over `path` only on success.

    A failure inside the block removes the temporary file, so no partial output
    is ever left at `path`.
    """
    with atomic_path(path) as tmp:
        with open(tmp, mode) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())


def _rows(A):
    """Text rows of a float array, shortest round-trip representation of each value."""
    return map(" ".join, np.asarray(A, dtype=np.float64).astype(str).tolist())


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
        fh.writelines(f"v {r}\n" for r in _rows(V))
        if UV is not None:
            fh.writelines(f"vt {r}\n" for r in _rows(UV))
            T = F if FUV is None else np.asarray(FUV, dtype=np.int64)
            C = np.stack([F + 1, T + 1], axis=2).reshape(len(F), 6).tolist()
            fh.writelines("f %d/%d %d/%d %d/%d\n" % tuple(c) for c in C)
        else:
            fh.writelines("f %d %d %d\n" % tuple(f) for f in (F + 1).tolist())


def write_ply(path, V, F, UV=None, FUV=None):
    """Write a binary little-endian PLY with texture coordinates.

    Without seams (``FUV`` is None or equal to F) the UVs are vertex properties
    ``s, t``; with seams each face carries a ``texcoord`` list of six floats (the
    per-corner convention MeshLab reads).
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    per_vertex = UV is not None and (FUV is None or np.array_equal(FUV, F))
    per_corner = UV is not None and not per_vertex
    vdt = [("x", "<f8"), ("y", "<f8"), ("z", "<f8")] + ([("s", "<f8"), ("t", "<f8")] if per_vertex else [])
    varr = np.zeros(len(V), dtype=vdt)
    varr["x"], varr["y"], varr["z"] = V[:, 0], V[:, 1], V[:, 2]
    if per_vertex:
        varr["s"], varr["t"] = UV[:, 0], UV[:, 1]
    fdt = [("n", "u1"), ("v", "<i4", 3)] + ([("m", "u1"), ("tc", "<f4", 6)] if per_corner else [])
    farr = np.zeros(len(F), dtype=fdt)
    farr["n"] = 3
    farr["v"] = F
    if per_corner:
        farr["m"] = 6
        farr["tc"] = np.asarray(UV)[np.asarray(FUV)].reshape(len(F), 6)
    head = ["ply", "format binary_little_endian 1.0", "comment written by uvtool",
            f"element vertex {len(V)}", "property double x", "property double y", "property double z"]
    if per_vertex:
        head += ["property double s", "property double t"]
    head += [f"element face {len(F)}", "property list uchar int vertex_indices"]
    if per_corner:
        head += ["property list uchar float texcoord"]
    head += ["end_header"]
    with atomic_write(path, "wb") as fh:
        fh.write(("\n".join(head) + "\n").encode("ascii"))
        fh.write(varr.tobytes())
        fh.write(farr.tobytes())


def write_mesh(path, V, F, UV=None, FUV=None, header=None):
    """Write OBJ, PLY or GLB (with a checker texture), chosen by the extension of `path`."""
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext == ".obj":
        return write_obj(path, V, F, UV, FUV, header=header)
    if ext == ".ply":
        return write_ply(path, V, F, UV, FUV)
    if ext == ".glb":
        from .glb import write_glb

        return write_glb(path, V, F, UV, FUV)
    raise InputError(f"unsupported output format {ext or '(no extension)'!r}; use .obj, .ply or .glb", path)


def write_lines(path, values):
    """Write one value per line, atomically (e.g. a chart id per face)."""
    with atomic_write(path) as fh:
        fh.writelines(f"{v}\n" for v in values)


def write_json(path, obj):
    """Write JSON atomically (sorted keys, so that reruns give identical bytes)."""
    with atomic_write(path) as fh:
        json.dump(obj, fh, indent=2, sort_keys=True, allow_nan=False)
        fh.write("\n")
