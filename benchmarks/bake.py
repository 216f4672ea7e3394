"""Tangent-space normal baking: `uvtool bake` against Blender Cycles on a shared scan (issue 19).

HIGH is a closed scan of ``../shared/meshes`` (``$UVTOOL_SHARED_MESHES``; default
``closed/armadillo.obj``, 86,482 faces, the largest closed scan there), written with explicit
``vn`` normals: the smooth, area-weighted vertex normals uvtool computes for a file without any
(`uvtool.render.scene.vertex_normals`), so that both bakers sample the same normals of HIGH
(``--high-normals none`` writes it without them: each tool's own smooth normals, Blender's
being angle-weighted). LOW is HIGH simplified to about 5,000 faces by uvtool's own quadric
simplification (`uvtool.atlas.coarse.simplify`, fast-simplification), unwrapped by ``uvtool
unwrap LOW.obj -o LOW-uv.obj`` (the default atlas) and written as an OBJ with ``v``, ``vt``,
``vn`` (the same smooth normals, of LOW-uv) and ``f v/vt/vn``: Blender's importer takes the
``vn`` as custom normals, so both tools shade LOW alike (the script checks Blender's corner
normals against the file's).

Both bakers at the same resolution (``--resolution``, default 1024) and ray reach D (default
2% of LOW's bounding-box diagonal), without gutters:

1. ``uvtool bake HIGH LOW -o DIR --maps normal --resolution R --max-distance D --dilate 0`` as a
   child process: whole-process wall time and peak RSS (``os.wait4``'s ``ru_maxrss``), and the
   report's ``timings`` (``total``: in-process);
2. Blender (bpy) in a child Python, `benchmarks/blender_bake.py`: both OBJs imported, smooth
   shading, LOW active and HIGH selected, Cycles on the CPU at 1 sample, ``bake(type='NORMAL',
   normal_space='TANGENT', use_selected_to_active=True, cage_extrusion=D, max_ray_distance=2 D,
   margin=0)`` into an R x R image filled with a colour a bake cannot write (alpha 0), saved
   as PNG: whole-process wall time and peak RSS, and the bake operator's own seconds.

Runs are interleaved (uvtool, Blender, uvtool, ...; ``--rounds``, default 3) and the best of
each figure is kept. The maps are compared over the texels both cover: Blender's are the texels
it wrote (alpha 255), uvtool's the texel centres its atlas covers (`uvtool.bake.texels`, the
texels the bake computes). Both are decoded as ``normalize(rgb / 255 * 2 - 1)``; the angle
between them per texel, in degrees: median, mean, 90th and 99th percentile. The same angles
with Blender's map flipped upside down and with its green channel negated are printed as the
check of row order and +Y convention.

Targets (issue 19): median angle under 2 degrees over covered texels; uvtool's time at most
Blender's (whole process, and in-process: the report's total against the bake operator).

    python benchmarks/bake.py [--markdown] [--json FILE] [--blender PYTHON] [--mesh PATH]
                              [--faces 5000] [--resolution 1024] [--distance-fraction 0.02]
                              [--rounds 3] [--high-normals file|none] [--keep DIR]
"""

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from common import ROOT, SHARED_MESHES, machine_header, module_version  # noqa: E402

UVTOOL_PY = sys.executable


