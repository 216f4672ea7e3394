"""Handle-based deformation under large rotations: lengths and dihedral angles kept or not.

Cases (meshes from ``../shared/meshes/deform``, or ``$UVTOOL_SHARED_MESHES/deform``; the
Botsch and Sorkine 2008 survey's test cases, ``NAME.off`` with ``NAME.sel`` / ``NAME.def``):

* ``bar``: the survey's bar (6,084 V), the handle end twisted by 135 degrees about the bar;
* ``cylinder``: the survey's cylinder (4,802 V), the top bent by 120 degrees;
* ``cactus``: the cactus (5,261 V), its top bent by 70 degrees;
* ``bar360``: a synthetic square bar (`uvtool.synthetic.bar(60, 6, length=1, width=0.1)`,
  1,466 V, along x), the first 5% fixed and the last 5% turned by 360 degrees about its axis
  (a JSON handle file written to the work folder). At the full transform every handle vertex
  is back at rest: a method that only sees target positions (the linear ones) returns the
  rest shape, with perfect metrics and no twist at all; ``mid rot`` shows it.

For every case and method of `uvtool.deform.registry.DEFORM_METHODS` (or ``--methods``):
``setup s`` (the constructor: factorizations, for ``arap`` / ``shells`` also the
gradient-editing start) and ``solve s`` (``model.solve(T, fraction=1)``), timed together by
`common.timed` (best of 3 when under 1 s, else a single run); ``residual`` = max
``|X[ids] - T|`` over the constrained vertices / the rest bounding-box diagonal (``!`` when
over 1e-8); the measures of `uvtool.metrics.deformation.deformation_metrics` against the rest
shape: ``edge mean`` / ``edge p99`` (relative ``|l - l0| / l0``), ``dih mean`` / ``dih p99``
(absolute dihedral change in degrees), ``area mean`` (relative), ``vol`` (volume ratio; the
survey bar is open at one end, so its "volume" is the divergence-theorem value of an open
surface); ``mid rot``: the rotation angle in degrees of the middle cross-section (the rest
vertices within 3% of the way half way from the fixed region's centroid to the handle's,
best-fit rotation by Kabsch), a reference for how far the handle's rotation reached (about
half the handle's angle when it spreads evenly; in [0, 180], so 180 for the middle of a
360-degree twist); ``iters``: ARAP local/global iterations (``*``: stopped at the cap, not
by the energy tolerance) and, for ``shells``, ``ARAP + Gauss-Newton`` iterations (``*``:
the minimizer did not report convergence).

``--renders``: for each case a strip ``docs/deform/<case>.png`` (``--render-dir``): the rest
shape, then each method's result, tiles ``--tile`` pixels wide with a caption (the method and
its edge p99 / dihedral p99), the checkerboard through the UVs of the rest mesh unwrapped by
`uvtool.jobs.unwrap.unwrap_file` (which keeps the vertex order, so they fit every result; closed
meshes get an atlas, whose chart seams show as breaks in the checker). Each row of a strip
has one camera for all tiles (the union of their bounding boxes is framed, so sizes compare).
The bars have a second row, a cut-away: only the faces past the middle, seen along the axis
from the fixed end, so the nearest outline is the middle cross-section (where a twist
collapses or folds). Views per case in `RENDER_VIEW` (``--view`` / ``--up`` replace the first
row's).

Usage::

    python benchmarks/deform.py [--only bar,bar360] [--methods arap,shells] [--json FILE]
                                [--renders [--render-dir docs/deform] [--tile 220]]
                                [--arap-iterations N] [--workdir DIR]

``--arap-iterations``: the cap of the ``arap`` method (default: its own, 100); ``shells`` keeps
its own ARAP start.
"""

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import ROOT, SHARED_MESHES, load_average, machine_header, pick, seconds, table, timed  # noqa: E402

