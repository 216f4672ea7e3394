"""Helpers shared by the benchmark scripts: timing, machine description, markdown tables."""

import sys
import datetime
import os
import pathlib
import platform
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: the shared real-world meshes (same convention as tests/conftest.py)
SHARED_MESHES = pathlib.Path(os.environ.get("UVTOOL_SHARED_MESHES", ROOT.parent / "shared" / "meshes"))


def timed(fn, repeats=3, repeat_under=None, no_repeat_over=None):
    """Run ``fn()`` and return ``(best seconds, result of the last run, number of runs)``.

    Up to `repeats` runs, keeping the fastest. With `repeat_under`, the run is
    repeated only if the first one took less than that many seconds (the
    "best of 3 for short runs, single run otherwise" rule); with
    `no_repeat_over`, a first run slower than that is not repeated either.
    """
    t0 = time.perf_counter()
    result = fn()
    best = time.perf_counter() - t0
    runs = 1
    if repeat_under is not None and best >= repeat_under:
        return best, result, runs
    if no_repeat_over is not None and best > no_repeat_over:
        return best, result, runs
    for _ in range(repeats - 1):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
        runs += 1
    return best, result, runs


def interleaved(fns, rounds=3):
    """Best time of each callable over `rounds` rounds that run them one after the other.

    Interleaving keeps slow drifts of the machine's speed (other virtual machines,
    clock changes) from favouring whichever was timed first. Returns
    (list of best seconds, list of the last results).
    """
    best = [float("inf")] * len(fns)
    results = [None] * len(fns)
    for _ in range(rounds):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            results[i] = fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best, results


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def load_average():
    try:
        return "%.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        return "n/a"


def compile_bytecode():
    """Write uvtool's ``.pyc`` files, as ``pip install`` does for an installed package.

    A process started without them compiles every uvtool module it imports from source
    (about 0.1 s of a ``uvtool unwrap`` run on 55 modules): so where the environment sets
    ``PYTHONDONTWRITEBYTECODE`` (this sandbox does) or the checkout is fresh, whole-process
    timings would measure the compiler, not uvtool. Returns a line for the header.
    """
    import compileall

    ok = compileall.compile_dir(str(ROOT / "uvtool"), quiet=1)
    state = "compiled" if ok else "NOT all compiled"
    dont = " (PYTHONDONTWRITEBYTECODE set: written here)" if os.environ.get("PYTHONDONTWRITEBYTECODE") else ""
    return f"- uvtool bytecode: {state}{dont}"


#: every benchmark that imports this module times processes that load uvtool from bytecode
BYTECODE = compile_bytecode()


def machine_header(extra_modules=()):
    """Markdown lines describing the machine, the date, the library versions and `BYTECODE`."""
    import numpy
    import scipy

    versions = [f"python {platform.python_version()}", f"numpy {numpy.__version__}", f"scipy {scipy.__version__}"]
    for name in extra_modules:
        versions.append(f"{name} {module_version(name)}")
    return [
        f"- date: {datetime.datetime.now().astimezone().strftime('%Y-%m-%d %H:%M %Z')}",
        f"- machine: {os.cpu_count()} logical CPUs (nproc), {cpu_model()}, {platform.system()} {platform.release()}",
        f"- versions: {', '.join(versions)}",
        f"- load average at start (1/5/15 min): {load_average()}",
        BYTECODE,
    ]


def module_version(name):
    from importlib import metadata

    dist = {"igl": "libigl"}.get(name, name)
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "?"


def fmt(x, digits=4):
    """Compact number for tables: ints as ints, floats to `digits` significant digits, None/inf as 'inf'."""
    if x is None:
        return "inf"
    if isinstance(x, (str, bool, int)):
        return str(x)
    x = float(x)
    if x != x:
        return "nan"
    if abs(x) == float("inf"):
        return "inf"
    return f"{x:.{digits}g}"


def seconds(t):
    """Seconds with 3 significant digits (at least millisecond resolution)."""
    if t is None:
        return "-"
    if t < 0.01:
        return f"{t:.4f}"
    if t < 1:
        return f"{t:.3f}"
    if t < 100:
        return f"{t:.2f}"
    return f"{t:.0f}"


def ratio(a, b):
    if a is None or b is None or not b:
        return "-"
    return f"{a / b:.2f}"


def table(headers, rows):
    """A markdown table as a string."""
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    for r in rows:
        out.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(out)


# ---------------------------------------------------------------- meshes and systems

def load_disk(path):
    """(V, F) of a single-disk mesh file, or raise ValueError saying why it is not one.

    `read_mesh` + `clean_mesh`, faces oriented consistently, exactly one boundary
    loop (`boundary_loops`), then `check_disk` (one component, genus 0).
    """
    from uvtool.io import read_mesh
    from uvtool.topology.repair import clean_mesh
    from uvtool.topology import boundary_loops, check_disk, orient_faces

    data = read_mesh(path)
    clean = clean_mesh(data.V, data.F)
    V, F = clean.V, clean.F
    F2, _, orientable = orient_faces(F)
    if not orientable:
        raise ValueError("not orientable")
    try:
        loops = boundary_loops(F2)
    except ValueError as exc:
        raise ValueError(f"boundary: {exc}") from None
    if len(loops) != 1:
        raise ValueError(f"{len(loops)} boundary loops")
    F3, _ = check_disk(F2)  # raises TopologyError if not one genus-0 component
    return V, F3


def subdivided_mountain(path):
    """disk/mountain.obj subdivided once by `trimesh.remesh.subdivide` (101,761 V, 202,248 F)."""
    import trimesh

    V, F = load_disk(path)
    V2, F2 = trimesh.remesh.subdivide(V, F)
    return np.asarray(V2, dtype=np.float64), np.asarray(F2, dtype=np.int64)


def free_block(Q, known):
    """(Q_uu, Q_uk, unknown) sliced exactly as `uvtool.solvers.FixedSolver` does."""
    n = Q.shape[0]
    mask = np.ones(n, dtype=bool)
    mask[known] = False
    unknown = np.flatnonzero(mask)
    Qu = Q[unknown]
    return Qu[:, unknown], Qu[:, known], unknown


def pick(arg, allowed, what):
    """The comma-separated names in `arg` (all of `allowed` when empty); exits on an unknown one."""
    names = arg.split(",") if arg else list(allowed)
    bad = [n for n in names if n not in allowed]
    if bad:
        sys.exit(f"unknown {what}(s) {', '.join(bad)} (use {', '.join(allowed)})")
    return names
