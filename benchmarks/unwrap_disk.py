"""Disk unwrapping: every uvtool method on real disks, against libigl.

Meshes: each mesh in ``../shared/meshes/disk`` (or ``$UVTOOL_SHARED_MESHES/disk``,
or ``--mesh-dir``) that, after `uvtool.io.read_mesh` + `uvtool.io.clean_mesh`
and a consistent orientation, has exactly one boundary loop
(`uvtool.topology.boundary_loops`) and passes `check_disk`; the others are
listed as skipped. Plus one large disk of at least 200k faces: ``mountain.obj``
subdivided once with `trimesh.remesh.subdivide` (101,761 vertices, 202,248
faces), or ``uvtool.synthetic.bumpy_disk(rings=185)`` (205k faces) when the
shared folder is absent.

Per mesh:

1. every method of `uvtool.param.METHODS` (defaults, ``METHODS[name](V, F)``):
   time and `uvtool.metrics.distortion_metrics` of the raw map;
2. harmonic and LSCM against libigl (``igl.harmonic`` with ``boundary_loop`` and
   ``map_vertices_to_circle`` inside the timing; ``igl.lscm`` with our two pins),
   and against the factorization + solve of the method's own linear system
   alone (the matrix is built and sliced outside the timing, then
   ``SPDSolver(A_free)`` and one ``solve`` are timed: for harmonic the interior
   block of the cotangent stiffness with 2 right-hand sides, for LSCM the
   complex Hermitian conformal energy matrix without its 2 pinned vertices), plus a breakdown of
   where the method's time goes;
3. SLIM: libigl's ``slim_precompute`` + 10 ``slim_solve`` iterations from our
   starting map UV0 (Tutte on the circle scaled to the surface area, as in
   `uvtool.param.slim`), its symmetric Dirichlet energy E10 measured with our
   definition (area-weighted mean of s1^2 + s2^2 + s1^-2 + s2^-2 on the raw map),
   and the time our `slim` (``init=UV0, tol=0``, block and exact solves) takes
   to first reach an energy <= E10.

How "time to reach" is measured without touching uvtool: with ``tol=0`` the
iterates of ``slim(iterations=k)`` are exactly the first k iterates of any longer
run. So a first run (15 iterations, then 40 if E10 is not reached) gives the
energy after every iteration (``info["energy"]``) and the first k with energy <=
E10; a second run with ``iterations=k`` is then timed (its final energy is
checked against the first run's), and where libigl's 10 iterations take under
10 s, that run and libigl's are timed again one after the other (7 rounds under
0.3 s, else 3; best of each, libigl's best over both modes). Both our time and
libigl's start from the given UV0 and include all setup; computing UV0 (Tutte)
is listed separately.

Timing: best of 7 for runs under 0.3 s, of 3 under 1 s, a single run otherwise
(both sides), except the harmonic / LSCM comparison of step 2: ours, libigl and
the own system are run one after the other, 9 rounds on meshes under 100k faces
and 3 above, best of each
(single runs of the 2-3 s large-mesh solves varied by +-30% from run to run,
and timing them minutes apart let the machine's speed drift into the ratios).
The "every method" table keeps its own (step 1) times.

Usage: ``python benchmarks/unwrap_disk.py [--mesh-dir DIR] [--only NAME,...] [--no-large]``
"""

import argparse
import pathlib
import sys
import time
import traceback

import numpy as np

from common import (SHARED_MESHES, fmt, free_block, interleaved, load_average, load_disk, machine_header, ratio, seconds,
                    subdivided_mountain, table, timed)

from uvtool.io import MESH_READERS
from uvtool.geometry import jacobians, local_gradients, singular_values_2x2
from uvtool.metrics.distortion import distortion_metrics
from uvtool.operators import cotangent_stiffness
from uvtool.geometry.measures import signed_doublearea_2d
from uvtool.param import METHODS
from uvtool.operators.cotangent import cotangent_triplets
from uvtool.param.boundary import map_boundary
from uvtool.param.conformal import conformal_energy_matrix, conformal_triplets, default_pins
from uvtool.param.slim import slim, symmetric_dirichlet
from uvtool.param.tutte import tutte
from uvtool.solvers import FixedSolver, SPDSolver
from uvtool.topology import boundary_loops

MESH_EXTS = set(MESH_READERS)
REPEAT_UNDER = 1.0  # best of 3 below this many seconds, single run above
SHORT = 0.3  # best of 7 below this many seconds: the small meshes' runs vary by +-40% otherwise
SLIM_ITERS = (15, 40)  # trajectory runs for "time to reach"
ROUNDS = 3  # interleaved rounds (ours, libigl, own system) for harmonic and LSCM
SHORT_ROUNDS = 9  # the same on meshes under SHORT_FACES faces, whose solves take milliseconds
SHORT_FACES = 100_000
SLIM_INTERLEAVE_UNDER = 10.0  # SLIM comparisons whose libigl run is shorter are re-timed interleaved


def t1(fn):
    """Best of 7 if the first run is under SHORT, of 3 if under a second, else one run: (seconds, result)."""
    t, r, _ = timed(fn, repeats=1)
    if t < REPEAT_UNDER:
        t2, r, _ = timed(fn, repeats=6 if t < SHORT else 2)
        t = min(t, t2)
    return t, r


# ---------------------------------------------------------------- meshes

def collect_meshes(mesh_dir, only, large):
    meshes, skipped = [], []
    if mesh_dir.is_dir():
        for p in sorted(mesh_dir.iterdir()):
            if p.suffix.lower() not in MESH_EXTS:
                continue
            if only and p.stem not in only:
                continue
            try:
                V, F = load_disk(p)
            except Exception as exc:  # noqa: BLE001 - report and skip any unusable mesh
                skipped.append((p.name, str(exc)))
                continue
            meshes.append((p.stem, V, F))
    else:
        skipped.append((str(mesh_dir), "folder absent: no shared disk meshes"))
    if large:
        mountain = mesh_dir / "mountain.obj"
        if mountain.exists():
            meshes.append(("mountain-sub1",) + subdivided_mountain(mountain))
            large_desc = "mountain-sub1 = disk/mountain.obj subdivided once by trimesh.remesh.subdivide"
        else:
            from uvtool.synthetic import bumpy_disk

            V, F = bumpy_disk(rings=185)
            meshes.append(("bumpy-disk-185", V, F))
            large_desc = "bumpy-disk-185 = uvtool.synthetic.bumpy_disk(rings=185)"
    else:
        large_desc = None
    return meshes, skipped, large_desc


# ---------------------------------------------------------------- energies

class Energy:
    """Our symmetric Dirichlet energy of a map of (V, F) (what SLIM minimizes)."""

    def __init__(self, V, F):
        self.F = F
        self.G, self.A = local_gradients(V, F)

    def __call__(self, UV):
        s1, s2 = singular_values_2x2(jacobians(self.G, np.ascontiguousarray(UV[:, :2]), self.F))
        return symmetric_dirichlet(s1, s2, self.A)


def slim_start(V, F, A):
    """UV0 exactly as uvtool.param.slim builds it: Tutte on the circle, scaled to the surface area."""
    UV = tutte(V, F)
    UV *= np.sqrt(A.sum() / (0.5 * signed_doublearea_2d(UV, F).sum()))
    return UV


# ---------------------------------------------------------------- libigl

def igl_harmonic(V, F):
    import igl

    bnd = igl.boundary_loop(F)
    bc = igl.map_vertices_to_circle(np.asfortranarray(V), bnd.astype(np.int32))
    return igl.harmonic(V, F, bnd, bc, 1)


def igl_lscm(V, F, pins, pin_uv):
    import igl

    UV, _ = igl.lscm(V, F, np.asarray(pins, dtype=np.int64), np.asarray(pin_uv, dtype=np.float64))
    return UV


def igl_slim(V, F, UV0, iterations):
    import igl

    data = igl.slim_precompute(np.asfortranarray(V), np.asfortranarray(F.astype(np.int32)), np.asfortranarray(UV0),
                               igl.MappingEnergyType.SYMMETRIC_DIRICHLET, np.zeros(0, dtype=np.int32),
                               np.zeros((0, 2), order="F"), 0.0)
    return igl.slim_solve(data, iterations)


# ---------------------------------------------------------------- own systems

def harmonic_breakdown(V, F):
    """Times of the pieces `harmonic` runs, and its own system (all best-of-7/3 when short).

    Pieces: boundary = loop and circle (`map_boundary`); edges = `cotangent_triplets`
    (half form); factor = the free block assembled from the triplets and factored
    (`FixedSolver.from_triplets`); solve. The own system: the interior block sliced
    from `cotangent_stiffness`, then ``SPDSolver`` + one solve with the same
    right-hand side.
    """
    out = {}
    n = len(V)
    out["boundary"], (loop, pos) = t1(lambda: map_boundary(V, F, "circle"))
    out["edges"], trip = t1(lambda: cotangent_triplets(V, F, half=True))
    out["factor"], fixed = t1(lambda: FixedSolver.from_triplets(n, *trip, loop, half=True))
    out["solve"], _ = t1(lambda: fixed.solve(pos))
    Suu, Suk, _ = free_block(cotangent_stiffness(V, F), loop)
    rhs = -(Suk @ pos)
    out["own_fn"] = lambda: SPDSolver(Suu).solve(rhs)
    out["n_system"], out["backend"] = Suu.shape[0], fixed.factor.backend
    return out


def lscm_breakdown(V, F):
    """The same for `lscm`: boundary = loop + pins, edges = `conformal_triplets`, factor, solve."""
    out = {}
    n = len(V)

    def pins():
        return default_pins(V, boundary_loops(F)[0])

    out["boundary"], (p, puv) = t1(pins)
    out["edges"], trip = t1(lambda: conformal_triplets(V, F))
    vals = puv[:, 0] + 1j * puv[:, 1]
    out["factor"], fixed = t1(lambda: FixedSolver.from_triplets(n, *trip, p, half=True))
    out["solve"], _ = t1(lambda: fixed.solve(vals))
    Quu, Quk, _ = free_block(conformal_energy_matrix(V, F), np.asarray(p))
    rhs = -(Quk @ vals)
    out["own_fn"] = lambda: SPDSolver(Quu).solve(rhs)
    out["n_system"], out["backend"] = Quu.shape[0], fixed.factor.backend
    out["pins"], out["pin_uv"] = p, puv
    return out


# ---------------------------------------------------------------- slim

def time_to_reach(V, F, UV0, target, solve):
    """First iteration count k with energy <= target, and the time of ``slim(iterations=k)``."""
    res = {"reached": False}
    E = None
    for K in SLIM_ITERS:
        info = {}
        t_run = time.perf_counter()
        slim(V, F, iterations=K, tol=0.0, init=UV0, info=info, solve=solve)
        t_run = time.perf_counter() - t_run
        E = info["energy"]
        hit = [i for i in range(1, len(E)) if E[i] <= target]
        if hit or len(E) - 1 < K:  # reached, or stopped early (no further progress possible)
            break
    res["energy"] = E
    res["E10"] = E[10] if len(E) > 10 else E[-1]
    res["iterations_run"] = len(E) - 1
    res["per_iteration"] = t_run / max(len(E) - 1, 1)
    if not hit:
        res["best"] = E[-1]
        res["time_run"] = t_run
        return res
    k = hit[0]
    res.update(reached=True, k=k)
    if k == len(E) - 1 and t_run >= REPEAT_UNDER:
        res["time"] = t_run
        return res
    info2 = {}
    res["time"], _ = t1(lambda: slim(V, F, iterations=k, tol=0.0, init=UV0, info=info2, solve=solve))
    if info2["energy"][-1] != E[k]:
        res["warning"] = f"rerun energy {info2['energy'][-1]!r} != {E[k]!r}"
    return res