DEFORM = SHARED_MESHES / "deform"
#: case -> (description, mesh file in DEFORM or None for the synthetic bar, handle angle in degrees)
CASES = {
    "bar": ("survey bar, 135-degree twist", "bar.off", 135.0),
    "cylinder": ("survey cylinder, 120-degree bend", "cylinder.off", 120.0),
    "cactus": ("cactus, 70-degree bend", "cactus.off", 70.0),
    "bar360": ("synthetic square bar, 360-degree twist", None, 360.0),
}
BAR360 = {"n_length": 60, "n_side": 6, "length": 1.0, "width": 0.1}
BAR360_HANDLES = {
    "fixed": [{"halfspace": {"point": [0.05, 0, 0], "normal": [-1, 0, 0]}}],
    "handles": [{"select": {"halfspace": {"point": [0.95, 0, 0], "normal": [1, 0, 0]}},
                 "transform": {"rotate": {"axis": [1, 0, 0], "angle": 360, "center": [0, 0, 0]}}}],
}
RESIDUAL_LIMIT = 1e-8
#: per case the rows of a render tile: (view (azimuth, elevation), up axis, cut), chosen by
#: looking at the images; ``cut``: only the half past the middle, seen along the axis from the
#: fixed end, so the near outline is the middle cross-section (a twist's collapse shows there)
RENDER_VIEW = {
    "bar": [((70.0, 20.0), "y", False), ((180.0, 0.0), "y", True)],
    "cylinder": [((20.0, 10.0), "z", False)],
    "cactus": [((70.0, 10.0), "z", False)],
    "bar360": [((20.0, 25.0), "y", False), ((-90.0, 0.0), "y", True)],
}


def log(*a):
    print(*a, file=sys.stderr, flush=True)


# ---------------------------------------------------------------- cases

def load_case(case, workdir):
    """dict with V, F, the handles, the mesh and handle paths of a case (None if missing)."""
    from uvtool.jobs.deform import read_handles
    from uvtool.io import read_mesh, write_obj

    _, fname, _ = CASES[case]
    if fname is None:
        from uvtool.synthetic import bar

        V, F, _ = bar(BAR360["n_length"], BAR360["n_side"], length=BAR360["length"], width=BAR360["width"])
        mesh_path = os.path.join(workdir, "bar360.obj")
        handles_path = os.path.join(workdir, "bar360.json")
        write_obj(mesh_path, V, F)
        with open(handles_path, "w") as f:
            json.dump(BAR360_HANDLES, f, indent=1)
    else:
        mesh_path = DEFORM / fname
        handles_path = mesh_path.with_suffix(".sel")
        if not (mesh_path.is_file() and handles_path.is_file()):
            return None
    m = read_mesh(mesh_path)
    V, F = np.asarray(m.V, dtype=np.float64), np.asarray(m.F, dtype=np.int64)
    h = read_handles(handles_path, V)
    return {"V": V, "F": F, "handles": h, "mesh_path": str(mesh_path), "handles_path": str(handles_path)}


def axis_parameter(V, h):
    """Per rest vertex its place along the way from the fixed vertices' centroid (0) to the
    handle vertices' centroid (1), projected on that line."""
    a, b = V[h.fixed].mean(axis=0), V[h.handle_ids].mean(axis=0)
    d = b - a
    return (V - a) @ d / (d @ d)


def middle_section(V, h, half_width=0.03):
    """Rest vertices of the middle cross-section: `axis_parameter` within `half_width` of 0.5."""
    return np.flatnonzero(np.abs(axis_parameter(V, h) - 0.5) <= half_width)


def rotation_angle(P, Q):
    """Angle in degrees of the best rotation taking the points P to Q (Kabsch, centred)."""
    P = P - P.mean(axis=0)
    Q = Q - Q.mean(axis=0)
    U, _, Vt = np.linalg.svd(P.T @ Q)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))))


#: rows that run a registered method with other options: label -> (method, options)
VARIANTS = {"arap-plain": ("arap", {"smoothness": 0.0})}


