"""`uvtool morph` on files: read the keys, make the frames, write them and a report."""

import os

import numpy as np

from ..errors import InputError, ProcessingError
from ..io import read_mesh
from ..geometry.measures import signed_volume, surface_area
from ..morph.common import check_keys, check_weights, frame_times, path_weights
from ..morph.registry import MORPH_METHODS
from .outputs import write_mesh_output
from .report import Clock, check_outputs, file_header, finish, header, transactional


def _frame_plan(K, frames, times, weights, path):
    """List of (t or None, weights (K,)) for the frames asked for."""
    given = sum(x is not None for x in (frames, times, weights))
    if given > 1:
        raise InputError("give only one of --frames, --t and --weights")
    if weights is not None:
        return [(None, check_weights(weights, K))]
    if times is None:
        times = frame_times(frames if frames is not None else 4 * (K - 1) + 1, K)  # quarter steps
    if len(times) == 0:
        raise InputError("no frames asked for")
    if len(times) > 100000:
        raise InputError(f"{len(times)} frames is too many (at most 100000)")
    return [(float(t), path_weights(t, K, path)) for t in times]


@transactional
def morph_files(inputs, outdir, frames=None, times=None, weights=None, method=None, path="linear",
                fmt="obj", prefix="frame", report=None, options=None, progress=None):
    """Interpolate between key meshes and write the frames; returns the report dict.

    Parameters
    ----------
    inputs : list of path
        The keys: poses of one mesh (same vertex count, same face list). The frames keep the
        first key's vertex order, faces and UVs.
    outdir : path
        Folder of the frames (created if its parent exists); frame i is
        ``<prefix>_<i:04d>.<fmt>``.
    frames : int, optional
        Number of frames evenly spaced from the first key to the last (default: quarter
        steps between consecutive keys, ``4 (K - 1) + 1``).
    times : list of float, optional
        Path parameters (key k at t = k; extrapolation up to one key interval past the ends).
    weights : list of float, optional
        Fixed blend weights over the keys (one frame).
    method : str
        A name in `uvtool.morph.registry.MORPH_METHODS` (default: its default).
    path : {"linear", "smooth"}
        Piecewise between consecutive keys, or a Catmull-Rom curve through all of them.
    fmt : {"obj", "ply"}
    options : dict, optional
        Method options (declared in its registry entry; `shells`: ``lam``, ``iterations``).

    Nothing is written unless every frame was computed; each file is written atomically.
    """
    clock = Clock()
    method = method or MORPH_METHODS.default
    MORPH_METHODS.check_options(method, options or {})
    if fmt not in ("obj", "ply"):
        raise InputError(f"unknown frame format {fmt!r} (use obj or ply)")
    if prefix != os.path.basename(prefix) or not prefix:
        raise InputError(f"frame prefix {prefix!r} must be a plain file name")
    check_outputs(report, inputs=inputs)
    outdir = os.fspath(outdir)
    if os.path.exists(outdir) and not os.path.isdir(outdir):
        raise InputError("output exists and is not a folder", outdir)
    parent = os.path.dirname(os.path.abspath(outdir))
    if not os.path.isdir(parent):
        raise InputError("folder of the output folder does not exist", outdir)
    meshes = [read_mesh(p, with_uv=(i == 0)) for i, p in enumerate(inputs)]
    check_keys([(m.V, m.F) for m in meshes], [str(p) for p in inputs])
    plan = _frame_plan(len(meshes), frames, times, weights, path)
    clock.lap("read")
    A = meshes[0]
    model = MORPH_METHODS[method]([m.V for m in meshes], A.F, **(options or {}))
    clock.lap("setup")
    vols = [signed_volume(m.V, A.F) for m in meshes]
    areas = [surface_area(m.V, A.F) for m in meshes]
    results = []
    for i, (t, w) in enumerate(plan):
        V, info = model.frame(w)
        if not np.isfinite(V).all():
            raise ProcessingError(f"frame {i} (t = {t}) has non-finite coordinates", inputs[0])
        vol, area = signed_volume(V, A.F), surface_area(V, A.F)
        results.append((V, {
            "index": i, "t": t, "weights": w.tolist(),
            "volume": vol, "area": area,
            "volume_ratio": [vol / v if v else None for v in vols],
            "area_ratio": [area / a if a else None for a in areas],
            **info,
        }))
        if progress is not None:
            progress(i + 1, len(plan))
    clock.lap("frames")
    names = [os.path.join(outdir, f"{prefix}_{rec['index']:04d}.{fmt}") for _, rec in results]
    os.makedirs(outdir, exist_ok=True)
    check_outputs(*names, report, inputs=inputs)
    keys = " ".join(str(p) for p in inputs)
    out_frames = []
    for name, (V, rec) in zip(names, results):
        write_mesh_output(name, V, A.F, A.UV, A.FUV, header=file_header(f"morph --method {method}", keys=keys, t=rec["t"]))
        out_frames.append(dict(rec, file=name))
    clock.lap("write")
    rep = header("morph", method=method, path=path, keys=[str(p) for p in inputs], output=outdir,
                 mesh={"vertices": int(len(A.V)), "faces": int(len(A.F)), "uv": A.UV is not None},
                 key_volumes=vols, key_areas=areas, frames=out_frames)
    return finish(rep, clock, report)
