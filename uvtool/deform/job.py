"""`uvtool deform` on files: read the mesh and the handles, solve, write the frames and a report."""

import logging
import os
import time

import numpy as np

from .. import __version__
from ..errors import InputError, ProcessingError
from ..io import read_mesh, write_json, write_mesh
from ..metrics.deformation import deformation_metrics
from .handles import read_handles
from .registry import DEFAULT_METHOD, DEFORM_METHODS

log = logging.getLogger("uvtool")


def _frame_paths(out, steps):
    """One output path, or ``steps`` numbered paths ``stem_0001.ext`` ... beside `out`."""
    if steps == 1:
        return [out]
    stem, ext = os.path.splitext(out)
    return [f"{stem}_{k:04d}{ext}" for k in range(1, steps + 1)]


def deform_file(inp, out, handles, method=None, steps=1, weight=None, report=None, options=None):
    """Deform a mesh by handles and write the result(s); returns the report dict.

    Parameters
    ----------
    inp : path
        The rest mesh (its vertex order, faces and UVs are kept).
    out : path
        Output mesh (.obj, .ply, .glb). With ``steps > 1``: ``K`` frames from rest to the full
        transform, ``<stem>_0001<ext>`` ... ``<stem>_<K><ext>`` (the last is the full one).
    handles : path
        ``.sel``/``.def`` pair (survey format) or JSON/YAML handle file (`handles.read_handles`).
    method : str
        A key of `DEFORM_METHODS`.
    weight : float, optional
        Soft constraints with this weight (overrides the handle file's); default hard.

    Every frame is solved on its own at its fraction of the transforms (the nonlinear methods
    start from the gradient-editing solution of that fraction, see `methods.Arap`), so a
    frame does not depend on how many came before it.
    """
    t0 = time.perf_counter()
    method = method or DEFAULT_METHOD
    if method not in DEFORM_METHODS:
        raise InputError(f"unknown method {method!r} (use one of {', '.join(DEFORM_METHODS)})")
    steps = int(steps)
    if not 1 <= steps <= 10000:
        raise InputError("--steps must be within 1..10000")
    paths = _frame_paths(os.fspath(out), steps)
    from ..io import check_output_path

    for p in paths + ([report] if report else []):
        check_output_path(p)
    mesh = read_mesh(inp, with_uv=True)
    V, F = mesh.V, mesh.F
    h = read_handles(handles, V)
    if weight is not None:
        if not (np.isfinite(weight) and weight > 0):
            raise InputError("--weight must be positive")
        h.weight = float(weight)
    ids = h.constrained()
    notes = []
    if not len(h.fixed):
        notes.append("no vertex is fixed: only the handles pin the shape (a single rigid handle "
                     "moves the whole mesh with it)")
        log.warning("%s: %s", handles, notes[-1])
    t_read = time.perf_counter()
    model = DEFORM_METHODS[method](V, F, ids, weight=h.weight, handles=h, **(options or {}))
    t_setup = time.perf_counter()
    frames = []
    bb = float(np.linalg.norm(np.ptp(V, axis=0))) or 1.0
    for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
        T = h.targets(V, s)
        X, info = model.solve(T, fraction=s)
        if not np.isfinite(X).all():
            raise ProcessingError(f"the {method} solve gave non-finite positions at fraction {s:g}", inp)
        frames.append((X, float(s), info, float(np.abs(X[ids] - T).max() / bb)))
    t_solve = time.perf_counter()
    header = f"uvtool {__version__} deform --method {method}\nsource: {inp}\nhandles: {handles}"
    out_frames = []
    for p, (Xf, s, info, res) in zip(paths, frames):
        write_mesh(p, Xf, F, mesh.UV, mesh.FUV, header=header + f"\nfraction: {s:g}")
        out_frames.append({"file": p, "fraction": s, "handle_residual": res, **info,
                           "metrics": deformation_metrics(V, Xf, F)})
    rep = {
        "uvtool_version": __version__, "command": "deform", "input": str(inp), "handles": str(handles),
        "method": method, "output": [str(p) for p in paths], "steps": steps,
        "constraints": {"fixed": int(len(h.fixed)), "handle_groups": len(h.groups),
                        "handle_vertices": int(len(h.handle_ids)),
                        "kind": "hard" if h.weight is None else f"soft (weight {h.weight:g})"},
        "mesh": {"vertices": int(len(V)), "faces": int(len(F))},
        "notes": notes,
        # relative to the bounding-box diagonal
        "handle_residual": out_frames[-1]["handle_residual"],
        "metrics": out_frames[-1]["metrics"],
        "frames": out_frames,
        "timings": {"read": round(t_read - t0, 6), "setup": round(t_setup - t_read, 6),
                    "solve": round(t_solve - t_setup, 6), "write": round(time.perf_counter() - t_solve, 6),
                    "total": round(time.perf_counter() - t0, 6)},
    }
    if report:
        write_json(report, rep)
    return rep