def run_method(case, data, name, options=None):
    """One method (or a `VARIANTS` label) on one case: timings, residual, metrics, iterations
    and the result X."""
    from uvtool.deform.registry import DEFORM_METHODS
    from uvtool.metrics.deformation import deformation_metrics

    label = name
    name, extra = VARIANTS.get(name, (name, {}))
    options = {**extra, **(options or {})}
    V, F, h = data["V"], data["F"], data["handles"]
    ids = h.constrained()
    T = h.targets(V, 1.0)

    def once():
        t0 = time.perf_counter()
        model = DEFORM_METHODS[name](V, F, ids, weight=h.weight, handles=h, **(options or {}))
        t1 = time.perf_counter()
        X, info = model.solve(T, fraction=1.0)
        return t1 - t0, time.perf_counter() - t1, X, info, model

    total, (setup, solve, X, info, model), runs = timed(once, repeats=3, repeat_under=1.0)
    finite = bool(np.isfinite(X).all())
    bb = float(np.linalg.norm(np.ptp(V, axis=0))) or 1.0
    rec = {"case": case, "method": label, "vertices": int(len(V)), "faces": int(len(F)),
           "constrained": int(len(ids)), "seconds": total, "setup_s": setup, "solve_s": solve, "runs": runs,
           "finite": finite}
    if not finite:
        log(f"  !! {case} {name}: non-finite coordinates")
        rec.update({"residual": float("nan"), "metrics": None, "mid_rotation_deg": float("nan")})
        return rec, X
    rec["residual"] = float(np.abs(X[ids] - T).max() / bb)
    rec["metrics"] = deformation_metrics(V, X, F)
    mid = data["mid"]
    rec["mid_rotation_deg"] = rotation_angle(V[mid], X[mid]) if len(mid) >= 3 else float("nan")
    arap = model if "arap" in info and not hasattr(model, "arap") else getattr(model, "arap", None)
    if arap is not None:  # the ARAP iteration cap in effect (shells: its own ARAP start)
        rec["arap_cap"] = int(arap.iterations)
    for key in ("arap", "shell"):
        if key in info:
            rec[key] = {k: (bool(v) if k == "converged" else int(v) if k == "iterations" else float(v))
                        for k, v in info[key].items()}
    if rec["residual"] > RESIDUAL_LIMIT:
        log(f"  !! {case} {name}: handle residual {rec['residual']:.2e} > {RESIDUAL_LIMIT:g}")
    return rec, X


def iterations_cell(rec):
    parts = []
    if "arap" in rec:
        it = rec["arap"]["iterations"]
        parts.append(f"{it}{'*' if it >= rec.get('arap_cap', it + 1) else ''}")
    if "shell" in rec:
        parts.append(f"{rec['shell']['iterations']}{'' if rec['shell'].get('converged', True) else '*'}")
    return " + ".join(parts) if parts else "-"


def arap_cap(arap_iterations=None):
    """The ARAP iteration cap in effect (the `Arap` default unless given)."""
    import inspect

    from uvtool.deform.methods import Arap

    return arap_iterations or inspect.signature(Arap).parameters["iterations"].default


def results_table(records):
    headers = ["case", "method", "setup s", "solve s", "residual", "edge mean", "edge p99", "dih mean",
               "dih p99", "area mean", "vol", "mid rot", "iters"]
    rows = []
    for r in records:
        m = r["metrics"]
        res = "nan" if not np.isfinite(r["residual"]) else f"{r['residual']:.1e}" + (
            " !" if r["residual"] > RESIDUAL_LIMIT else "")
        if m is None:
            cells = ["nan"] * 6
        else:
            cells = [f"{m['edge_length_change_mean']:.4f}", f"{m['edge_length_change_p99']:.4f}",
                     f"{m['dihedral_change_mean_deg']:.2f}", f"{m['dihedral_change_p99_deg']:.2f}",
                     f"{m['area_change_mean']:.4f}",
                     "-" if m["volume_ratio"] is None else f"{m['volume_ratio']:.3f}"]
        rows.append([r["case"], r["method"], seconds(r["setup_s"]), seconds(r["solve_s"]), res, *cells,
                     "nan" if not np.isfinite(r["mid_rotation_deg"]) else f"{r['mid_rotation_deg']:.1f}",
                     iterations_cell(r)])
    return table(headers, rows)


