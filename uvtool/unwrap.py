"""The `unwrap` job: read, repair, check, flatten, fit, measure, write, report.

Owns the orchestration the CLI calls; no maths here (that is in `param`,
`metrics`), and no file access outside `io`.
"""

import time

import numpy as np

from . import __version__
from .errors import InputError, ProcessingError
from .io import check_output_path, clean_mesh, normalize_positions, read_mesh, write_json, write_mesh
from .metrics import distortion_metrics
from .param import get_method
from .param.fit import fit_unit_square, orient_positive
from .topology import check_disk


class _Clock:
    def __init__(self):
        self.t = time.perf_counter()
        self.stages = {}

    def lap(self, name):
        now = time.perf_counter()
        self.stages[name] = round(now - self.t, 6)
        self.t = now


def unwrap_arrays(V, F, method="slim", boundary="circle", iterations=None, path=None):
    """Flatten a single-disk mesh with a registered method.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        A clean mesh (no unreferenced vertices, no degenerate faces).
    method : str
        Name in `uvtool.param.METHODS`.
    boundary : {"circle", "square"}
        For fixed-boundary methods.
    iterations : int, optional
        For iterative methods.

    Returns
    -------
    UV : (n, 2) float64
        In [0, 1]^2.
    info : dict
        ``F`` (consistently oriented faces), ``topology``, ``scale``, ``offset``,
        ``mirrored``, ``method_info``.
    """
    m = get_method(method)
    F2, topo = check_disk(F, path)
    opts = {}
    if "boundary" in m.options:
        opts["boundary"] = boundary
    if "iterations" in m.options and iterations is not None:
        opts["iterations"] = int(iterations)
    method_info = {}
    if "info" in m.options:
        opts["info"] = method_info
    try:
        UV = m.func(V, F2, **opts)
    except ProcessingError as exc:
        exc.path = exc.path or (None if path is None else str(path))
        raise
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise ProcessingError(f"{method} failed: {exc}", path) from None
    if not np.all(np.isfinite(UV)):
        raise ProcessingError(f"{method} produced non-finite coordinates (degenerate mesh?)", path)
    UV, mirrored = orient_positive(UV, F2)
    UV, scale, offset = fit_unit_square(UV)
    return UV, {"F": F2, "topology": topo, "scale": scale, "offset": offset,
                "mirrored": mirrored, "method_info": method_info}


def _output_uvs(n_file, F_file, clean, UV):
    """One UV per vertex of the file's own vertex list, for the written faces.

    A vertex used only by faces set aside (degenerate) takes the UV of a corner of
    such a face that has one; one no written face uses gets (0, 0). So every
    written face has valid UVs, and with no seams the UV index of a corner is its
    vertex index (PLY can then store plain per-vertex s, t).
    """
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


def unwrap_file(inp, out, method="slim", boundary="circle", iterations=None, report=None):
    """Run the whole unwrap job on files; returns the report dict.

    The output mesh keeps the input's vertex list exactly (order, count, values);
    UVs go to ``vt`` and ``f v/vt``. Nothing is written unless everything
    succeeded; each file is written atomically.
    """
    for target in (out, report):
        if target is not None:
            check_output_path(target)
    clock = _Clock()
    mesh = read_mesh(inp)
    clock.lap("read")
    # compute on a centred, unit-size copy: robust for any coordinate range
    Vn, _, extent = normalize_positions(mesh.V, inp)
    clean = clean_mesh(Vn, mesh.F)
    if len(clean.F) == 0:
        raise InputError("no usable faces (all are degenerate or duplicates)", inp)
    clock.lap("repair")
    UV, info = unwrap_arrays(clean.V, clean.F, method, boundary, iterations, path=inp)
    clock.lap("parameterize")
    # measured against the file's own coordinates (raw symmetric Dirichlet is scale-dependent)
    metrics = distortion_metrics(mesh.V[clean.vertex_ids], info["F"], UV)
    clock.lap("metrics")
    F_out = mesh.F.copy()
    F_out[clean.face_ids] = clean.vertex_ids[info["F"]]  # consistent orientation
    F_out = np.delete(F_out, clean.duplicate_face_ids, axis=0)
    UV_out = _output_uvs(len(mesh.V), F_out, clean, UV)
    repairs = list(mesh.notes) + list(clean.repairs)
    flipped = info["topology"].pop("reoriented_faces")
    if len(flipped):
        ids = clean.face_ids[flipped]
        repairs.append({"repair": "reoriented_faces", "count": int(len(ids)), "first_ids": ids[:10].tolist(),
                        "detail": "faces whose winding disagreed with their neighbours"})
    header = f"uvtool {__version__} unwrap --method {method}\nsource: {inp}"
    write_mesh(out, mesh.V, F_out, UV_out, header=header)
    clock.lap("write")
    rep = {
        "uvtool_version": __version__,
        "command": "unwrap",
        "input": str(inp),
        "output": str(out),
        "method": method,
        "options": {"boundary": boundary, "iterations": iterations},
        "mesh": {"vertices": int(len(mesh.V)), "faces": int(len(mesh.F)),
                 "used_vertices": int(len(clean.V)), "used_faces": int(len(clean.F))},
        "repairs": repairs,
        "topology": info["topology"],
        "uv": {"scale": float(info["scale"]) / extent, "offset": [float(x) for x in info["offset"]],
               "mirrored": bool(info["mirrored"])},
        "metrics": metrics,
        "method_info": _jsonable(info["method_info"]),
        "timings": dict(clock.stages, total=round(sum(clock.stages.values()), 6)),
    }
    if report:
        write_json(report, rep)
    return rep


def stats_file(path):
    """Distortion metrics of the UVs stored in a mesh file, as a dict."""
    mesh = read_mesh(path, with_uv=True)
    if mesh.UV is None:
        raise InputError("no texture coordinates (vt) in file", path)
    return {"uvtool_version": __version__, "input": str(path), "faces": int(len(mesh.F)),
            "uv_vertices": int(len(mesh.UV)), "metrics": distortion_metrics(mesh.V, mesh.F, mesh.UV, mesh.FUV)}


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj
