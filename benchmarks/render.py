"""3D rendering: time and peak memory of `uvtool.render.scene.render_mesh`, against Embree.

Target: a 1024x1024 render of a mesh of at least 250k faces in at most 2 s
and at most 1 GB.

Meshes (prepared in a worker process, written as .npy files to a temporary folder):

1. ``spot-subdiv2``: ``../shared/meshes/closed/spot.obj`` (or ``$UVTOOL_SHARED_MESHES``)
   unwrapped by `uvtool.jobs.unwrap.unwrap_file`, read back with ``read_mesh(with_uv=True)``,
   then positions and UVs subdivided twice with `trimesh.remesh.subdivide` (positions on
   ``(V, F)``, UVs on ``(np.c_[UV, 0], FUV)``: same face order, so the children correspond
   face by face): 368,992 faces;
2. ``torus-uv``: `uvtool.synthetic.torus` (600 x 250, 300,000 faces) with analytic UVs
   (``u = i / n_major``, ``v = j / n_minor``, seam vertices duplicated in UV space);
3. ``spot-subdiv3`` (skipped by ``--no-large``): mesh 1 subdivided once more, 1,475,968
   faces, to show scaling.

Configurations: ``aa`` 1 and 2, one view (``three-quarter``) and ``views=("grid",)`` (front,
side, top, three-quarter tiled in one 1024x1024 image, 512x512 pixels each before
supersampling), always 1024x1024 output.

uvtool: each configuration runs in a fresh worker process (this script with a hidden
flag) that loads the mesh, then times ``render_mesh(V, F, UV, FUV, width=1024,
height=1024, views=..., aa=...)`` ``--repeats`` times (render only: reading, unwrapping
and subdivision are outside). Memory: ``resource.getrusage(RUSAGE_SELF).ru_maxrss`` right
before the first render (baseline, mesh loaded) and after the repeats (peak); the table
shows peak - baseline and the absolute peak. Note that a child's ru_maxrss starts at its
parent's high-water mark (Linux copies it at exec), so this driver never holds a mesh;
the worker also resets the kernel's VmHWM through ``/proc/self/clear_refs`` and reports
VmHWM growth as a cross-check (JSON). ``tracemalloc`` peak: one extra render under
``tracemalloc`` (numpy reports its buffers to it). ``raster s``: visibility alone, i.e.
``frame`` + ``Camera.project`` + `uvtool.raster.zbuffer.rasterize` for every view at the
supersampled size, without the back-face culling `render_view` applies to closed,
consistently oriented meshes (so an upper bound; best of the repeats).

Peer: Embree through ``embreex`` (skipped when it does not import), also in a fresh
worker per configuration: primary visibility only (no shading, no anti-aliasing filter),
one ray per sample of the same cameras (`uvtool.render.camera.frame`; pixel centre (x, y)
-> image-plane point ``s = ((x - w/2)/scale + center[0], -(y - h/2)/scale + center[1])``,
direction ``normalize(forward + s_x right + s_y up)``, origin ``eye``). ``embree s`` =
scene build (float32/int32 conversion, ``EmbreeScene`` + ``TriangleMesh`` + a one-ray
cast that commits the BVH) + ray generation + ``scene.run(origins, dirs, output=1)`` for
every view; ``cast s`` = the ``run`` calls alone. embreex's ``run`` casts the rays one
by one on the calling thread (its CPU / wall time, in the JSON, is about 1), so both sides
effectively use one core. ``ratio`` = uvtool best / embree best.

Agreement (aa=1, 1024x1024, each of the four grid views): face id of
``rasterize(P, key, F, w, h)`` (``cam = frame(V, w, h, view); P, key, q = cam.project(V)``)
against Embree's ``primID`` (-1 where ``geomID`` is -1), as a fraction of all pixels and
of the pixels covered by either; mismatches are classified as near an edge when the
barycentric coordinate of the hit (Embree's u, v, 1-u-v, or uvtool's screen barycentrics
from `raster.interpolate`) closest to zero is below 1e-3.

Usage::

    python benchmarks/render.py [--quick] [--no-large] [--no-embree] [--repeats 3] [--json FILE]

``--quick``: only mesh 1 and a single repeat.
"""

import argparse
import gc
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import SHARED_MESHES, load_average, machine_header, seconds, table  # noqa: E402