# ---------------------------------------------------------------- renders

def rest_uvs(data, workdir, case):
    """(UV, FUV) of the rest mesh unwrapped by `unwrap_file` (vertex order kept: checked)."""
    from uvtool.io import read_mesh
    from uvtool.jobs.unwrap import unwrap_file

    out = os.path.join(workdir, f"{case}-uv.obj")
    if not os.path.isfile(out):  # a --workdir keeps it for the next run
        unwrap_file(data["mesh_path"], out)
    m = read_mesh(out, with_uv=True)
    if m.V.shape != data["V"].shape or not np.allclose(m.V, data["V"]) or not np.array_equal(m.F, data["F"]):
        raise RuntimeError(f"unwrap_file changed the vertices or faces of {data['mesh_path']}")
    return m.UV, m.FUV


def checker_squares(V, F, UV, FUV, per_diagonal=30.0):
    """Checker squares per UV unit so a square is about 1/`per_diagonal` of the bounding-box diagonal."""
    a3 = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()
    e1, e2 = UV[FUV[:, 1]] - UV[FUV[:, 0]], UV[FUV[:, 2]] - UV[FUV[:, 0]]
    a2 = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()
    diag = float(np.linalg.norm(np.ptp(V, axis=0)))
    side = diag / per_diagonal  # wanted square side in 3D
    return float(np.sqrt(a3 / a2) / side) if a2 > 0 and side > 0 else 16.0


def beyond_middle(V, F, h):
    """Faces whose rest vertices all lie past the middle (from the fixed region towards the handle)."""
    return (axis_parameter(V, h)[F] >= 0.5).all(axis=1)


def render_row(meshes, F, UV, FUV, view, up, checker, width, height):
    """One view of every mesh (list of V) with one camera; rows empty in all are cropped."""
    from uvtool.render.scene import render_mesh

    used = np.unique(F)
    allV = np.concatenate([V[used] for V in meshes])
    lo, hi = allV.min(axis=0), allV.max(axis=0)
    # the corners of the union box as unused vertices: every tile frames the same box
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    imgs = [render_mesh(np.vstack([V, corners]), F, UV, FUV, width, height, views=[view], checker=checker,
                        aa=2, up=up, margin=0.04)[0] for V in meshes]
    rows = np.flatnonzero(np.any([np.any(im < 0.99, axis=(1, 2)) for im in imgs], axis=0))
    r0, r1 = (max(rows[0] - 5, 0), min(rows[-1] + 6, height)) if len(rows) else (0, height)
    return [im[r0:r1] for im in imgs]


def render_strip(meshes, F, UV, FUV, rows, checker, h, tile=220, caption_h=36):
    """Tiles `tile` pixels wide side by side, a two-line caption under each.

    `meshes`: list of ((line 1, line 2), V) sharing the faces F and the UVs (UV, FUV).
    `rows`: list of (view, up, cut): every tile stacks one render per row, each row with one
    camera for all tiles; ``cut`` renders only the faces past the middle (`beyond_middle`),
    ``tile`` x 0.7 ``tile`` pixels, for a view along the axis onto the middle cross-section.
    """
    from uvtool.render.draw import draw_text

    columns = [[] for _ in meshes]
    for k, (view, up, cut) in enumerate(rows):
        if cut:
            keep = beyond_middle(meshes[0][1], F, h)
            Fr, FUVr, height = F[keep], FUV[keep], int(0.7 * tile)
        else:
            Fr, FUVr, height = F, FUV, tile
        imgs = render_row([V for _, V in meshes], Fr, UV, FUVr, view, up, checker, tile, height)
        for col, im in zip(columns, imgs):
            if k:
                im[:1] = 0.85  # thin line between the rows
            col.append(im)
    tiles = []
    for (caption, _), col in zip(meshes, columns):
        band = np.ones((caption_h, tile, 3))
        draw_text(band, caption[0], (tile / 2, caption_h * 0.28), 14, anchor="mm")
        draw_text(band, caption[1], (tile / 2, caption_h * 0.74), 12, color=(0.25, 0.25, 0.25), anchor="mm")
        img = np.concatenate(col + [band], axis=0)
        img[:, -1] = 0.75  # thin separator
        tiles.append(img)
    return np.concatenate(tiles, axis=1)