def write_obj(path, V, F, N=None, UV=None, FUV=None):
    """An OBJ with ``v`` (and ``vt``, ``vn`` per vertex): ``f v/vt/vn``, ``f v//vn`` or ``f v``."""
    F = np.asarray(F, dtype=np.int64) + 1
    with open(path, "w") as f:
        f.write("".join("v %.17g %.17g %.17g\n" % tuple(p) for p in V))
        if UV is not None:
            f.write("".join("vt %.17g %.17g\n" % tuple(p) for p in UV))
        if N is not None:
            f.write("".join("vn %.9g %.9g %.9g\n" % tuple(p) for p in N))
        if UV is not None:
            T = np.asarray(FUV, dtype=np.int64) + 1
            f.write("".join(f"f {a}/{x}/{a} {b}/{y}/{b} {c}/{z}/{c}\n" for (a, b, c), (x, y, z) in zip(F, T)))
        elif N is not None:
            f.write("".join(f"f {a}//{a} {b}//{b} {c}//{c}\n" for a, b, c in F))
        else:
            f.write("".join(f"f {a} {b} {c}\n" for a, b, c in F))


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def prepare(src, work, faces, high_normals):
    """HIGH.obj, LOW.obj (simplified), LOW-uv.obj (unwrapped) and LOW-bake.obj (with vn) in `work`."""
    from uvtool.atlas.coarse import simplify
    from uvtool.io import read_mesh
    from uvtool.render.scene import vertex_normals

    m = read_mesh(src)
    V, F = m.V, m.F
    high = os.path.join(work, "HIGH.obj")
    write_obj(high, V, F, vertex_normals(V, F) if high_normals == "file" else None)
    simp = simplify(V, F, faces)
    if simp is None:
        raise SystemExit("fast-simplification is not installed (uvtool's simplification needs it)")
    Vc, Fc = simp
    low = os.path.join(work, "LOW.obj")
    write_obj(low, Vc, Fc)
    t = time.perf_counter()
    r = subprocess.run([UVTOOL_PY, "-m", "uvtool", "unwrap", low, "-o", os.path.join(work, "LOW-uv.obj")],
                       env=_env(), capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"uvtool unwrap failed: {r.stderr[-2000:]}")
    unwrap_s = time.perf_counter() - t
    L = read_mesh(os.path.join(work, "LOW-uv.obj"), with_uv=True)
    low_bake = os.path.join(work, "LOW-bake.obj")
    write_obj(low_bake, L.V, L.F, vertex_normals(L.V, L.F), L.UV, L.FUV)
    diag = float(np.linalg.norm(np.ptp(L.V, axis=0)))
    warnings = [ln.split("WARNING: ", 1)[1] for ln in r.stderr.splitlines() if "WARNING: " in ln]
    return {"high": high, "low": low_bake, "high_faces": len(F), "high_vertices": len(V),
            "simplified_faces": len(Fc), "low_faces": len(L.F), "low_vertices": len(L.V), "diagonal": diag,
            "unwrap_seconds": unwrap_s, "unwrap_warnings": warnings, "UV": L.UV, "FUV": L.FUV}


def run_child(cmd, env=None):
    """(wall seconds, peak RSS in MB, CPU seconds (user + system), returncode, stderr) of a child process."""
    err = tempfile.TemporaryFile()
    t = time.perf_counter()
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=err)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    p.returncode = os.waitstatus_to_exitcode(status)
    err.seek(0)
    return wall, ru.ru_maxrss / 1024.0, ru.ru_utime + ru.ru_stime, p.returncode, err.read().decode(errors="replace")


def run_uvtool(prep, out, R, D):
    rep = out + "-report.json"
    cmd = [UVTOOL_PY, "-m", "uvtool", "bake", prep["high"], prep["low"], "-o", out, "--maps", "normal",
           "--resolution", str(R), "--max-distance", repr(D), "--dilate", "0", "--report", rep]
    wall, rss, cpu, rc, err = run_child(cmd, _env())
    if rc:
        raise SystemExit(f"uvtool bake failed ({rc}): {err[-2000:]}")
    with open(rep) as f:
        report = json.load(f)
    return {"wall": wall, "rss_mb": rss, "cpu": cpu, "in_process": report["timings"]["total"],
            "bake_stage": report["timings"]["bake"], "timings": report["timings"], "report": report}