# ---------------------------------------------------------------- main

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh-dir", type=pathlib.Path, default=SHARED_MESHES / "disk")
    ap.add_argument("--only", default="", help="comma-separated mesh names (file stems) to run")
    ap.add_argument("--no-large", action="store_true", help="skip the large (>= 200k faces) disk")
    args = ap.parse_args(argv)
    only = {s.strip() for s in args.only.split(",") if s.strip()}
    t_start = time.perf_counter()

    meshes, skipped, large_desc = collect_meshes(args.mesh_dir, only, not args.no_large)
    if not meshes:
        for name, why in skipped:
            print(f"skipped {name}: {why}")
        print("no meshes to run")
        return

    print("# Disk unwrapping: uvtool methods and libigl\n")
    print("\n".join(machine_header(("igl", "cvxopt", "trimesh"))))
    cmd = "python benchmarks/unwrap_disk.py" + (f" --only {args.only}" if only else "") + \
        (" --no-large" if args.no_large else "")
    print(f"- command: {cmd}")
    print(f"- meshes from {args.mesh_dir}; large disk: {large_desc or 'none'}")
    for name, why in skipped:
        print(f"- skipped {name}: {why}")
    print("- SPDSolver backend=auto: CHOLMOD through cvxopt (OpenBLAS; supernodal or simplicial, as CHOLMOD picks); LSCM solves the n x n"
          " complex Hermitian form of the conformal energy")
    print(f"- times: best of 7 for runs under {SHORT} s, of 3 under {REPEAT_UNDER:.0f} s, single run otherwise, except "
          f"harmonic/LSCM vs libigl vs own system: {SHORT_ROUNDS} interleaved rounds (meshes under {SHORT_FACES:,} "
          f"faces) or {ROUNDS}, best of each; metrics of the raw map (before fitting)\n")
    sys.stdout.flush()

    method_rows, linear_rows, breakdown_rows, slim_rows = [], [], [], []
    targets = {"harmonic": [], "lscm": [], "slim": []}

    for mesh, V, F in meshes:
        nv, nf = len(V), len(F)
        tag = f"{mesh} ({nv} V, {nf} F)"
        # 1. every method
        for name, m in METHODS.items():
            info = {} if "info" in m.options else None
            kw = {"info": info} if info is not None else {}
            try:
                t, UV = t1(lambda: m(V, F, **kw))
            except Exception as exc:  # noqa: BLE001
                method_rows.append([mesh, nv, nf, name, "failed: " + str(exc).splitlines()[0]] + [""] * 7)
                continue
            met = distortion_metrics(V, F, UV)
            method_rows.append([mesh, nv, nf, name, seconds(t), info["iterations"] if info else "",
                                fmt(met["stretch_l2"]), fmt(met["stretch_linf"]), fmt(met["conformal_mean"]),
                                fmt(met["symmetric_dirichlet"]), met["flipped"]])
        print(f"<!-- {tag}: methods done at {time.perf_counter() - t_start:.0f} s -->", file=sys.stderr, flush=True)

        # 2. harmonic and lscm against libigl and their own systems
        rounds = SHORT_ROUNDS if nf < SHORT_FACES else ROUNDS
        diam = float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))
        try:
            hb = harmonic_breakdown(V, F)
            harmonic = METHODS["harmonic"].load()
            (t_our, t_igl, hb["own"]), (UV_our, UV_igl, _) = interleaved(
                [lambda: harmonic(V, F), lambda: igl_harmonic(V, F), hb["own_fn"]], rounds)
            m_igl = distortion_metrics(V, F, UV_igl)
            m_our = distortion_metrics(V, F, UV_our)
            agree = f"stretch_l2 {fmt(m_our['stretch_l2'], 6)} vs {fmt(m_igl['stretch_l2'], 6)}"
            linear_rows.append([mesh, nf, "harmonic", seconds(t_our), seconds(t_igl), ratio(t_our, t_igl),
                                seconds(hb["own"]), ratio(t_our, hb["own"]), f"{hb['n_system']} {hb['backend']}",
                                agree])
            breakdown_rows.append(_breakdown_row(mesh, "harmonic", t_our, hb))
            targets["harmonic"].append((mesh, t_our / t_igl, t_our / hb["own"]))
        except Exception:  # noqa: BLE001
            traceback.print_exc()
        try:
            lb = lscm_breakdown(V, F)
            lscm = METHODS["lscm"].load()
            (t_our, t_igl, lb["own"]), (UV_our, UV_igl, _) = interleaved(
                [lambda: lscm(V, F), lambda: igl_lscm(V, F, lb["pins"], lb["pin_uv"]), lb["own_fn"]], rounds)
            dev = float(np.abs(UV_igl - UV_our).max()) / diam
            linear_rows.append([mesh, nf, "lscm", seconds(t_our), seconds(t_igl), ratio(t_our, t_igl),
                                seconds(lb["own"]), ratio(t_our, lb["own"]), f"{lb['n_system']} {lb['backend']}",
                                f"max UV diff / diam {dev:.1e}"])
            breakdown_rows.append(_breakdown_row(mesh, "lscm", t_our, lb))
            targets["lscm"].append((mesh, t_our / t_igl, t_our / lb["own"]))
        except Exception:  # noqa: BLE001
            traceback.print_exc()
        print(f"<!-- {tag}: linear done at {time.perf_counter() - t_start:.0f} s -->", file=sys.stderr, flush=True)

        # 3. slim
        try:
            energy = Energy(V, F)
            t_tutte, UV0 = t1(lambda: slim_start(V, F, energy.A))
            t_igl, UV_igl = t1(lambda: igl_slim(V, F, UV0, 10))
            E_igl = energy(UV_igl)
            res, cells = {}, []
            for solve in ("block", "exact"):
                r = res[solve] = time_to_reach(V, F, UV0, E_igl, solve)
                if "warning" in r:
                    print(f"warning: {mesh} slim {solve}: {r['warning']}", file=sys.stderr)
                if r["reached"] and t_igl < SLIM_INTERLEAVE_UNDER:
                    # ours to E10 and libigl's 10 iterations one after the other: the machine's
                    # speed drifts by tens of percent over a minute, which a ratio of times
                    # taken apart would carry
                    k = r["k"]
                    (t_o, t_i), _ = interleaved(
                        [lambda: slim(V, F, iterations=k, tol=0.0, init=UV0, solve=solve),
                         lambda: igl_slim(V, F, UV0, 10)], 7 if t_igl < SHORT else 3)
                    r["time"], t_igl = min(r["time"], t_o), min(t_igl, t_i)
            for solve in ("block", "exact"):
                r = res[solve]
                if r["reached"]:
                    cells += [fmt(r["E10"], 7), r["k"], seconds(r["time"]), ratio(r["time"], t_igl)]
                else:
                    cells += [fmt(r["E10"], 7), f"not in {r['iterations_run']} (best {fmt(r['best'], 7)})",
                              f">{seconds(r['time_run'])}", "-"]
            row = [mesh, nf, seconds(t_tutte), fmt(energy(UV0), 6), seconds(t_igl), fmt(E_igl, 7)] + cells
            slim_rows.append(row)
            targets["slim"].append((mesh, t_igl, t_tutte, res))
        except Exception:  # noqa: BLE001
            traceback.print_exc()
        print(f"<!-- {tag}: slim done at {time.perf_counter() - t_start:.0f} s -->", file=sys.stderr, flush=True)

    print("## Every method: time and distortion (raw map, `distortion_metrics`)\n")
    print(table(["mesh", "V", "F", "method", "time s", "iters", "stretch_l2", "stretch_linf", "conformal_mean",
                 "sym. Dirichlet", "flipped"], method_rows))
    print("\n## Harmonic and LSCM vs libigl and vs their own linear system\n")
    print("`own system` = `SPDSolver(A_free)` + one `solve` of the system the method factors (matrix built and "
          "sliced outside the timing); `ours / own` is the method's total over that. The three are timed in "
          f"{SHORT_ROUNDS} (under {SHORT_FACES:,} faces) or {ROUNDS} interleaved rounds (best of each), so `ours s` "
          "can differ a little from the table above.\n")
    print(table(["mesh", "F", "method", "ours s", "libigl s", "ours / libigl", "own system s", "ours / own",
                 "system n, backend", "agreement with libigl"], linear_rows))
    print("\n## Where harmonic's and LSCM's time goes (seconds)\n")
    print("The pieces each method runs, timed apart: edges = `cotangent_triplets` (harmonic) / "
          "`conformal_triplets` (LSCM), both in half form; boundary = loop and circle (harmonic) or loop and pins "
          "(LSCM); factor = the free block assembled from triplets and factored "
          "(`FixedSolver.from_triplets`); rest = total - the listed pieces (negative when the pieces, timed apart "
          "with warm caches, add up to more than the whole).\n")
    print(table(["mesh", "method", "total", "edges", "boundary", "factor", "solve", "rest"], breakdown_rows))
    print("\n## SLIM: our time to reach libigl's 10-iteration energy\n")
    print("E = our symmetric Dirichlet (area-weighted mean of s1^2+s2^2+s1^-2+s2^-2 on the raw map). Both start "
          "from the same UV0 (scaled Tutte; its time is listed, not included). `it` = iterations our slim needs "
          "to reach E <= libigl E10; `s` = time of `slim(init=UV0, iterations=it, tol=0)`; E10 = energy after "
          "10 iterations.\n")
    print(table(["mesh", "F", "Tutte s", "E(UV0)", "libigl 10 it s", "libigl E10",
                 "block E10", "block it", "block s", "block / libigl",
                 "exact E10", "exact it", "exact s", "exact / libigl"], slim_rows))

    print("\n## Targets\n")
    for name in ("harmonic", "lscm"):
        rows = targets[name]
        if not rows:
            continue
        slow = [f"{m} {a:.2f}x" for m, a, _ in rows if a > 1.0]
        over = [f"{m} {b:.2f}x" for m, _, b in rows if b > 1.5]
        print(f"- {name} no slower than libigl: {len(rows) - len(slow)}/{len(rows)} meshes"
              + (f" (slower: {', '.join(slow)})" if slow else "")
              + f"; within 1.5x of own factor+solve: {len(rows) - len(over)}/{len(rows)}"
              + (f" (over: {', '.join(over)})" if over else ""))
    if targets["slim"]:
        rows = targets["slim"]
        for solve in ("block", "exact"):
            miss, miss_tutte = [], []
            for m, t_igl, t_tutte, res in rows:
                r = res[solve]
                if not r["reached"]:
                    miss.append(f"{m} not reached")
                    miss_tutte.append(f"{m} not reached")
                    continue
                if r["time"] > 0.5 * t_igl:
                    miss.append(f"{m} {r['time'] / t_igl:.2f}x")
                if r["time"] + t_tutte > 0.5 * t_igl:
                    miss_tutte.append(f"{m} {(r['time'] + t_tutte) / t_igl:.2f}x")
            print(f"- slim ({solve}) reaches libigl's E10 in <= 0.5x libigl's time: {len(rows) - len(miss)}/{len(rows)}"
                  + (f" (missed: {', '.join(miss)})" if miss else "")
                  + f"; counting our Tutte start too: {len(rows) - len(miss_tutte)}/{len(rows)}")
    print(f"\n- total benchmark time: {time.perf_counter() - t_start:.0f} s; load average at end: {load_average()}")


def _breakdown_row(mesh, method, total, b):
    pieces = b["edges"] + b["boundary"] + b["factor"] + b["solve"]
    return [mesh, method, seconds(total), seconds(b["edges"]), seconds(b["boundary"]),
            seconds(b["factor"]), seconds(b["solve"]), seconds(total - pieces)]


if __name__ == "__main__":
    main()
