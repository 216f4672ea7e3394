"""xatlas (Young 2018-, https://github.com/jpcy/xatlas) as a baseline, run in a child process.

xatlas segfaults on some clean meshes (an 81,920-face icosphere,
``trimesh.creation.icosphere(subdivisions=6)``, with xatlas 0.0.11), which would
take the whole interpreter down; running it in ``python -m
uvtool.baselines.xatlas_worker`` turns a crash or a hang into a
:class:`~uvtool.errors.ProcessingError`.

What the binding returns, checked on xatlas 0.0.11: one output face per input
face, in input order and with the input winding (``vmapping[indices] == F``);
faces xatlas ignores (zero-length edges, repeated indices, (near) zero area)
are kept but their corners belong to no chart and sit at UV (0, 0). UVs are
xatlas's texel coordinates divided by the atlas width and height.
"""

import io
import os
import subprocess
import sys
import time

import numpy as np

from ..errors import InputError, ProcessingError
from ..processes import signal_name
from .xatlas_worker import EXIT_REJECTED, PARENT_ENV

_PKG_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def worker_command(resolution, padding):
    """The command line of the child process that runs xatlas (npz in on stdin, out on stdout)."""
    return [sys.executable, "-m", "uvtool.baselines.xatlas_worker",
            "--resolution", str(int(resolution)), "--padding", str(int(padding))]


def _check_input(V, F, path):
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F)
    if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3 or len(F) == 0:
        raise InputError(f"xatlas needs V (n, 3) and a non-empty F (m, 3), got {V.shape} and {F.shape}", path)
    if not np.issubdtype(F.dtype, np.integer) or F.min() < 0 or F.max() >= len(V):
        raise InputError("face indices out of range", path)
    if not np.isfinite(V).all():
        raise InputError("vertex positions are not finite", path)
    return V, F.astype(np.int64)


def xatlas_available():
    """Whether the xatlas binding is installed (it is a dependency, but a wheel may be missing)."""
    import importlib.util

    return importlib.util.find_spec("xatlas") is not None


def _run_worker(V, F, resolution, padding, timeout, path):
    """Run the worker and return its output arrays (through its pipes: no temporary files)."""
    if not xatlas_available():
        raise ProcessingError("the xatlas baseline is not installed (pip install xatlas)", path)
    buf = io.BytesIO()
    np.savez(buf, V=V, F=F)
    env = dict(os.environ)
    # the child must import this very package, installed or not
    env["PYTHONPATH"] = os.pathsep.join(p for p in (_PKG_ROOT, env.get("PYTHONPATH")) if p)
    env[PARENT_ENV] = str(os.getpid())
    try:
        # (run() kills the child on any exception here, SIGTERM's and Ctrl-C's included)
        proc = subprocess.run(worker_command(resolution, padding), env=env, input=buf.getvalue(),
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=timeout)
    except subprocess.TimeoutExpired:  # run() has killed and reaped the child
        raise ProcessingError(f"xatlas timed out after {timeout:g} s", path) from None
    if proc.returncode < 0:
        name = signal_name(proc.returncode).removeprefix("signal ")  # (a number when it has no name)
        raise ProcessingError(f"xatlas crashed (signal {name})", path)
    lines = proc.stderr.decode("utf-8", "replace").strip().splitlines()
    why = lines[-1][:300] if lines else f"exit status {proc.returncode}"
    if proc.returncode == EXIT_REJECTED:
        raise InputError(f"xatlas rejected the mesh: {why}", path)
    if proc.returncode != 0 or not proc.stdout:
        raise ProcessingError(f"xatlas failed: {why}", path)
    try:
        with np.load(io.BytesIO(proc.stdout)) as z:
            return {k: z[k] for k in z.files}
    except (ValueError, OSError, EOFError) as exc:
        raise ProcessingError(f"xatlas worker output is unreadable: {exc}", path) from None