def run_blender(py, prep, out, R, D):
    png, js = os.path.join(out, "blender.png"), os.path.join(out, "blender.json")
    cmd = [py, str(ROOT / "benchmarks" / "blender_bake.py"), prep["high"], prep["low"], png, js, str(R), repr(D)]
    wall, rss, cpu, rc, err = run_child(cmd)
    if rc:
        raise SystemExit(f"Blender bake failed ({rc}): {err[-2000:]}")
    with open(js) as f:
        info = json.load(f)
    s = info["seconds"]
    return {"wall": wall, "rss_mb": rss, "cpu": cpu, "in_process": s["bake"], "script": s["script"], "seconds": s,
            "info": info, "png": png}


def _decode(rgb):
    n = rgb[..., :3].astype(np.float64) / 255.0 * 2.0 - 1.0
    return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)


def _angles(a, b):
    return np.degrees(np.arccos(np.clip(np.einsum("...i,...i->...", a, b), -1.0, 1.0)))


def _stats(a):
    if not len(a):
        return {"texels": 0}
    p90, p99 = np.percentile(a, [90, 99])
    return {"texels": int(len(a)), "median": float(np.median(a)), "mean": float(a.mean()), "p90": float(p90),
            "p99": float(p99), "max": float(a.max())}


def compare(uv_png, bl_png, UV, FUV, R, rule=None):
    """Angles between the two maps over the texels both cover, and the orientation checks."""
    from uvtool.bake.texels import texel_samples
    from uvtool.io.image import read_image

    U = np.asarray(read_image(uv_png))
    B = np.asarray(read_image(bl_png))
    if U.dtype != np.uint8:  # (8-bit PNGs either way; a float reader gives 0..1)
        U = np.rint(np.asarray(U, dtype=np.float64) * 255).astype(np.uint8)
        B = np.rint(np.asarray(B, dtype=np.float64) * 255).astype(np.uint8)
    pixel = texel_samples(UV, FUV, R)[0]
    mu = np.zeros(R * R, dtype=bool)
    mu[pixel] = True
    mu = mu.reshape(R, R)
    mb = B[..., 3] == 255
    nu, nb = _decode(U), _decode(B)
    both = mu & mb
    out = {"uvtool_texels": int(mu.sum()), "blender_texels": int(mb.sum()), "both": int(both.sum()),
           "uvtool_only": int((mu & ~mb).sum()), "blender_only": int((mb & ~mu).sum()),
           "blender_alpha_values": sorted(int(x) for x in np.unique(B[..., 3]))}
    out["as_saved"] = _stats(_angles(nu, nb)[both])
    flipY = nb * np.array([1.0, -1.0, 1.0])
    out["green_negated"] = _stats(_angles(nu, flipY)[both])
    both_f = mu & mb[::-1]
    out["rows_flipped"] = _stats(_angles(nu, nb[::-1])[both_f])
    if rule is not None:
        pix, same, offset = rule
        differ = np.zeros(R * R, dtype=bool)
        differ[pix[~same]] = True
        differ = differ.reshape(R, R)
        ang = _angles(nu, nb)
        out["rule_differs"] = int((both & differ).sum())
        out["same_rule"] = _stats(ang[both & ~differ])
        out["rule_differs_stats"] = _stats(ang[both & differ])
        off = np.full(R * R, np.nan)
        off[pix] = offset
        o = off.reshape(R, R)[both & differ]
        o = o[np.isfinite(o)]
        out["rule_differs_blender_offset"] = [float(x) for x in np.percentile(o, [0, 50, 100])] if len(o) else None
    return out