def render_case(case, data, results, outdir, workdir, tile, view=None, up=None):
    from uvtool.io.image import write_image

    V, F = data["V"], data["F"]
    UV, FUV = rest_uvs(data, workdir, case)
    rows = list(RENDER_VIEW.get(case, [((35.0, 25.0), "y", False)]))
    if view or up:
        v0, u0, c0 = rows[0]
        rows[0] = (view or v0, up or u0, c0)
    checker = checker_squares(V, F, UV, FUV)
    meshes = [(("rest", CASES[case][0].split(",")[1].strip()), V)]
    for rec, X in results:
        if not np.isfinite(X).all():
            log(f"{case} {rec['method']}: non-finite, not rendered")
            continue
        m = rec["metrics"]
        meshes.append(((rec["method"], f"edge p99 {m['edge_length_change_p99']:.3f} / "
                                       f"dih p99 {m['dihedral_change_p99_deg']:.1f}\u00b0"), X))
    strip = render_strip(meshes, F, UV, FUV, rows, checker, data["handles"], tile=tile)
    path = os.path.join(outdir, f"{case}.png")
    write_image(path, strip)
    log(f"wrote {path} ({os.path.getsize(path) // 1024} KB; views "
        + ", ".join(f"{v[0]:g},{v[1]:g} up {u}{' (cut)' if c else ''}" for v, u, c in rows)
        + f"; checker {checker:.1f}/UV unit)")
    return path


# ---------------------------------------------------------------- main

# ---------------------------------------------------------------- speed on a large mesh

#: the speed case: the cactus, subdivided (each triangle into 4) this many times
SPEED_SUBDIVISIONS = 2


def speed_case():
    """The cactus with its 70-degree bend, subdivided `SPEED_SUBDIVISIONS` times by
    `trimesh.remesh.subdivide` (a new vertex takes the survey status of its edge when both
    ends share it, else it is free)."""
    import trimesh

    from uvtool.deform.handles import Handles
    from uvtool.jobs.deform import read_handles
    from uvtool.io import read_mesh

    path = DEFORM / CASES["cactus"][1]
    m = read_mesh(path)
    V, F = np.asarray(m.V, dtype=np.float64), np.asarray(m.F, dtype=np.int64)
    h = read_handles(path.with_suffix(".sel"), V)
    status = np.ones(len(V), dtype=np.int64)
    status[h.fixed], status[h.handle_ids] = 0, 2
    for _ in range(SPEED_SUBDIVISIONS):
        # a midpoint gets the mean status of its edge's ends: 0 or 2 only when both ends agree
        V, F, attr = trimesh.remesh.subdivide(V, F, vertex_attributes={"status": status.astype(np.float64)})
        V, F, status = np.asarray(V), np.asarray(F, dtype=np.int64), np.rint(attr["status"]).astype(np.int64)
    hs = Handles(fixed=np.flatnonzero(status == 0), groups=[(np.flatnonzero(status == 2), h.groups[0][1])],
                 source=h.source)
    return V, F, hs