def run_xatlas(V, F, resolution=2048, padding=4, timeout=600, path=None):
    """Chart, parametrize and pack a mesh with xatlas, in a child process.

    xatlas runs with its default chart and pack options except
    ``PackOptions.resolution`` and ``PackOptions.padding``. With
    ``texels_per_unit`` left at 0, xatlas estimates the texel density from
    `resolution`, so the atlas may come out somewhat larger than requested
    (e.g. 2559 x 2555 for resolution 2048); ``atlas_width`` / ``atlas_height``
    are what it produced.

    Parameters
    ----------
    V : (n, 3) float64
        Passed to xatlas as float32.
    F : (m, 3) int64
    resolution, padding : int
        xatlas ``PackOptions`` (texels).
    timeout : float
        Seconds before the child is killed.
    path : str, optional
        Named in error messages.

    Returns
    -------
    dict
        ``UV`` (k, 2) float64 in [0, 1]^2 (xatlas texel coordinates divided by
        the atlas size); ``FUV`` (m, 3) int64, row f is face ``F[f]`` with the
        same corner order (``vmapping[FUV] == F``); ``vmapping`` (k,) int64, the
        vertex of V behind each UV vertex; ``atlas_index`` (k,) int64, the atlas
        page of each UV vertex (-1 for faces xatlas ignored); ``chart_count``,
        ``atlas_count``, ``utilization`` (page 0) and ``utilization_per_atlas``,
        ``texels_per_unit`` as xatlas reports them; ``atlas_width``,
        ``atlas_height`` (texels); ``ignored_faces``, the number of faces xatlas
        left out of every chart (degenerate ones, or any it could not chart):
        kept as xatlas returns them, every corner on one UV point (a baseline
        is measured as it is, not repaired); ``seconds``, the time of
        ``Atlas.generate`` measured in the child; ``wall_seconds``, the whole
        call; ``notes``, list of str.

    Raises
    ------
    InputError
        Malformed arrays, or xatlas rejects the mesh.
    ProcessingError
        xatlas crashed (``"xatlas crashed (signal SIGSEGV)"``), timed out
        (``"xatlas timed out after N s"``), failed, or returned output that does
        not match the input faces.
    """
    V, F = _check_input(V, F, path)
    t0 = time.perf_counter()
    res = _run_worker(V, F, resolution, padding, timeout, path)
    vmapping = res["vmapping"].astype(np.int64)
    FUV = res["indices"].astype(np.int64).reshape(-1, 3)
    width, height = int(res["width"]), int(res["height"])
    pages = int(res["atlas_count"])
    # the binding divides by the atlas size; a mesh without any chart has size 0 (NaN UVs)
    UV = np.nan_to_num(res["uvs"].astype(np.float64).reshape(-1, 2), nan=0.0)
    if FUV.shape != F.shape or not np.array_equal(vmapping[FUV], F):
        raise ProcessingError("xatlas output faces do not match the input faces", path)
    if width and height:
        texel = UV * (width, height)
        if texel.min() < -1e-3 or np.any(texel.max(axis=0) > (width + 1e-3, height + 1e-3)):
            raise ProcessingError("xatlas UVs fall outside the atlas", path)
    UV = np.clip(UV, 0.0, 1.0)  # float32 rounding only
    atlas_index = res["atlas_index"].astype(np.int64)
    charted = res["chart_index"] >= 0
    ign = ~charted[FUV].all(axis=1)
    notes = []
    if ign.any():
        # kept as xatlas leaves them (collapsed onto one UV point: unbounded stretch), not repaired
        notes.append(f"xatlas left {int(ign.sum())} face(s) out of every chart, their UVs collapsed to a point")
    if pages > 1:
        notes.append(f"xatlas made {pages} atlas pages; each page's UVs fill [0,1]^2 and pages overlap "
                     "(atlas_index gives the page)")
    util = np.atleast_1d(res["utilization"]).astype(np.float64)
    return {
        "UV": UV, "FUV": FUV, "vmapping": vmapping, "atlas_index": atlas_index,
        "chart_count": int(res["chart_count"]), "atlas_count": pages,
        "utilization": float(util[0]) if len(util) else 0.0,
        "utilization_per_atlas": [float(u) for u in util],
        "texels_per_unit": float(res["texels_per_unit"]),
        "atlas_width": width, "atlas_height": height,
        "ignored_faces": int(ign.sum()),
        "seconds": float(res["seconds"]), "wall_seconds": time.perf_counter() - t0,
        "notes": notes,
    }