WIDTH = HEIGHT = 1024
CONFIGS = [(1, "three-quarter"), (2, "three-quarter"), (1, "grid"), (2, "grid")]
TARGET_S, TARGET_MB = 2.0, 1024.0
TORUS = (600, 250)
MARK = "@@RESULT "
EDGE_TOL = 1e-3


# ---------------------------------------------------------------- memory probes (worker side)

def _maxrss_mb():
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def _status_mb(key):
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def _reset_hwm():
    """Reset the kernel's peak RSS (VmHWM) of this process; False if not possible."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


class MemoryProbe:
    """Baseline and peak RSS around a block of work (ru_maxrss, plus VmHWM when resettable)."""

    def start(self):
        gc.collect()
        self.base_maxrss = _maxrss_mb()
        self.base_rss = _status_mb("VmRSS")
        self.hwm_ok = _reset_hwm()
        self.base_hwm = _status_mb("VmHWM") if self.hwm_ok else None

    def stop(self):
        peak = _maxrss_mb()
        hwm = _status_mb("VmHWM") if self.hwm_ok else None
        return {
            "baseline_maxrss_mb": self.base_maxrss,
            "baseline_rss_mb": self.base_rss,
            "peak_maxrss_mb": peak,
            "rss_growth_mb": peak - self.base_maxrss,
            "hwm_growth_mb": (hwm - self.base_hwm) if hwm is not None else None,
            "peak_hwm_mb": hwm,
        }


# ---------------------------------------------------------------- meshes

def _save(folder, name, V, F, UV, FUV):
    d = os.path.join(folder, name)
    os.makedirs(d, exist_ok=True)
    for key, a in (("V", V), ("F", F), ("UV", UV), ("FUV", FUV)):
        np.save(os.path.join(d, key + ".npy"), np.ascontiguousarray(a))
    return d


def _load(d, uv=True):
    keys = ("V", "F", "UV", "FUV") if uv else ("V", "F")
    return [np.load(os.path.join(d, k + ".npy")) for k in keys]


def subdivide_uv(V, F, UV, FUV):
    """One `trimesh.remesh.subdivide` of positions and UVs; the faces stay in correspondence."""
    import trimesh

    V2, F2 = trimesh.remesh.subdivide(V, F)
    U3, FUV2 = trimesh.remesh.subdivide(np.c_[UV, np.zeros(len(UV))], FUV)
    return (np.asarray(V2, dtype=np.float64), np.asarray(F2, dtype=np.int64),
            np.ascontiguousarray(U3[:, :2], dtype=np.float64), np.asarray(FUV2, dtype=np.int64))


def torus_uv(n_major, n_minor):
    """`uvtool.synthetic.torus` with analytic UVs on an (n_major+1) x (n_minor+1) UV grid."""
    from uvtool.synthetic import torus

    V, F = torus(n_major, n_minor)
    i, j = np.meshgrid(np.arange(n_major + 1), np.arange(n_minor + 1), indexing="ij")
    UV = np.stack([i.ravel() / n_major, j.ravel() / n_minor], axis=1)
    # same face order as synthetic._wrap_grid, without the wrap-around
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    i, j = i.ravel(), j.ravel()
    s = n_minor + 1
    a, b, c, d = i * s + j, (i + 1) * s + j, (i + 1) * s + j + 1, i * s + j + 1
    FUV = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int64)
    # check the correspondence: the UV of every corner gives back its vertex's angles
    ang = np.arctan2(V[F, 1], V[F, 0]) % (2 * np.pi)
    du = (ang - 2 * np.pi * UV[FUV, 0] + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(du).max() < 1e-9, "torus UVs do not match the faces"
    return V, F, UV, FUV


def prepare(folder, large, quick):
    """Worker: write the test meshes into `folder`; returns their descriptions."""
    from uvtool.io import read_mesh
    from uvtool.jobs.unwrap import unwrap_file

    out = []
    spot = SHARED_MESHES / "closed" / "spot.obj"
    if spot.is_file():
        t0 = time.perf_counter()
        obj = os.path.join(folder, "spot-unwrapped.obj")
        unwrap_file(str(spot), obj)
        m = read_mesh(obj, with_uv=True)
        t_unwrap = time.perf_counter() - t0
        mesh = (m.V, m.F, m.UV, m.FUV)
        for _ in range(2):
            mesh = subdivide_uv(*mesh)
        out.append({"name": "spot-subdiv2", "dir": _save(folder, "spot-subdiv2", *mesh),
                    "faces": len(mesh[1]), "vertices": len(mesh[0]), "source": str(spot),
                    "unwrap_s": t_unwrap, "base_faces": len(m.F)})
        if large and not quick:
            mesh = subdivide_uv(*mesh)
            out.append({"name": "spot-subdiv3", "dir": _save(folder, "spot-subdiv3", *mesh),
                        "faces": len(mesh[1]), "vertices": len(mesh[0]), "source": str(spot)})
        del mesh
    else:
        print(f"warning: {spot} not found, skipping the spot meshes", file=sys.stderr)
    if not quick or not out:
        mesh = torus_uv(*TORUS)
        out.append({"name": "torus-uv", "dir": _save(folder, "torus-uv", *mesh),
                    "faces": len(mesh[1]), "vertices": len(mesh[0]),
                    "source": f"uvtool.synthetic.torus{TORUS} + analytic UVs"})
    return out


# ---------------------------------------------------------------- views and rays

def view_list(views):
    """[(name, (az, el))] and the tile size, as `render_mesh` lays them out."""
    from uvtool.render.camera import GRID_VIEWS, parse_view

    names = list(GRID_VIEWS) if views == "grid" else [views]
    cols = int(np.ceil(np.sqrt(len(names))))
    rows = -(-len(names) // cols)
    return [(n, parse_view(n)) for n in names], WIDTH // cols, HEIGHT // rows


def camera_rays(cam):
    """Origins and unit directions (float32) through every pixel centre of `cam`, row-major."""
    w, h = cam.width, cam.height
    sx = ((np.arange(w) + 0.5) - w / 2) / cam.scale + cam.center[0]
    sy = -((np.arange(h) + 0.5) - h / 2) / cam.scale + cam.center[1]
    D = (cam.forward[None, None, :] + sx[None, :, None] * cam.right[None, None, :]
         + sy[:, None, None] * cam.up[None, None, :]).reshape(-1, 3)
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    O = np.empty_like(D, dtype=np.float32)
    O[:] = cam.eye
    return O, D.astype(np.float32)


def embree_scene(V, F):
    """An Embree scene of the mesh, committed (a one-ray cast builds the BVH)."""
    from embreex import mesh_construction, rtcore_scene

    scene = rtcore_scene.EmbreeScene()
    mesh = mesh_construction.TriangleMesh(scene, V.astype(np.float32), F.astype(np.int32))
    scene.run(np.zeros((1, 3), np.float32), np.array([[0, 0, 1]], np.float32))
    return scene, mesh


# ---------------------------------------------------------------- workers

def work_render(d, aa, views, repeats, trace):
    from uvtool.render.camera import frame
    from uvtool.raster.zbuffer import rasterize
    from uvtool.render.scene import render_mesh

    V, F, UV, FUV = _load(d)
    probe = MemoryProbe()
    probe.start()
    times, cpu = [], []
    img = info = None
    for _ in range(repeats):
        img = info = None
        t0, c0 = time.perf_counter(), time.process_time()
        img, info = render_mesh(V, F, UV, FUV, width=WIDTH, height=HEIGHT, views=(views,), aa=aa)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    mem = probe.stop()
    res = {"times_s": times, "best_s": min(times), "median_s": statistics.median(times),
           "cpu_s": cpu, "covered_pixels": info["covered_pixels"], "image_shape": list(img.shape),
           "image_mean": float(img.mean()), **mem}
    img = info = None
    named, tw, th = view_list(views)
    rt = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _, view in named:
            cam = frame(V, tw * aa, th * aa, view)
            P, key, q = cam.project(V)
            rasterize(P, key, F, tw * aa, th * aa)
        rt.append(time.perf_counter() - t0)
    res["raster_best_s"] = min(rt)
    if trace:
        import tracemalloc

        gc.collect()
        tracemalloc.start()
        t0 = time.perf_counter()
        render_mesh(V, F, UV, FUV, width=WIDTH, height=HEIGHT, views=(views,), aa=aa)
        res["tracemalloc_s"] = time.perf_counter() - t0
        res["tracemalloc_peak_mb"] = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    return res


def work_embree(d, aa, views, repeats):
    try:
        import embreex  # noqa: F401
    except Exception as exc:  # noqa: BLE001 (any import failure skips the peer)
        return {"skipped": f"{type(exc).__name__}: {exc}"}
    from uvtool.render.camera import frame

    V, F = _load(d, uv=False)
    named, tw, th = view_list(views)
    w, h = tw * aa, th * aa
    probe = MemoryProbe()
    probe.start()
    total, build, cast, cast_cpu, hits = [], [], [], [], 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        scene, mesh = embree_scene(V, F)
        t1 = time.perf_counter()
        tc, cc, hits = 0.0, 0.0, 0
        for _, view in named:
            O, D = camera_rays(frame(V, w, h, view))
            c0, p0 = time.perf_counter(), time.process_time()
            r = scene.run(O, D, output=1)
            tc += time.perf_counter() - c0
            cc += time.process_time() - p0
            hits += int(np.count_nonzero(r["geomID"] >= 0))
            O = D = r = None
        total.append(time.perf_counter() - t0)
        build.append(t1 - t0)
        cast.append(tc)
        cast_cpu.append(cc)
        scene = mesh = None
    mem = probe.stop()
    return {"times_s": total, "best_s": min(total), "median_s": statistics.median(total),
            "build_best_s": min(build), "cast_best_s": min(cast), "cast_times_s": cast,
            "cast_cpu_s": cast_cpu, "hit_samples": hits, "rays": w * h * len(named), **mem}


def work_agree(d):
    try:
        import embreex  # noqa: F401
    except Exception as exc:  # noqa: BLE001
        return {"skipped": f"{type(exc).__name__}: {exc}"}
    from uvtool.render.camera import GRID_VIEWS, frame, parse_view
    from uvtool.raster.zbuffer import edge_setup, interpolate, rasterize

    V, F = _load(d, uv=False)
    scene, _mesh = embree_scene(V, F)
    out = []
    for name in GRID_VIEWS:
        cam = frame(V, WIDTH, HEIGHT, parse_view(name))
        P, key, q = cam.project(V)
        face = rasterize(P, key, F, WIDTH, HEIGHT).ravel()
        O, D = camera_rays(cam)
        r = scene.run(O, D, output=1)
        hit = r["geomID"] >= 0
        ef = np.where(hit, r["primID"], -1).astype(np.int64)
        same = ef == face
        union = (ef >= 0) | (face >= 0)
        bad = ~same
        near = np.zeros(len(face), dtype=bool)
        eb = np.minimum(np.minimum(r["u"], r["v"]), 1 - r["u"] - r["v"])
        near |= hit & (eb < EDGE_TOL)
        # screen barycentrics: interpolate the corners' indicator vectors affinely (q = 1)
        pix, b = interpolate(face.reshape(HEIGHT, WIDTH), edge_setup(P, F), np.ones((len(F), 3)),
                             np.broadcast_to(np.eye(3), (len(F), 3, 3)))
        ub = np.full(len(face), np.inf, dtype=np.float32)
        ub[pix] = b.min(axis=1)
        near |= (face >= 0) & (ub < EDGE_TOL)
        out.append({
            "view": name, "pixels": int(len(face)), "covered_union": int(union.sum()),
            "uvtool_covered": int((face >= 0).sum()), "embree_covered": int(hit.sum()),
            "agree_all": float(same.mean()), "agree_covered": float((same & union).sum() / max(union.sum(), 1)),
            "mismatch": int(bad.sum()), "mismatch_both_hit": int((bad & hit & (face >= 0)).sum()),
            "only_uvtool": int((bad & ~hit).sum()), "only_embree": int((bad & (face < 0)).sum()),
            "mismatch_near_edge": int((bad & near).sum()),
        })
    return {"views": out}


def worker(args):
    if args._worker == "prepare":
        res = prepare(args._dir, not args.no_large, args.quick)
    elif args._worker == "render":
        res = work_render(args._dir, args._aa, args._views, args.repeats, not args.no_tracemalloc)
    elif args._worker == "embree":
        res = work_embree(args._dir, args._aa, args._views, args.repeats)
    elif args._worker == "agree":
        res = work_agree(args._dir)
    else:
        raise SystemExit(f"unknown worker {args._worker}")
    print(MARK + json.dumps(res), flush=True)


def run_worker(kind, args, d, aa=None, views=None):
    """Run this script as a worker in a fresh interpreter; its result dict."""
    cmd = [sys.executable, os.path.abspath(__file__), "--_worker", kind, "--_dir", d,
           "--repeats", str(args.repeats)]
    if aa is not None:
        cmd += ["--_aa", str(aa), "--_views", views]
    for flag in ("quick", "no_large", "no_tracemalloc"):
        if getattr(args, flag):
            cmd.append("--" + flag.replace("_", "-"))
    p = subprocess.run(cmd, stdout=subprocess.PIPE, text=True)
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith(MARK)]
    if p.returncode or not lines:
        sys.stdout.write(p.stdout)
        return {"error": f"worker {kind} exited with {p.returncode}"}
    return json.loads(lines[-1][len(MARK):])


# ---------------------------------------------------------------- driver

RENDER_SOURCES = ("uvtool/render/scene.py", "uvtool/raster/zbuffer.py", "uvtool/render/camera.py",
                  "uvtool/render/draw.py", "uvtool/raster/spans.py")


def source_digest():
    """Short sha256 of the renderer's sources (the figures belong to this exact code)."""
    import hashlib

    from common import ROOT

    h = hashlib.sha256()
    for rel in RENDER_SOURCES:
        p = ROOT / rel
        h.update(rel.encode() + b"\0" + (p.read_bytes() if p.is_file() else b"missing") + b"\0")
    return h.hexdigest()[:12]