def speed_table():
    """Factorization time and time per frame / iteration of every method on `speed_case`,
    next to libigl's ARAP (``arap_precomputation``, ``arap_solve``) in the same run."""
    from uvtool.deform.methods import Arap, Shells
    from uvtool.deform.registry import DEFORM_METHODS
    from uvtool.energies.shell import minimize_shell

    V, F, h = speed_case()
    ids, T = h.constrained(), h.targets(V, 1.0)
    log(f"speed: cactus x{SPEED_SUBDIVISIONS}: {len(V)} V, {len(F)} F, {len(ids)} constrained")
    rows = []
    start = None
    for name in DEFORM_METHODS:
        if name in ("arap", "shells"):
            continue
        setup, model, _ = timed(lambda: DEFORM_METHODS[name](V, F, ids, handles=h), repeats=3)
        frame, (X, _), _ = timed(lambda: model.solve(T), repeats=3)
        if name == "gradient":
            start = X
        rows.append([name, seconds(setup), seconds(frame), "per frame", "-", "-"])

    def per_iteration(run, k=10):
        """(time of 1 iteration, time per further iteration): runs of 1 and 1 + k iterations."""
        t1, _, _ = timed(lambda: run(1), repeats=3)
        tk, _, _ = timed(lambda: run(1 + k), repeats=3)
        return t1, (tk - t1) / k

    igl_it = None
    try:
        import igl
    except ImportError:
        igl = None
    if igl is not None:
        Fi, idsi = F.astype(np.int32), ids.astype(np.int32)

        def igl_setup():
            data = igl.ARAPData()
            data.energy = igl.ARAP_ENERGY_TYPE_SPOKES
            igl.arap_precomputation(V, Fi, 3, idsi, data)
            return data

        isetup, data, _ = timed(igl_setup, repeats=3)

        def igl_run(k):
            data.max_iter = k
            return igl.arap_solve(T, data, start.copy())

        _, igl_it = per_iteration(igl_run)
    for label, smooth in (("arap", 1e-3), ("arap (smoothness 0)", 0.0)):
        setup, model, _ = timed(lambda: Arap(V, F, ids, smoothness=smooth), repeats=3)

        def run(k):
            model.iterations, model.tol = k, 0.0
            return model.solve(T, init=start)

        _, it = per_iteration(run)
        rows.append([label, seconds(setup), seconds(it), "per iteration", "-",
                     f"{it / igl_it:.2f}" if igl_it else "-"])
    if igl is not None:
        rows.append(["libigl arap (spokes)", seconds(isetup), seconds(igl_it), "per iteration", "-", "1.00"])
    shells = Shells(V, F, ids, handles=h)
    arap_shape, _ = Arap(V, F, ids, iterations=20).solve(T, init=start)
    u = shells.unit
    gn = lambda k: minimize_shell(arap_shape / u, shells.topo, shells.tg, fixed=shells.fixed, iterations=k,
                                  tol=0.0)
    t1, _, _ = timed(lambda: gn(1), repeats=1)
    t3, _, _ = timed(lambda: gn(3), repeats=1)
    rows.append(["shells (Gauss-Newton)", "-", seconds((t3 - t1) / 2), "per iteration",
                 "assembly + factorization each iteration", "-"])
    head = (f"Mesh: `cactus.off` subdivided {SPEED_SUBDIVISIONS} times ({len(V):,} vertices, {len(F):,} faces, "
            f"{len(ids):,} constrained), the survey's 70-degree bend, hard constraints. Times: best of 3; "
            "per iteration = (time of 11 iterations - time of 1) / 10 from the gradient-editing shape.\n\n")
    return head + table(["method", "setup s (factorization)", "time s", "of", "note", "ratio to libigl"], rows)


