"""Scaling: `uvtool unwrap` time and peak memory against the number of faces, xatlas in the same run.

Families of meshes, generated here with numpy (deterministic) and written as OBJ to a
temporary folder:

- ``fan``: a centre vertex and n rim vertices on the unit circle, n triangles (n corners:
  100 to 10,000);
- ``fan-corner``: the convex n-gon fanned from one of its corners, n - 2 slivers;
- ``soup``: m separate triangles, centres uniform in [0, 10]^3, corners centre + N(0, 0.05)
  (seed 0; 1k to 200k triangles);
- ``grid``: a k x k square grid over [0, 2 pi]^2, two triangles per cell (2 k^2 faces,
  10k to 2M), height z = 0.1 sin(x) cos(y) so that it is not flat;
- ``scan``: a real closed scan of ``../shared/meshes`` (default
  ``closed/fertility-genus4.off``, 9,000 faces, checked against ``MANIFEST.tsv``),
  subdivided 0 to 3 times by midpoint (1-to-4) subdivision with shared edge midpoints.
  Skipped with a message when the folder or the mesh is absent.

Every mesh is unwrapped in a child process by ``uvtool unwrap IN -o OUT.obj`` (default
options) and by ``uvtool unwrap IN -o OUT.obj -m xatlas`` (the xatlas baseline through the
same CLI, so both pay the same start-up, reading, measuring and writing), each with
``--report FILE`` (the report ``--json`` prints). Columns:

- ``whole s``: wall time of the child process, from the fork to its exit (interpreter start-up
  and imports included);
- ``in-proc s``: the report's ``timings.total``, the job inside the process (read, repair,
  flatten / segment / pack or the xatlas call, metrics, write);
- ``compute s``: uvtool's repair + parameterize + segment + pack stages (as
  ``uvtool compare``); ``generate s``: xatlas's own ``Atlas.generate`` call, timed in its
  worker (``method_info.seconds`` in the report);
- ``peak MB``: ``ru_maxrss`` of the rusage that ``os.wait4`` returns for the child. On Linux
  that is the largest peak resident set of the child *or of any descendant it waited for*,
  here the xatlas worker (``python -m uvtool.baselines.xatlas_worker``, run with
  ``subprocess.run``) or uvtool's atlas pool workers: the maximum of the peaks, not their sum
  (the CLI process is alive, holding the mesh, while the workers run). Linux also carries the
  high-water mark of the process a child is (v)forked from through its exec, so a child's
  ``ru_maxrss`` is at least the peak of the benchmark process itself: each mesh is therefore
  generated and written in a separate spawned process, and the benchmark process stays at
  about 30 MB (its own peak is printed at the end and saved in the JSON as ``parent_peak_mb``,
  the floor of every peak), well under the CLI's start-up footprint;
- ``uvtool/xatlas``: ratio of the whole-process times (below 1: uvtool is faster);
- ``status``: ``ok``, or per tool ``timeout``, ``memory`` (out of memory under the cap),
  ``crashed`` (killed by a signal), ``refused`` (exit 2, an input or usage error: an input the
  tool turns down by design, e.g. more charts than the padded pixels of the resolution hold) or
  ``failed`` (any other non-zero exit), with the last line of its stderr; such a run has no
  times, and its peak is shown as ``>N`` (reached before it stopped).

Both reports are built the same way; xatlas's carries a page index per UV vertex (its
conversion to JSON, about a second per million UV vertices, is inside the CLI's xatlas path
and its ``timings.total``). Writing the report file comes after ``timings.total``.

Each run has a timeout (``--timeout``; the whole process group is killed) and a memory cap
(``--mem-cap`` GB: ``RLIMIT_AS``, set on the child with ``prlimit`` right after its exec and
inherited by the xatlas worker); a run that exceeds one, crashes or exits non-zero is reported
with its status and the benchmark goes on.

The summary fits the exponent b of time ~ faces^b (least squares of log time against log
faces, over the sizes where both tools finished) on the in-process, the whole-process and the
compute / generate times, and says whether uvtool is faster (and smaller) than xatlas at every
such size. The whole-process times carry a constant start-up of about a second, and on small
meshes the in-process times are mostly the ``metrics`` stage (the same code for both tools:
stretch, pixel-level overlap check), both of which flatten those exponents; the compute /
generate exponent is the unwrapper's own. ``uvtool faster whole`` / ``in-proc`` /
``less memory`` count the sizes (of those both finished) where uvtool's time / peak is lower;
``failed uvtool/xatlas`` counts the sizes a tool did not finish (refusals listed apart);
``below xatlas at every size`` is ``yes`` when both finished every size and uvtool's
whole-process time was lower at each. With ``--repeat R`` the runs are interleaved (uvtool,
xatlas, uvtool, ...) and the best time and the largest peak are kept.

``--resolution N`` is passed to both ``uvtool unwrap`` runs (default: the CLI's, 2048);
``--sizes A,B,...`` replaces the sizes (the family's parameter: corners, triangles, k or
subdivisions) of every family run, so it is meant for one family at a time.

Usage (the full run takes hours on the largest meshes; ``--quick``, two small sizes per family,
is a smoke run of one to two minutes)::

    python benchmarks/scaling.py [--families fan,fan-corner,soup,grid,scan] [--quick]
        [--sizes A,B,...] [--max-faces N] [--repeat R] [--timeout S] [--mem-cap GB]
        [--resolution N] [--scan closed/NAME] [--markdown] [--json FILE] [--workdir DIR]
"""

