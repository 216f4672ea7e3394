"""Atlases of the assets pipelines process: uvtool against a Python script calling xatlas.

Meshes: every model of ``../shared/meshes/assets`` (glTF binaries), the CAD and hard-surface
meshes of ``../shared/meshes`` (fandisk, rocker-arm, featuretype-cad, truck, chair, soup)
and generated primitives (`uvtool.synthetic`): closed cylinders of 8-128 sides (32: Blender's
default cylinder, radius 1, height 2), a box and a box with a cylinder standing on it.

Per mesh and tool, in the same run:

- ``whole s``: wall time of the whole process, what a pipeline pays per file: uvtool is
  ``uvtool unwrap IN -o OUT.obj --report R.json`` (defaults: resolution 2048, padding 4);
  xatlas is a minimal Python script (`XATLAS_SCRIPT`: trimesh reads the file as uvtool does,
  ``xatlas.Atlas.generate`` with resolution 2048 and padding 4, ``xatlas.export`` writes
  the OBJ), the best a user of xatlas's Python binding can do;
- ``compute s``: uvtool's repair, segmentation, flattening and packing (its report's
  timings); xatlas's ``generate`` call;
- xatlas may grow or crop its atlas to W x H texels (not square, and past the resolution
  asked for); its Python binding divides u by W and v by H, a stretch by W / H. Its UVs are
  taken as they lie in its texture: the W x H image in a square of side max(W, H)
  (``xatlas W x H`` in the JSON);
- measured the same way on both outputs (this process, after the runs): ``charts``,
  ``util``: utilization at 2048 / padding 4 (`uvtool.raster.coverage.atlas_pixel_report`,
  pixel centres covered), ``L2 max`` / ``Linf max``: the largest Sander L2 / L-infinity
  stretch of a chart of more than one triangle (each chart normalized by its own areas),
  ``seam``: seam length over the length of all edges (on the mesh welded by position, so
  the glTF vertex splits count once), ``hard on seams``: the share of the hard-edge length
  (dihedral angle above 60 degrees, uvtool's default `--hard-angle`) that lies on seams,
  ``compact``: chart area over its UV convex hull's, area-weighted mean over charts.

Targets (issue 16): whole process faster than xatlas's on every asset, median at most half;
utilization at least xatlas's on 90% of them and a median of at least 0.75; every hard edge
on a seam; L2 stretch at most 1.05 on every chart of more than one triangle; the 32-sided
cylinder at 0.70 utilization or more.

Usage::

    python benchmarks/assets.py [--only SUBSTRING ...] [--repeat R] [--markdown] [--json FILE]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from common import SHARED_MESHES, machine_header, seconds  # noqa: E402

from uvtool import synthetic  # noqa: E402
from uvtool.io import read_mesh, write_obj  # noqa: E402

CAD = ("closed/fandisk.obj", "closed/rocker-arm.obj", "dirty/featuretype-cad.stl",
       "dirty/truck-50parts-nonmanifold.obj", "dirty/chair-nonmanifold.obj", "dirty/soup.stl")
HARD_ANGLE = 60.0
MAX_STRETCH = 1.05
RESOLUTION, PADDING = 2048, 4

XATLAS_SCRIPT = r'''
import sys, time
import numpy as np, trimesh, xatlas
m = trimesh.load(sys.argv[1], force="mesh", process=False)
V = np.ascontiguousarray(m.vertices, dtype=np.float32)
F = np.ascontiguousarray(m.faces, dtype=np.uint32)
atlas = xatlas.Atlas()
atlas.add_mesh(V, F)
po = xatlas.PackOptions()
po.resolution, po.padding = int(sys.argv[4]), int(sys.argv[5])
t = time.perf_counter()
atlas.generate(pack_options=po)
gen = time.perf_counter() - t
vmap, idx, uvs = atlas[0]
xatlas.export(sys.argv[2], V[vmap], idx, uvs)
np.savez(sys.argv[3], vmap=vmap, idx=idx, uvs=uvs, gen=gen, atlases=atlas.atlas_count,
         width=atlas.width, height=atlas.height)
'''


def meshes(tmp, only=()):
    """(name, path, kind) of every benchmark mesh; primitives written to `tmp`."""
    out = []
    d = SHARED_MESHES / "assets"
    if d.is_dir():
        out += [(p.stem, str(p), "asset") for p in sorted(d.glob("*.glb"))]
    out += [(os.path.basename(c).rsplit(".", 1)[0], str(SHARED_MESHES / c), "cad") for c in CAD
            if (SHARED_MESHES / c).exists()]
    prims = [(f"cylinder-{n}", lambda n=n: synthetic.closed_cylinder(n)) for n in (8, 16, 32, 64, 128)]
    prims += [("box", lambda: synthetic.box((1.0, 2.0, 0.5))), ("box-cylinder", synthetic.box_with_cylinder)]
    for name, make in prims:
        path = os.path.join(tmp, name + ".obj")
        write_obj(path, *make())
        out.append((name, path, "primitive"))
    return [m for m in out if not only or any(s in m[0] for s in only)]


def run_uvtool(path, out, report):
    exe = os.path.join(os.path.dirname(sys.executable), "uvtool")
    cmd = [exe] if os.access(exe, os.X_OK) else [sys.executable, "-m", "uvtool"]
    t = time.perf_counter()
    p = subprocess.run(cmd + ["unwrap", path, "-o", out, "--report", report, "-q"], capture_output=True, text=True)
    wall = time.perf_counter() - t
    if p.returncode:
        return {"error": (p.stderr.strip().splitlines() or ["exit %d" % p.returncode])[-1][:200]}
    with open(report) as fh:
        rep = json.load(fh)
    tm = rep["timings"]
    compute = sum(tm.get(k, 0.0) for k in ("repair", "parameterize", "segment", "pack"))
    return {"wall_s": wall, "compute_s": compute}


def run_xatlas(path, out, npz, script):
    t = time.perf_counter()
    p = subprocess.run([sys.executable, script, path, out, npz, str(RESOLUTION), str(PADDING)],
                       capture_output=True, text=True)
    wall = time.perf_counter() - t
    if p.returncode:
        return {"error": (p.stderr.strip().splitlines() or ["exit %d" % p.returncode])[-1][:200]}
    z = np.load(npz)
    return {"wall_s": wall, "compute_s": float(z["gen"]), "atlases": int(z["atlases"]),
            "atlas_size": [int(z["width"]), int(z["height"])]}


def _weld(V, F):
    from uvtool.atlas.preprocess import weld_coincident

    return weld_coincident(V)[F]


def measures(V, F, UV, FUV):
    """The per-output figures of the table (see the module docstring), from arrays."""
    from uvtool.geometry.hull import convex_hull_2d, polygon_area
    from uvtool.geometry.measures import doublearea, face_normals, signed_doublearea_2d
    from uvtool.metrics.atlas import chart_labels
    from uvtool.metrics.distortion import face_singular_values
    from uvtool.raster.coverage import atlas_pixel_report
    from uvtool.topology.edges import directed_edges, unique_edges

    F, FUV = np.asarray(F, np.int64), np.asarray(FUV, np.int64)
    labels = chart_labels(FUV)
    nc = int(labels.max()) + 1
    # faces of no area are left out of the pixel and hard-edge figures, as uvtool's own report
    # does (they have no normal, and their UV is a point or a segment)
    a2 = doublearea(V, F)
    ok3 = a2 > 1e-12 * max(a2.max(initial=0.0), 1e-300)
    pix = atlas_pixel_report(UV, FUV[ok3], labels[ok3], RESOLUTION, PADDING)
    # per-chart stretch, each chart normalized by its own areas
    Vu = (V - V.min(0)) / max(np.ptp(V, axis=0).max(), 1e-300)
    s1, s2, a3 = face_singular_values(Vu, F, UV, FUV)
    auv = np.abs(signed_doublearea_2d(UV, FUV)) / 2
    good = (a3 > 1e-14) & (auv > 1e-18)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv2 = np.where(good, (1 / s1 ** 2 + 1 / s2 ** 2) / 2, 0.0)
        inf = np.where(good, 1 / np.abs(s2), 0.0)
    A3 = np.bincount(labels, a3 * good, nc)
    AUV = np.bincount(labels, auv * good, nc)
    nf = np.bincount(labels, minlength=nc)
    with np.errstate(divide="ignore", invalid="ignore"):
        l2 = np.sqrt(np.bincount(labels, a3 * inv2, nc) / A3 * AUV / A3)
        linf = np.zeros(nc)
        np.maximum.at(linf, labels, inf)
        linf *= np.sqrt(AUV / A3)
    multi = (nf > 1) & (A3 > 0)
    # seams and hard edges on the mesh welded by position
    Fw = _weld(V, F)
    E, he = unique_edges(Fw)
    H, T = directed_edges(Fw), directed_edges(FUV)
    m = len(F)
    face = np.tile(np.arange(m), 3)
    swap = H[:, 0] > H[:, 1]
    t_lo, t_hi = np.where(swap, T[:, 1], T[:, 0]), np.where(swap, T[:, 0], T[:, 1])
    order = np.argsort(he, kind="stable")
    e, f, t_lo, t_hi = he[order], face[order], t_lo[order], t_hi[order]
    cnt = np.bincount(he, minlength=len(E))
    pair = (e[1:] == e[:-1]) & (cnt[e[1:]] == 2)  # manifold interior edges, as (first, second) half-edges
    L = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    seam = np.zeros(len(E), bool)
    seam[e[1:][pair & ((t_lo[1:] != t_lo[:-1]) | (t_hi[1:] != t_hi[:-1]))]] = True
    seam |= cnt > 2
    N = face_normals(V, Fw)
    hard = np.zeros(len(E), bool)
    fa, fb = f[1:][pair], f[:-1][pair]
    cos = np.sum(N[fa] * N[fb], axis=1)
    hard[e[1:][pair]] = (cos < np.cos(np.radians(HARD_ANGLE))) & ok3[fa] & ok3[fb]
    hull_area = np.zeros(nc)
    for c in range(nc):
        Q = UV[np.unique(FUV[labels == c])]
        try:
            Hc = Q[convex_hull_2d(Q)]
        except ValueError:  # no area (a degenerate chart)
            continue
        hull_area[c] = polygon_area(Hc)
    chart_uv = np.bincount(labels, auv * ok3, nc)
    w = hull_area > 0
    compact = float(np.sum(chart_uv[w]) / np.sum(hull_area[w])) if w.any() else 1.0
    return {"charts": nc, "utilization": float(pix["utilization"]),
            "overlapping_pixels": int(pix["overlapping_pixels"]),
            "l2_max": float(np.max(l2[multi])) if multi.any() else 1.0,
            "linf_max": float(np.max(linf[multi])) if multi.any() else 1.0,
            "charts_over_stretch": int(np.sum(l2[multi] > MAX_STRETCH * (1 + 1e-9))),
            "seam_share": float(L[seam].sum() / L.sum()),
            "hard_on_seams": float(L[hard & seam].sum() / L[hard].sum()) if hard.any() else None,
            "hard_edges": int(hard.sum()), "compactness": compact}


def uv_of_uvtool(out):
    md = read_mesh(out, with_uv=True)
    return md.V, md.F, md.UV, md.FUV


def uv_of_xatlas(src, npz):
    import trimesh

    m = trimesh.load(src, force="mesh", process=False)
    z = np.load(npz)
    V = np.asarray(m.vertices, np.float64)
    FUV = z["idx"].astype(np.int64)
    # the binding divides u by the atlas width and v by its height: a W x H atlas (xatlas grows
    # or crops it: 2379 x 1538 for a pavement tile asked at 2048) would come out stretched by
    # W / H; its texels are square, so the atlas is the W x H image in a square of max(W, H)
    W, H = float(z["width"]), float(z["height"])
    UV = z["uvs"].astype(np.float64) * np.array([W, H]) / max(W, H)
    return V, z["vmap"].astype(np.int64)[FUV], UV, FUV


def fmt(x, d=3):
    return "-" if x is None else (f"{x:.{d}f}" if isinstance(x, float) else str(x))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", nargs="*", default=(), help="names containing any of these")
    ap.add_argument("--repeat", type=int, default=1, help="runs per tool and mesh (interleaved); best time kept")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    head = machine_header(("xatlas", "trimesh"))  # (its load average: at the start)
    rows, results = [], []
    with tempfile.TemporaryDirectory() as tmp:
        script = os.path.join(tmp, "xatlas_script.py")
        with open(script, "w") as fh:
            fh.write(XATLAS_SCRIPT)
        for name, path, kind in meshes(tmp, args.only):
            n_faces = len(read_mesh(path).F)
            res = {"name": name, "kind": kind, "faces": n_faces}
            outs = {"uvtool": os.path.join(tmp, name + ".u.obj"), "xatlas": os.path.join(tmp, name + ".x.obj")}
            runs = {"uvtool": [], "xatlas": []}
            for _ in range(args.repeat):
                runs["uvtool"].append(run_uvtool(path, outs["uvtool"], os.path.join(tmp, name + ".json")))
                runs["xatlas"].append(run_xatlas(path, outs["xatlas"], os.path.join(tmp, name + ".npz"), script))
            for tool in ("uvtool", "xatlas"):
                bad = [r for r in runs[tool] if "error" in r]
                if bad:
                    res[tool] = bad[0]
                    continue
                best = min(runs[tool], key=lambda r: r["wall_s"])
                r = dict(best, compute_s=min(x["compute_s"] for x in runs[tool]))
                arrays = uv_of_uvtool(outs[tool]) if tool == "uvtool" else uv_of_xatlas(path, os.path.join(
                    tmp, name + ".npz"))
                r.update(measures(*arrays))
                res[tool] = r
            results.append(res)
            u, x = res["uvtool"], res["xatlas"]
            print(f"  {name}: uvtool {fmt(u.get('wall_s'), 2)} s util {fmt(u.get('utilization'))}; "
                  f"xatlas {fmt(x.get('wall_s'), 2)} s util {fmt(x.get('utilization'))}", file=sys.stderr, flush=True)
    cols = ["mesh", "kind", "faces"]
    for tool in ("uvtool", "xatlas"):
        cols += [f"{tool} whole s", f"{tool} compute s", f"{tool} charts", f"{tool} util", f"{tool} L2 max",
                 f"{tool} Linf max", f"{tool} seam", f"{tool} hard on seams", f"{tool} compact"]
    cols += ["whole uvtool/xatlas"]
    for res in results:
        row = [res["name"], res["kind"], f"{res['faces']:,}"]
        for tool in ("uvtool", "xatlas"):
            r = res[tool]
            if "error" in r:
                row += ["error: " + r["error"]] + [""] * 8
                continue
            row += [seconds(r["wall_s"]), seconds(r["compute_s"]), str(r["charts"]), fmt(r["utilization"]),
                    fmt(r["l2_max"], 4), fmt(r["linf_max"], 3), fmt(r["seam_share"]), fmt(r["hard_on_seams"]),
                    fmt(r["compactness"])]
        ok = "error" not in res["uvtool"] and "error" not in res["xatlas"]
        row.append(fmt(res["uvtool"]["wall_s"] / res["xatlas"]["wall_s"], 2) if ok else "-")
        rows.append(row)
    lines = ["## Assets: uvtool unwrap against a script calling xatlas (`benchmarks/assets.py`)", ""] + head + [""]
    lines.append("- command: `python benchmarks/" + " ".join([os.path.basename(sys.argv[0])] + sys.argv[1:]) + "`")
    lines.append("")
    if args.markdown:
        lines += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)] + ["| " + " | ".join(r) + " |" for r in rows]
    else:
        w = [max(len(c), *(len(r[i]) for r in rows)) for i, c in enumerate(cols)] if rows else [len(c) for c in cols]
        lines += ["  ".join(c.ljust(w[i]) for i, c in enumerate(cols))]
        lines += ["  ".join(v.ljust(w[i]) for i, v in enumerate(r)) for r in rows]
    lines += [""] + summary(results)
    print("\n".join(lines))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"header": head, "results": results}, fh, indent=1)


def summary(results):
    """The targets of the module docstring, each with its figure."""
    both = [r for r in results if "error" not in r["uvtool"] and "error" not in r["xatlas"]]
    assets = [r for r in both if r["kind"] == "asset"]
    out = ["### Targets", ""]
    for label, group in (("assets", assets), ("all meshes", both)):
        if not group:
            continue
        ratio = [r["uvtool"]["wall_s"] / r["xatlas"]["wall_s"] for r in group]
        util_u = [r["uvtool"]["utilization"] for r in group]
        at_least = sum(r["uvtool"]["utilization"] >= r["xatlas"]["utilization"] for r in group)
        out.append(f"- {label} ({len(group)}): whole process faster than xatlas on "
                   f"{sum(x < 1 for x in ratio)}/{len(group)}, median ratio {statistics.median(ratio):.2f} "
                   f"(target: all, median <= 0.5); utilization >= xatlas's on {at_least}/{len(group)} "
                   f"({100 * at_least / len(group):.0f}%, target 90%), median {statistics.median(util_u):.3f} "
                   f"(xatlas {statistics.median(r['xatlas']['utilization'] for r in group):.3f}; target 0.75)")
    hard = [r for r in both if r["uvtool"]["hard_on_seams"] is not None]
    if hard:
        full = sum(r["uvtool"]["hard_on_seams"] >= 1 - 1e-12 for r in hard)
        worst = min(hard, key=lambda r: r["uvtool"]["hard_on_seams"])
        out.append(f"- hard edges on seams: 100% on {full}/{len(hard)} meshes with hard edges; least "
                   f"{worst['uvtool']['hard_on_seams']:.3f} ({worst['name']}; xatlas there "
                   f"{fmt(worst['xatlas']['hard_on_seams'])})")
    over = [(r["name"], r["uvtool"]["charts_over_stretch"], r["uvtool"]["l2_max"]) for r in both
            if r["uvtool"]["charts_over_stretch"]]
    out.append(f"- charts of more than one triangle over L2 {MAX_STRETCH}: "
               + (", ".join(f"{n}: {k} (max {x:.3f})" for n, k, x in over) if over else "none"))
    cyl = [r for r in both if r["name"] == "cylinder-32"]
    if cyl:
        out.append(f"- 32-sided cylinder: utilization {cyl[0]['uvtool']['utilization']:.3f} (target 0.70; xatlas "
                   f"{cyl[0]['xatlas']['utilization']:.3f})")
    return out


if __name__ == "__main__":
    main()