def first_hit_rule(prep, R, D):
    """Per texel (flat index), whether Blender's rule and uvtool's pick the same face of HIGH.

    uvtool takes the hit nearest to LOW's point p along LOW's normal n within D either way;
    Blender (no cage) the first hit of the ray from p + D n towards -n within 2 D. Both are
    cast here with uvtool's ray caster (in-process, not timed); returns (texel indices, same
    face, offset of Blender's hit along n)."""
    from uvtool.bake.core import _interp
    from uvtool.bake.texels import texel_samples
    from uvtool.io import read_mesh
    from uvtool.jobs.bake import shading_normals
    from uvtool.rays.cast import RayCaster

    notes = []
    L = read_mesh(prep["low"], with_uv=True, asset=True)
    H = read_mesh(prep["high"], asset=True)
    pixel, face, bary = texel_samples(L.UV, L.FUV, R)
    P = _interp(L.V[L.F], face, bary)
    N = _interp(shading_normals(L, notes, "LOW"), face, bary)
    n = N / np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-300)
    caster = RayCaster(H.V, H.F)
    near, _, _ = caster.nearest_both_ways(P, n, D)
    first, t, _ = caster.first_hits(P + D * n, -n, 2 * D)
    return pixel, near == first, np.where(first >= 0, D - t, np.nan)