def mb(x):
    return "-" if x is None else f"{x:.0f}"


def row(mesh, aa, views, u, e):
    cfg = f"aa={aa}, {'grid (4 views)' if views == 'grid' else '1 view'}"
    if "error" in u:
        return [mesh["name"], f"{mesh['faces']:,}", cfg] + ["error"] * 9
    ok = u["median_s"] <= TARGET_S and u["rss_growth_mb"] <= TARGET_MB
    if e is None or "skipped" in e or "error" in e:
        es = cs = rt = "-"
    else:
        es, cs, rt = seconds(e["best_s"]), seconds(e["cast_best_s"]), f"{u['best_s'] / e['best_s']:.1f}"
    return [mesh["name"], f"{mesh['faces']:,}", cfg, seconds(u["best_s"]), seconds(u["median_s"]),
            seconds(u["raster_best_s"]), mb(u["rss_growth_mb"]), mb(u["peak_maxrss_mb"]),
            mb(u.get("tracemalloc_peak_mb")), es, cs, rt, "yes" if ok else "no"]


HEADERS = ["mesh", "faces", "config", "uvtool best s", "uvtool median s", "raster s",
           "peak RSS growth MB", "peak RSS MB", "tracemalloc peak MB", "embree s", "embree cast s",
           "ratio uvtool/embree", "<= 2 s & 1 GB"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only spot subdivided twice, one repeat")
    ap.add_argument("--no-large", action="store_true", help="skip spot subdivided 3 times (1.5M faces)")
    ap.add_argument("--no-embree", action="store_true", help="skip the Embree peer")
    ap.add_argument("--no-tracemalloc", action="store_true", help="skip the extra render under tracemalloc")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per configuration (default 3)")
    ap.add_argument("--workdir", help="folder for the temporary mesh files (default: system temp)")
    ap.add_argument("--json", help="write the raw figures as JSON")
    ap.add_argument("--_worker", help=argparse.SUPPRESS)
    ap.add_argument("--_dir", help=argparse.SUPPRESS)
    ap.add_argument("--_aa", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--_views", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.quick:
        args.repeats = 1
    if args._worker:
        return worker(args)

    from importlib.util import find_spec

    try:
        have_embree = not args.no_embree and find_spec("embreex") is not None
    except (ImportError, ValueError):
        have_embree = False
    print("\n".join(machine_header(("trimesh", "embreex"))))
    digest = source_digest()
    print(f"- renderer sources ({', '.join(RENDER_SOURCES)}): sha256 {digest}")
    print(f"- {WIDTH}x{HEIGHT} output, {args.repeats} repeat(s) per configuration, each configuration "
          "in a fresh process")
    if args.no_embree:
        print("- Embree peer: skipped (--no-embree)")
    elif not have_embree:
        print("- Embree peer: skipped (`import embreex` fails; `pip install embreex` to enable it)")
    results = {"meshes": [], "runs": [], "agreement": [], "repeats": args.repeats,
               "width": WIDTH, "height": HEIGHT, "embree": have_embree,
               "render_sources_sha256": digest, "header": machine_header(("trimesh", "embreex"))}
    rows = []
    with tempfile.TemporaryDirectory(prefix="renderbench-", dir=args.workdir) as tmp:
        t0 = time.perf_counter()
        meshes = run_worker("prepare", args, tmp)
        if isinstance(meshes, dict):
            raise SystemExit(f"mesh preparation failed: {meshes.get('error')}")
        print(f"- meshes prepared in {time.perf_counter() - t0:.1f} s (not timed): "
              + ", ".join(f"{m['name']} {m['faces']:,} faces / {m['vertices']:,} vertices" for m in meshes))
        print()
        print(table(HEADERS, []), flush=True)
        for m in meshes:
            results["meshes"].append({k: v for k, v in m.items() if k != "dir"})
            for aa, views in CONFIGS:
                u = run_worker("render", args, m["dir"], aa, views)
                e = run_worker("embree", args, m["dir"], aa, views) if have_embree else None
                results["runs"].append({"mesh": m["name"], "faces": m["faces"], "aa": aa, "views": views,
                                        "uvtool": u, "embree": e})
                rows.append(row(m, aa, views, u, e))
                print("| " + " | ".join(rows[-1]) + " |", flush=True)
            if have_embree:
                a = run_worker("agree", args, m["dir"])
                results["agreement"].append({"mesh": m["name"], **a})
    print()
    print(table(HEADERS, rows))
    print()
    print(summary(results))
    print(f"- load average at end (1/5/15 min): {load_average()}")
    if source_digest() != digest:
        print("- WARNING: the renderer's sources changed during the run; the figures may mix versions")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=2)


def summary(results):
    lines = []
    runs = [r for r in results["runs"] if "error" not in r["uvtool"]]
    default = [r for r in runs if r["aa"] == 2 and r["views"] == "three-quarter" and r["faces"] >= 250_000]
    for r in default:
        u = r["uvtool"]
        ok = u["median_s"] <= TARGET_S and u["rss_growth_mb"] <= TARGET_MB
        lines.append(f"- target (1024x1024, default aa=2, one view, >= 250k faces: <= {TARGET_S:g} s and "
                     f"<= 1 GB) on {r['mesh']} ({r['faces']:,} faces): {'HOLDS' if ok else 'FAILS'} "
                     f"(median {u['median_s']:.2f} s, best {u['best_s']:.2f} s, peak RSS growth "
                     f"{u['rss_growth_mb']:.0f} MB, absolute peak {u['peak_maxrss_mb']:.0f} MB)")
    held = [r for r in runs if r["faces"] >= 250_000]
    n_ok = sum(r["uvtool"]["median_s"] <= TARGET_S and r["uvtool"]["rss_growth_mb"] <= TARGET_MB for r in held)
    lines.append(f"- all configurations on meshes >= 250k faces: target holds on {n_ok}/{len(held)} "
                 "(median time, ru_maxrss growth)")
    skipped = {r["embree"]["skipped"] for r in results["runs"] if r.get("embree") and "skipped" in r["embree"]}
    for why in sorted(skipped):
        lines.append(f"- Embree peer skipped: {why}")
    diffs = [abs(r["uvtool"]["hwm_growth_mb"] - r["uvtool"]["rss_growth_mb"]) for r in runs
             if r["uvtool"].get("hwm_growth_mb") is not None]
    if diffs:
        lines.append(f"- VmHWM cross-check of the RSS growth: largest difference to ru_maxrss "
                     f"{max(diffs):.1f} MB")
    for a in results["agreement"]:
        if "views" not in a:
            lines.append(f"- agreement on {a['mesh']}: {a.get('skipped') or a.get('error')}")
            continue
        for v in a["views"]:
            lines.append(f"- agreement uvtool rasterize vs Embree, {a['mesh']}, {v['view']}, aa=1 1024x1024: "
                         f"{100 * v['agree_all']:.3f}% of all pixels, {100 * v['agree_covered']:.3f}% of the "
                         f"{v['covered_union']:,} covered; {v['mismatch']} differ ({v['mismatch_both_hit']} "
                         f"other face, {v['only_uvtool']} uvtool only, {v['only_embree']} Embree only), "
                         f"{v['mismatch_near_edge']} of them within {EDGE_TOL:g} (barycentric) of an edge")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