def main():
    from uvtool.deform.registry import DEFORM_METHODS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help=f"comma-separated cases ({', '.join(CASES)})")
    ap.add_argument("--methods", help="comma-separated methods (default: all registered)")
    ap.add_argument("--json", help="write all results as JSON")
    ap.add_argument("--renders", action="store_true", help="also write one render strip per case")
    ap.add_argument("--render-dir", default="docs/deform")
    ap.add_argument("--tile", type=int, default=220, help="tile size of the renders in pixels")
    ap.add_argument("--view", help="AZIMUTH,ELEVATION of the renders (default: per case)")
    ap.add_argument("--up", choices=("y", "z"), help="up axis of the renders (default: per case)")
    ap.add_argument("--arap-iterations", type=int, help="iteration cap of the arap method (default: the "
                    "method's; shells' own ARAP start keeps its default)")
    ap.add_argument("--speed", action="store_true", help="also time every method on the subdivided cactus "
                    "(about 90k vertices) next to libigl's ARAP")
    ap.add_argument("--speed-only", action="store_true", help="only the speed table")
    ap.add_argument("--workdir", default=None, help="folder for the synthetic bar and the unwrapped meshes "
                                                     "(default: a new temporary folder)")
    args = ap.parse_args()
    default = [m for n in DEFORM_METHODS for m in [n] + [v for v in VARIANTS if VARIANTS[v][0] == n]]
    methods = pick(args.methods, default, "method")
    cases = pick(args.only, list(CASES), "case")
    if not DEFORM.is_dir():
        skipped = [c for c in cases if CASES[c][1] is not None]
        cases = [c for c in cases if CASES[c][1] is None]
        if skipped:
            print(f"no deformation meshes at {DEFORM} (set UVTOOL_SHARED_MESHES): "
                  f"{', '.join(skipped)} skipped")
        if not cases:
            return 0
    view = tuple(float(x) for x in args.view.split(",")) if args.view else None
    if args.workdir:
        os.makedirs(args.workdir, exist_ok=True)
    work = args.workdir or tempfile.mkdtemp(prefix="deformbench-")
    outdir = args.render_dir if os.path.isabs(args.render_dir) else str(ROOT / args.render_dir)

    t_start = time.perf_counter()
    print("# Handle-based deformation under large rotations\n")
    print("\n".join(machine_header()))
    print(f"- command: `python benchmarks/deform.py {' '.join(sys.argv[1:])}`")
    print(f"- meshes: {DEFORM} (bar360: `uvtool.synthetic.bar` {BAR360})")
    options = {"arap": {"iterations": args.arap_iterations}} if args.arap_iterations else {}
    print(f"- methods: {', '.join(methods)} (hard constraints, one solve at the full transform; options "
          f"{options or 'default'}; ARAP iteration cap {arap_cap(args.arap_iterations)})\n")
    records, renders = [], []
    if args.speed_only:
        cases = []
    for case in cases:
        data = load_case(case, work)
        if data is None:
            log(f"{case}: {CASES[case][1]} or its .sel/.def missing in {DEFORM}, skipped")
            continue
        data["mid"] = middle_section(data["V"], data["handles"])
        log(f"{case}: {len(data['V'])} V, {len(data['F'])} F, {len(data['handles'].fixed)} fixed, "
            f"{len(data['handles'].handle_ids)} handle vertices, {len(data['mid'])} in the middle section")
        results = []
        for name in methods:
            t0 = time.perf_counter()
            rec, X = run_method(case, data, name, options.get(VARIANTS.get(name, (name,))[0]))
            log(f"  {name}: {time.perf_counter() - t0:.1f} s")
            records.append(rec)
            results.append((rec, X))
        if args.renders:
            os.makedirs(outdir, exist_ok=True)
            renders.append(render_case(case, data, results, outdir, work, args.tile, view, args.up))
    if records:
        print(results_table(records))
        print()
    if args.speed or args.speed_only:
        print("## Speed\n")
        print(speed_table())
        print()
    total = time.perf_counter() - t_start
    print(f"- total time: {total:.0f} s; load average at end (1/5/15 min): {load_average()}")
    if renders:
        print("- renders: " + ", ".join(os.path.relpath(p, ROOT) if p.startswith(str(ROOT)) else p
                                        for p in renders))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"methods": methods, "cases": {c: CASES[c] for c in cases}, "bar360": BAR360,
                       "total_s": total, "results": records}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