import argparse
import csv
import json
import multiprocessing
import os
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from common import SHARED_MESHES, machine_header, pick, ratio, seconds, table

DEFAULT_SCAN = "closed/fertility-genus4.off"
TOOLS = ("uvtool", "xatlas")
#: uvtool's computation stages (the rest of timings.total is reading, metrics and writing)
COMPUTE_STAGES = ("repair", "parameterize", "segment", "pack")


# ---------------------------------------------------------------- meshes (numpy only)

def fan(n):
    """Centre vertex + n rim vertices on the unit circle; n triangles."""
    t = 2 * np.pi * np.arange(n) / n
    V = np.concatenate([np.zeros((1, 3)), np.stack([np.cos(t), np.sin(t), np.zeros(n)], 1)])
    i = np.arange(n)
    return V, np.stack([np.zeros(n, np.int64), 1 + i, 1 + (i + 1) % n], 1)


def fan_corner(n):
    """Convex n-gon (vertices on the unit circle) fanned from vertex 0: n - 2 slivers."""
    t = 2 * np.pi * np.arange(n) / n
    V = np.stack([np.cos(t), np.sin(t), np.zeros(n)], 1)
    i = np.arange(1, n - 1)
    return V, np.stack([np.zeros(n - 2, np.int64), i, i + 1], 1)


def soup(m, seed=0):
    """m disjoint triangles: centres uniform in [0, 10]^3, corners centre + N(0, 0.05)."""
    rng = np.random.default_rng(seed)
    C = rng.uniform(0, 10, (m, 1, 3))
    V = (C + rng.normal(0, 0.05, (m, 3, 3))).reshape(-1, 3)
    return V, np.arange(3 * m, dtype=np.int64).reshape(m, 3)