def _best(runs, key):
    return min(r[key] for r in runs)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--markdown", action="store_true", help="(the output is markdown either way)")
    ap.add_argument("--json", default=None)
    ap.add_argument("--blender", default=os.environ.get("UVTOOL_BPY_PYTHON",
                                                        str(ROOT.parent / "bpyenv" / "bin" / "python")))
    ap.add_argument("--mesh", default=None, help="HIGH [default: <shared meshes>/closed/armadillo.obj]")
    ap.add_argument("--faces", type=int, default=5000, help="LOW's faces after simplification")
    ap.add_argument("--resolution", type=int, default=1024)
    ap.add_argument("--distance-fraction", type=float, default=0.02, help="D over LOW's bounding-box diagonal")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--high-normals", choices=["file", "none"], default="file",
                    help="HIGH with uvtool's smooth normals as vn (both tools alike), or without normals")
    ap.add_argument("--keep", default=None, help="keep the meshes and maps in this folder")
    a = ap.parse_args(argv)
    src = pathlib.Path(a.mesh) if a.mesh else SHARED_MESHES / "closed" / "armadillo.obj"
    if not src.exists():
        print(f"benchmarks/bake.py: {src} not found (no shared meshes): skipped", file=sys.stderr)
        return 0
    py = a.blender if a.blender and os.path.exists(a.blender) else None
    if py is None or subprocess.run([py, "-c", "import bpy"], capture_output=True).returncode:
        print(f"benchmarks/bake.py: no Python with bpy ({a.blender}): skipped", file=sys.stderr)
        return 0
    bl_version = subprocess.run([py, "-c", "import bpy; print(bpy.app.version_string)"], capture_output=True,
                                text=True).stdout.strip().splitlines()[-1]
    header = machine_header(["embreex", "fast_simplification"])
    work = a.keep or tempfile.mkdtemp(prefix="uvtool-bakebench-")
    os.makedirs(work, exist_ok=True)
    try:
        prep = prepare(str(src), work, a.faces, a.high_normals)
        R = a.resolution
        D = a.distance_fraction * prep["diagonal"]
        print(f"  HIGH {prep['high_faces']} faces, LOW {prep['low_faces']} faces, D = {D:.6g}", file=sys.stderr)
        uv_runs, bl_runs = [], []
        for k in range(a.rounds):
            out_u, out_b = os.path.join(work, f"uvtool-{k}"), os.path.join(work, f"blender-{k}")
            os.makedirs(out_b, exist_ok=True)
            shutil.rmtree(out_u, ignore_errors=True)
            uv_runs.append(run_uvtool(prep, out_u, R, D))
            bl_runs.append(run_blender(py, prep, out_b, R, D))
            print(f"  round {k + 1}: uvtool {uv_runs[-1]['wall']:.2f} s ({uv_runs[-1]['in_process']:.2f} in-process),"
                  f" Blender {bl_runs[-1]['wall']:.2f} s ({bl_runs[-1]['in_process']:.2f} bake call)",
                  file=sys.stderr)
        cmp = compare(os.path.join(work, "uvtool-0", "normal.png"), bl_runs[0]["png"], prep["UV"], prep["FUV"], R,
                      first_hit_rule(prep, R, D))
        load_end = "%.2f %.2f %.2f" % os.getloadavg()
    finally:
        if not a.keep:
            shutil.rmtree(work, ignore_errors=True)
    rep0, bl0 = uv_runs[0]["report"], bl_runs[0]["info"]
    u = {"wall": _best(uv_runs, "wall"), "in_process": _best(uv_runs, "in_process"),
         "bake_stage": _best(uv_runs, "bake_stage"), "cpu": _best(uv_runs, "cpu"),
         "rss_mb": max(r["rss_mb"] for r in uv_runs),
         "walls": [r["wall"] for r in uv_runs], "timings_best": {k: min(r["timings"][k] for r in uv_runs)
                                                                  for k in uv_runs[0]["timings"]}}
    b = {"wall": _best(bl_runs, "wall"), "in_process": _best(bl_runs, "in_process"),
         "script": _best(bl_runs, "script"), "cpu": _best(bl_runs, "cpu"), "rss_mb": max(r["rss_mb"] for r in bl_runs),
         "walls": [r["wall"] for r in bl_runs], "seconds_best": {k: min(r["seconds"][k] for r in bl_runs)
                                                                  for k in bl_runs[0]["seconds"]}}
    st = cmp["as_saved"]
    lines = ["#### Normal baking: uvtool bake against Blender Cycles (`benchmarks/bake.py`)", ""]
    lines += header + [
        f"- load average at the end: {load_end}",
        f"- Blender {bl_version} (bpy, {py}), Cycles on the CPU, {bl0['threads']} threads, 1 sample",
        f"- HIGH: {src.name} ({prep['high_vertices']} vertices, {prep['high_faces']} faces), "
        + ("with uvtool's smooth (area-weighted) vertex normals as vn" if a.high_normals == "file"
           else "without normals (each tool's own smooth normals)"),
        f"- LOW: simplified to {prep['simplified_faces']} faces (uvtool.atlas.coarse.simplify), `uvtool unwrap` "
        f"({prep['unwrap_seconds']:.1f} s; {prep['low_vertices']} vertices, {prep['low_faces']} faces, "
        f"{len(prep['UV'])} UVs), written with vn; Blender's corner normals of LOW are within "
        f"{bl0['low_corner_normals_vs_file']['max_degrees']:.2g} degrees of the file's (median "
        f"{bl0['low_corner_normals_vs_file']['median_degrees']:.2g})",
        f"- resolution {R}, D = {a.distance_fraction:g} x LOW's diagonal = {D:.6g} (uvtool --max-distance D "
        f"--dilate 0; Blender cage_extrusion D, max_ray_distance 2D, margin 0); uvtool ray backend "
        f"{rep0['ray_backend']}, {rep0['misses']} misses of {rep0['texels']} texels",
        f"- best of {a.rounds} interleaved rounds; whole-process walls uvtool "
        + ", ".join(f"{x:.2f}" for x in u["walls"]) + " s, Blender " + ", ".join(f"{x:.2f}" for x in b["walls"])
        + " s",
        ""]
    tu, sb = u["timings_best"], b["seconds_best"]
    lines += ["| tool | whole process s | in-process s | of which | CPU s (user + sys) | peak RSS MB "
              "| texels written |",
              "|---|---|---|---|---|---|---|",
              f"| uvtool bake | {u['wall']:.2f} | {u['in_process']:.2f} (report total) | read {tu['read']:.2f}, "
              f"bake {tu['bake']:.2f}, encode {tu['encode']:.2f}, write {tu['write']:.2f} | {u['cpu']:.2f} | "
              f"{u['rss_mb']:.0f} | "
              f"{cmp['uvtool_texels']} |",
              f"| Blender Cycles | {b['wall']:.2f} | {b['in_process']:.2f} (bake operator) | import "
              f"{sb['import']:.2f}, bake {sb['bake']:.2f}, save {sb['save']:.2f} (script {b['script']:.2f}) | "
              f"{b['cpu']:.2f} | {b['rss_mb']:.0f} | {cmp['blender_texels']} |",
              f"| ratio uvtool / Blender | {u['wall'] / b['wall']:.2f} | {u['in_process'] / b['in_process']:.2f} "
              f"| bake stage / bake operator {u['bake_stage'] / b['in_process']:.2f}; report total / script "
              f"{u['in_process'] / b['script']:.2f} | {u['cpu'] / b['cpu']:.2f} | {u['rss_mb'] / b['rss_mb']:.2f} "
              "| |", ""]
    lines += [f"Angle between the maps, degrees, over the texels both cover ({cmp['both']}; uvtool only "
              f"{cmp['uvtool_only']}, Blender only {cmp['blender_only']}):", "",
              "| Blender's map | texels | median | mean | 90th pct | 99th pct | max |", "|---|---|---|---|---|---|---|"]
    for key, label in [("as_saved", "as saved (row 0 = top, +Y = bitangent)"), ("green_negated", "green negated"),
                       ("rows_flipped", "rows flipped"),
                       ("same_rule", "as saved, where both rules hit the same face of HIGH"),
                       ("rule_differs_stats", "as saved, where Blender's first hit from p + D n is another face")]:
        s = cmp.get(key)
        if s is None:
            continue
        if not s["texels"]:
            lines.append(f"| {label} | 0 | - | - | - | - | - |")
            continue
        lines.append(f"| {label} | {s['texels']} | {s['median']:.3f} | {s['mean']:.3f} | {s['p90']:.3f} | "
                     f"{s['p99']:.3f} | {s['max']:.1f} |")
    if "rule_differs" in cmp:
        o = cmp["rule_differs_blender_offset"]
        lines += ["", f"The hit rules differ at {cmp['rule_differs']} compared texels "
                  f"({100 * cmp['rule_differs'] / max(cmp['both'], 1):.2f}%): uvtool takes the hit of HIGH nearest "
                  "to LOW's point p along n (within D either way), Blender the first hit of the ray from p + D n "
                  "inwards, which there meets another face of HIGH"
                  + (f" (at {o[0]:.3g} to {o[2]:.3g}, median {o[1]:.3g}, along n from p)" if o else "")
                  + "; both rules cast with uvtool's ray caster, not timed."]
    ok_angle = st["median"] < 2.0
    ok_wall, ok_in = u["wall"] <= b["wall"], u["in_process"] <= b["in_process"]
    lines += ["", "##### Targets", "",
              f"- median angle under 2 degrees: {'met' if ok_angle else 'NOT met'} ({st['median']:.3f} degrees; "
              f"mean {st['mean']:.3f}, 99th percentile {st['p99']:.3f}); Blender's PNG used as saved (no row flip, "
              "green as is)",
              f"- uvtool's time at most Blender's, whole process: {'met' if ok_wall else 'NOT met'} "
              f"({u['wall']:.2f} s vs {b['wall']:.2f} s, ratio {u['wall'] / b['wall']:.2f})",
              f"- uvtool's time at most Blender's, in-process (report total vs bake operator): "
              f"{'met' if ok_in else 'NOT met'} ({u['in_process']:.2f} s vs {b['in_process']:.2f} s, ratio "
              f"{u['in_process'] / b['in_process']:.2f})"]
    print("\n".join(lines))
    if a.json:
        prep.pop("UV")
        prep.pop("FUV")
        with open(a.json, "w") as f:
            json.dump({"mesh": str(src), "resolution": R, "max_distance": D, "blender": bl_version,
                       "versions": {"embreex": module_version("embreex"),
                                    "fast_simplification": module_version("fast_simplification")},
                       "prepare": prep, "uvtool": u, "blender_runs": b, "compare": cmp,
                       "uvtool_report": rep0, "blender_info": bl0,
                       "targets": {"median_under_2_degrees": ok_angle, "whole_process": ok_wall,
                                   "in_process": ok_in}}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