def grid(k):
    """k x k cells over [0, 2 pi]^2, two triangles each (2 k^2 faces), z = 0.1 sin(x) cos(y)."""
    s = np.linspace(0, 2 * np.pi, k + 1)
    x, y = np.meshgrid(s, s, indexing="ij")
    V = np.stack([x, y, 0.1 * np.sin(x) * np.cos(y)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
    a = (i * (k + 1) + j).ravel()
    b, c, d = a + k + 1, a + k + 2, a + 1
    return V, np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def subdivide(V, F):
    """Midpoint (1-to-4) subdivision; the midpoint of an edge is shared by its two faces."""
    n = len(V)
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    E.sort(axis=1)
    key, inv = np.unique(E[:, 0] * n + E[:, 1], return_inverse=True)
    a, b = key // n, key % n
    V2 = np.concatenate([V, 0.5 * (V[a] + V[b])])
    m = len(F)
    ab, bc, ca = (n + inv.reshape(-1)[k * m:(k + 1) * m] for k in range(3))
    f0, f1, f2 = F.T
    F2 = np.concatenate([np.stack(t, 1) for t in ((f0, ab, ca), (f1, bc, ab), (f2, ca, bc), (ab, bc, ca))])
    return V2, F2


def write_obj(path, V, F, chunk=200_000):
    """Plain OBJ (v and f lines), written in blocks by %-formatting (fast, numpy arrays only)."""
    with open(path, "w") as fh:
        for s in range(0, len(V), chunk):
            b = V[s:s + chunk]
            fh.write(("v %.9g %.9g %.9g\n" * len(b)) % tuple(b.ravel().tolist()))
        for s in range(0, len(F), chunk):
            b = F[s:s + chunk] + 1
            fh.write(("f %d %d %d\n" * len(b)) % tuple(b.ravel().tolist()))


def find_scan(name):
    """(path, MANIFEST row or None, message) of the scan mesh; path None when it is absent."""
    manifest = SHARED_MESHES / "MANIFEST.tsv"
    rows = {}
    if manifest.is_file():
        with open(manifest, newline="") as fh:
            rows = {r["file"]: r for r in csv.DictReader(fh, delimiter="\t")}
    path = SHARED_MESHES / name
    if not path.is_file():
        return None, None, f"scan family skipped: {path} not found (set UVTOOL_SHARED_MESHES)"
    row = rows.get(name)
    if row is None:
        msg = f"scan: {name} (not in MANIFEST.tsv)"
    else:
        msg = (f"scan: {name} ({row['faces']} faces, genus {row['genus']}, {row['boundary_loops']} boundary "
               f"loops; from {row['source_repo']}, {row['license']})")
    return path, row, msg


# ---------------------------------------------------------------- families

class Family:
    def __init__(self, name, label, sizes, quick, faces, make):
        self.name, self.label, self.sizes, self.quick = name, label, sizes, quick
        self.faces, self.make = faces, make  # faces(param) -> int; make(param) -> (V, F)


def families(scan_name):
    """Every family; the scan one is None (with a message) when its mesh is missing."""
    out = {
        "fan": Family("fan", "corners", [100, 300, 1000, 3000, 10000], [100, 300], lambda n: n, fan),
        "fan-corner": Family("fan-corner", "corners", [100, 300, 1000, 3000, 10000], [100, 300],
                             lambda n: n - 2, fan_corner),
        "soup": Family("soup", "triangles", [1000, 5000, 20000, 50000, 150000, 200000], [1000, 2000], lambda m: m, soup),
        # k = round(sqrt(faces / 2)) for 10k, 50k, 200k, 500k, 2M faces (quick: 2k, 8k)
        "grid": Family("grid", "k", [71, 158, 316, 500, 1000], [32, 63], lambda k: 2 * k * k, grid),
    }
    path, row, msg = find_scan(scan_name)
    if path is None:
        out["scan"] = None
    else:
        base = None

        def load():
            nonlocal base
            if base is None:
                from uvtool.io import read_mesh

                d = read_mesh(str(path))
                base = (np.asarray(d.V, np.float64), np.asarray(d.F, np.int64))
            return base

        def make(s):
            V, F = load()
            for _ in range(s):
                V, F = subdivide(V, F)
            return V, F

        # the face count from MANIFEST.tsv when it is listed: the benchmark process need not read the mesh
        out["scan"] = Family("scan", "subdiv", [0, 1, 2, 3], [0, 1],
                             lambda s: (int(row["faces"]) if row else len(load()[1])) * 4 ** s, make)
    return out, msg


def make_mesh(name, param, scan_name, path):
    """Build one mesh of a family and write it as OBJ; returns (faces, vertices).

    Run in a spawned process (see main): the benchmark process, whose peak every child's
    ru_maxrss starts from, never holds a mesh."""
    fams, _ = families(scan_name)
    V, F = fams[name].make(param)
    write_obj(path, V, F)
    return len(F), len(V)


# ---------------------------------------------------------------- child processes

def uvtool_command():
    """The `uvtool` console script next to this interpreter, else ``python -m uvtool``."""
    exe = os.path.join(os.path.dirname(sys.executable), "uvtool")
    return [exe] if os.access(exe, os.X_OK) else [sys.executable, "-m", "uvtool"]


def run_child(cmd, timeout, mem_cap, log_path):
    """Run `cmd` in its own session; returns wall seconds, rusage figures, status and error.

    The child's rusage comes from os.wait4 (its own plus its waited-for descendants'); on a
    timeout the whole process group (the CLI and the xatlas worker) is killed.
    """
    fired = threading.Event()
    with open(log_path, "wb") as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err,
                                start_new_session=True)
        if mem_cap:  # Popen returns after the exec: the cap holds from the interpreter's start-up on
            try:
                resource.prlimit(proc.pid, resource.RLIMIT_AS, (mem_cap, mem_cap))
            except ProcessLookupError:  # already gone: wait4 below still reaps it
                pass

        def kill():
            fired.set()
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

        timer = threading.Timer(timeout, kill)
        timer.start()
        try:
            _, status, ru = os.wait4(proc.pid, 0)
        except BaseException:  # Ctrl-C: the child is in its own session, take it down too
            kill()
            proc.wait()
            raise
        finally:
            timer.cancel()
        wall = time.perf_counter() - t0
    proc.returncode = code = os.waitstatus_to_exitcode(status)  # reaped: keep Popen from waiting again
    with open(log_path, "rb") as fh:
        lines = fh.read().decode("utf-8", "replace").strip().splitlines()
    last = lines[-1][:300].removeprefix("uvtool: ") if lines else ""
    if fired.is_set():
        st, error = "timeout", f"killed after {timeout:g} s"
    elif code == 0:
        st, error = "ok", None
    elif "out of memory" in last or "MemoryError" in last or "bad_alloc" in last:
        st, error = "memory", last
    elif "timed out" in last:
        st, error = "timeout", last
    elif code == 2:  # InputError / usage error: the tool turns the input down (by design)
        st, error = "refused", f"exit 2" + (f": {last}" if last else "")
    elif code < 0:
        st, error = "crashed", f"signal {signal.Signals(-code).name}" + (f": {last}" if last else "")
    else:
        st, error = "failed", f"exit {code}" + (f": {last}" if last else "")
    return {"status": st, "error": error, "exit": code, "wall_s": None if st == "timeout" else wall,
            "peak_mb": ru.ru_maxrss / 1024, "cpu_s": ru.ru_utime + ru.ru_stime}


def unwrap_once(tool, inp, tmp, args):
    """One `uvtool unwrap` of `inp` by `tool` (uvtool's default, or the xatlas baseline)."""
    out, rep = os.path.join(tmp, f"out-{tool}.obj"), os.path.join(tmp, f"report-{tool}.json")
    for p in (out, rep):
        if os.path.exists(p):
            os.remove(p)
    cmd = uvtool_command() + ["unwrap", inp, "-o", out, "--report", rep] + (["-m", "xatlas"] if tool == "xatlas" else [])
    if args.resolution:
        cmd += ["--resolution", str(args.resolution)]
    r = run_child(cmd, args.timeout, int(args.mem_cap * 2**30) if args.mem_cap else 0,
                  os.path.join(tmp, f"stderr-{tool}.txt"))
    r.update(inproc_s=None, compute_s=None, timings=None, charts=None, mode=None, method=None)
    if r["status"] == "ok":
        try:
            with open(rep) as fh:
                report = json.load(fh)
        except (OSError, ValueError) as exc:
            r.update(status="failed", error=f"no report: {exc}")
            return r
        t = report["timings"]
        info = report.get("method_info") or {}
        compute = info.get("seconds") if tool == "xatlas" else sum(v for k, v in t.items() if k in COMPUTE_STAGES)
        r.update(inproc_s=t["total"], compute_s=compute, timings=t, charts=report.get("charts"),
                 mode=report.get("mode"), method=report.get("method"), utilization=report.get("utilization"),
                 # xatlas may grow its atlas past the resolution asked for (texels, from its worker)
                 atlas_size=[info["atlas_width"], info["atlas_height"]] if "atlas_width" in info else None)
    return r


def best(runs):
    """One figure per tool and size from the repeats: best times, largest peak; first failure wins."""
    bad = [r for r in runs if r["status"] != "ok"]
    b = dict(bad[0] if bad else runs[0])
    b["peak_mb"] = max(r["peak_mb"] for r in runs)
    if not bad:
        for k in ("wall_s", "inproc_s", "compute_s", "cpu_s"):
            vals = [r[k] for r in runs if r[k] is not None]
            b[k] = min(vals) if vals else None
    return b


# ---------------------------------------------------------------- tables

def mb(x):
    return "-" if x is None else f"{x:.0f}"


def status_cell(u, x):
    if u["status"] == "ok" and x["status"] == "ok":
        return "ok"
    return "; ".join(f"{t}: {r['status']}" + (f" ({r['error']})" if r["error"] else "")
                     for t, r in (("uvtool", u), ("xatlas", x)) if r["status"] != "ok")


def family_headers(label):
    return [label, "faces", "uvtool whole s", "uvtool in-proc s", "uvtool compute s", "uvtool peak MB",
            "xatlas whole s", "xatlas in-proc s", "xatlas generate s", "xatlas peak MB",
            "uvtool/xatlas", "status"]


def family_row(e):
    def cells(r):
        if r["status"] != "ok":  # no times; the peak is the one reached until it stopped
            return ["-", "-", "-", ">" + mb(r["peak_mb"])]
        return [seconds(r["wall_s"]), seconds(r["inproc_s"]), seconds(r["compute_s"]), mb(r["peak_mb"])]

    u, x = e["uvtool"], e["xatlas"]
    ok = u["status"] == x["status"] == "ok"
    return ([e["param"], f"{e['faces']:,}"] + cells(u) + cells(x)
            + [ratio(u["wall_s"], x["wall_s"]) if ok else "-", status_cell(u, x)])


def exponent(faces, times):
    """Slope of log(time) against log(faces) by least squares; None under 2 distinct sizes."""
    f, t = np.asarray(faces, float), np.asarray(times, float)
    if len(np.unique(f)) < 2 or np.any(t <= 0):
        return None
    return float(np.polyfit(np.log(f), np.log(t), 1)[0])


def summarize(name, entries):
    both = [e for e in entries if e["uvtool"]["status"] == "ok" and e["xatlas"]["status"] == "ok"]
    faces = [e["faces"] for e in both]
    fit = {f"{tool}_{key}": exponent(faces, [e[tool][key] for e in both])
           for tool in TOOLS for key in ("inproc_s", "wall_s", "compute_s")}
    n = len(both)
    faster = sum(e["uvtool"]["wall_s"] < e["xatlas"]["wall_s"] for e in both)
    faster_in = sum(e["uvtool"]["inproc_s"] < e["xatlas"]["inproc_s"] for e in both)
    smaller = sum(e["uvtool"]["peak_mb"] < e["xatlas"]["peak_mb"] for e in both)
    fails = {t: sum(e[t]["status"] not in ("ok", "refused") for e in entries) for t in TOOLS}
    refused = {t: sum(e[t]["status"] == "refused" for e in entries) for t in TOOLS}
    return {"family": name, "sizes": len(entries), "both_ok": n, **fit,
            "faster_whole": faster, "faster_inproc": faster_in, "smaller_peak": smaller,
            # "below xatlas at every size": every size ran for both and uvtool was faster at each
            "below_everywhere": n > 0 and n == len(entries) and faster == n,
            "failed_uvtool": fails["uvtool"], "failed_xatlas": fails["xatlas"],
            "refused_uvtool": refused["uvtool"], "refused_xatlas": refused["xatlas"],
            "ratios": [e["uvtool"]["wall_s"] / e["xatlas"]["wall_s"] for e in both]}


SUMMARY_HEADERS = ["family", "sizes (both ok)", "uvtool exp in-proc", "uvtool exp whole", "uvtool exp compute",
                   "xatlas exp in-proc", "xatlas exp whole", "xatlas exp generate", "uvtool faster whole", "uvtool faster in-proc", "uvtool less memory",
                   "uvtool/xatlas whole", "failed uvtool/xatlas", "below xatlas at every size"]


def summary_row(s):
    def e(v):
        return "-" if v is None else f"{v:.2f}"

    n = s["both_ok"]
    rng = f"{min(s['ratios']):.2f}-{max(s['ratios']):.2f}" if s["ratios"] else "-"
    return [s["family"], f"{s['sizes']} ({n})", e(s["uvtool_inproc_s"]), e(s["uvtool_wall_s"]), e(s["uvtool_compute_s"]),
            e(s["xatlas_inproc_s"]), e(s["xatlas_wall_s"]), e(s["xatlas_compute_s"]), f"{s['faster_whole']}/{n}", f"{s['faster_inproc']}/{n}",
            f"{s['smaller_peak']}/{n}", rng, f"{s['failed_uvtool']}/{s['failed_xatlas']}"
            + (f" (refused {s['refused_uvtool']}/{s['refused_xatlas']})" if s["refused_uvtool"] or s["refused_xatlas"] else ""),
            "yes" if s["below_everywhere"] else "no"]


def plain(headers, rows):
    """Columns aligned with spaces, for the terminal."""
    cells = [headers] + [[str(c) for c in r] for r in rows]
    w = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    lines = ["  ".join(c.rjust(w[i]) if i < len(headers) - 1 else c for i, c in enumerate(r)) for r in cells]
    lines.insert(1, "  ".join("-" * x for x in w))
    return "\n".join(lines)


# ---------------------------------------------------------------- main

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--families", default="", help="comma-separated subset of fan,fan-corner,soup,grid,scan")
    ap.add_argument("--quick", action="store_true", help="two small sizes per family (a smoke run)")
    ap.add_argument("--sizes", default="", help="comma-separated sizes (the family's parameter) replacing "
                    "the default ones of every family run (meant with one family)")
    ap.add_argument("--max-faces", type=int, default=None, help="skip the sizes with more faces than this")
    ap.add_argument("--repeat", type=int, default=1, help="runs per tool and size, interleaved; best time kept")
    ap.add_argument("--timeout", type=float, default=600, help="seconds before a run is killed (default 600)")
    ap.add_argument("--mem-cap", type=float, default=8, help="address-space cap of each run in GB, RLIMIT_AS "
                    "(default 8; 0: none)")
    ap.add_argument("--resolution", type=int, default=None, help="atlas resolution passed to both "
                    "`uvtool unwrap` runs (default: the CLI's, 2048)")
    ap.add_argument("--scan", default=DEFAULT_SCAN, help=f"scan mesh, relative to the shared meshes (default {DEFAULT_SCAN})")
    ap.add_argument("--markdown", action="store_true", help="print Markdown tables (for docs/benchmarks.md)")
    ap.add_argument("--json", help="write every raw run, the per-size figures and the summary as JSON")
    ap.add_argument("--workdir", help="folder for the temporary meshes and outputs (default: system temp)")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error("--repeat must be at least 1")
    try:
        sizes = [int(x) for x in args.sizes.split(",") if x.strip()]
    except ValueError:
        ap.error("--sizes takes comma-separated integers")

    fams, scan_msg = families(args.scan)
    names = pick(args.families, list(fams), "family")
    md = args.markdown
    head = ["## Scaling: `uvtool unwrap` against xatlas (`benchmarks/scaling.py`)" if md else "Scaling: uvtool unwrap against xatlas", ""]
    head += machine_header(("xatlas",))
    head += [f"- command: `python benchmarks/scaling.py {' '.join(argv if argv is not None else sys.argv[1:])}`",
             f"- per run: timeout {args.timeout:g} s, address-space cap "
             + (f"{args.mem_cap:g} GB" if args.mem_cap else "none") + f", best of {args.repeat}"
             + f"; resolution {args.resolution or 2048}" + ("" if args.resolution else " (the CLI's default)"),
             ] + ([f"- {scan_msg}"] if "scan" in names else [])
    print("\n".join(head), flush=True)

    records, entries = [], {}
    spawn = multiprocessing.get_context("spawn")

    def parent_peak():
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    def dump():
        if args.json:
            with open(args.json, "w") as fh:
                json.dump({"header": head, "args": vars(args), "parent_peak_mb": parent_peak(),
                           "records": records, "sizes": entries,
                           "summary": [summarize(n, entries[n]) for n in entries]}, fh, indent=1)

    with tempfile.TemporaryDirectory(prefix="uvtool-scaling-", dir=args.workdir) as tmp:
        for name in names:
            fam = fams[name]
            if fam is None:
                print(f"\n{scan_msg}", flush=True)
                continue
            entries[name] = []
            for param in sizes or (fam.quick if args.quick else fam.sizes):
                nf = fam.faces(param)
                if args.max_faces and nf > args.max_faces:
                    print(f"{name} {fam.label}={param}: {nf:,} faces > --max-faces, skipped", file=sys.stderr)
                    continue
                inp = os.path.join(tmp, f"{name}-{param}.obj")
                with spawn.Pool(1) as pool:  # a fresh process per mesh, gone before the runs
                    made, nv = pool.apply(make_mesh, (name, param, args.scan, inp))
                if made != nf:
                    raise SystemExit(f"{name} {fam.label}={param}: {made:,} faces made, {nf:,} expected")
                runs = {t: [] for t in TOOLS}
                for rep in range(args.repeat):
                    for tool in TOOLS:
                        r = unwrap_once(tool, inp, tmp, args)
                        r.update(family=name, param=param, faces=nf, vertices=nv, tool=tool, repeat=rep)
                        runs[tool].append(r)
                        records.append(r)
                        print(f"  {name} {fam.label}={param} ({nf:,} faces) {tool}: {r['status']}, whole "
                              f"{seconds(r['wall_s'])} s, in-proc {seconds(r['inproc_s'])} s, peak "
                              f"{mb(r['peak_mb'])} MB" + (f" [{r['error']}]" if r["error"] else ""),
                              file=sys.stderr, flush=True)
                entries[name].append({"param": param, "faces": nf, "vertices": nv,
                                      **{t: best(runs[t]) for t in TOOLS}})
                for f in os.listdir(tmp):  # meshes of up to 2M faces: free the disk at once
                    os.remove(os.path.join(tmp, f))
                dump()

    fmt_table = table if md else plain
    for name, ents in entries.items():
        fam = fams[name]
        print(f"\n{'### ' if md else ''}{name}" + {"fan": ": centre + n rim vertices, n triangles",
                                                  "fan-corner": ": convex n-gon fanned from a corner, n - 2 slivers",
                                                  "soup": ": separate triangles, seed 0",
                                                  "grid": ": k x k cells, 2 k^2 faces, z = 0.1 sin(x) cos(y)",
                                                  "scan": f": {args.scan} subdivided 1-to-4"}[name] + "\n")
        print(fmt_table(family_headers(fam.label), [family_row(e) for e in ents]) if ents else "(no size ran)")
    summary = [summarize(n, entries[n]) for n in entries if entries[n]]
    print(f"\n{'### ' if md else ''}Summary: exponent b of time ~ faces^b (sizes where both finished)\n")
    print(fmt_table(SUMMARY_HEADERS, [summary_row(s) for s in summary]) if summary else "(nothing ran)")
    print(f"\n{'- ' if md else ''}peak of the benchmark process itself (the floor of every peak above): "
          f"{parent_peak():.0f} MB")
    dump()


if __name__ == "__main__":
    main()
