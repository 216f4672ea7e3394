"""Sparse SPD solvers: every `SPDSolver` backend, and the speed cost of the permissive default.

uvtool's default install uses only permissively licensed backends (QDLDL, Apache-2.0;
SuperLU through scipy, BSD); the GPL ones (CHOLMOD through cvxopt or cholespy) come
with the ``uvtool[cholmod]`` extra. This measures what that choice costs.

Matrices: ``A = S + M`` (cotangent stiffness plus lumped mass, SPD) of two mesh
families at about 10k, 40k and 160k vertices:

* ``icosphere``: ``trimesh.creation.icosphere(subdivisions=5, 6, 7)``
  (10,242 / 40,962 / 163,842 vertices), a closed surface;
* ``bumpy-disk``: ``uvtool.synthetic.bumpy_disk(rings=58, 115, 230)``
  (10,267 / 40,021 / 159,391 vertices), a disk like the ones we unwrap;

plus the systems the unwrap methods factor, on ``disk/mountain.obj`` (25,600
vertices) and its subdivision ``mountain-sub1`` (101,761 vertices): ``harmonic
S_ii`` (interior block of the cotangent stiffness) and ``lscm H_ff`` (the complex
Hermitian conformal energy matrix without its two pins; real-only backends
factor its real 2n x 2n embedding).

Per matrix and backend (``SPDSolver(A, backend=cls)``, each installed class of
`uvtool.solvers.backends`): factor time, one solve with 1 and with 3 right-hand
side columns (best of 3; runs over ``--single-over`` s not repeated, marked ``*``),
the relative residual, and ratios to CHOLMOD through cvxopt. The summary gives, per
need, the permissive default's time over the GPL default's (the speed cost):

* one column: factor + one 1-column solve, permissive default / cvxopt;
* many columns: factor + 10 three-column solves (an ARAP deformation or a morph
  animation: one factor, many 3-column solves), permissive default / cholespy.

Then whole unwraps (``uvtool unwrap --method lscm`` and ``--method harmonic`` on the
single-disk meshes of ``disk/``), with ``UVTOOL_SPD_BACKEND=permissive`` (the default
install) against the default with the extra installed: in-process (the CLI's
``main``, best of 3) and whole process (``python -m uvtool``, wall time, best of 3).

Usage: ``python benchmarks/solvers.py [--sizes 10k,40k,160k] [--no-real] [--no-cli]``
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy.sparse as sp

from common import (SHARED_MESHES, free_block, load_average, load_disk, machine_header, ratio, seconds,
                    subdivided_mountain, table, timed)

from uvtool.operators import cotangent_stiffness, mass_matrix
from uvtool.solvers import SPDSolver
from uvtool.solvers import backends as B

SIZES = {"10k": (5, 58), "40k": (6, 115), "160k": (7, 230)}  # icosphere subdivisions, bumpy_disk rings
MULTI_SOLVES = 10
CLI_MESHES = ("mountain.obj", "bff-face.obj", "hilbert.obj", "camelhead.off", "maxface.obj", "lilium.obj",
              "hemisphere.obj")


def meshes(size):
    import trimesh

    from uvtool.synthetic import bumpy_disk

    sub, rings = SIZES[size]
    m = trimesh.creation.icosphere(subdivisions=sub)
    yield "icosphere", np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)
    V, F = bumpy_disk(rings=rings)
    yield "bumpy-disk", V, F


def real_systems(mesh_dir):
    """The systems harmonic and LSCM actually factor, on disk/mountain.obj and its subdivision."""
    from uvtool.param.conformal import conformal_energy_matrix, default_pins
    from uvtool.topology import boundary_loops

    path = mesh_dir / "mountain.obj"
    if not path.exists():
        return
    for name, (V, F) in (("mountain", load_disk(path)), ("mountain-sub1", subdivided_mountain(path))):
        loop = boundary_loops(F)[0]
        yield f"{name} harmonic S_ii", free_block(cotangent_stiffness(V, F), loop)[0]
        p, _ = default_pins(V, loop)
        yield f"{name} lscm H_ff", free_block(conformal_energy_matrix(V, F), p)[0]


def residual(A, X, Bm):
    return float(max(np.linalg.norm(A @ X[:, j] - Bm[:, j]) / np.linalg.norm(Bm[:, j]) for j in range(Bm.shape[1])))


def installed():
    return [cls for cls in B.BACKENDS.values() if cls.available()]


def default_for(complex_, columns, permissive):
    saved = os.environ.get(B.ENV)
    os.environ[B.ENV] = "permissive" if permissive else "auto"
    try:
        return B.choose_backend(complex_, columns)
    finally:
        if saved is None:
            os.environ.pop(B.ENV)
        else:
            os.environ[B.ENV] = saved


def label(cls, complex_):
    return cls.name + (" (2n embedding)" if complex_ and not cls.complex_hermitian else "")


def bench_matrices(args, t_start):
    rows, summary = [], []

    def systems():
        for size in args.sizes:
            for mesh, V, F in meshes(size):
                yield mesh, (cotangent_stiffness(V, F) + mass_matrix(V, F)).tocsr()
        if not args.no_real:
            yield from real_systems(args.mesh_dir)

    for mesh, A in systems():
        A = sp.csr_matrix(A)
        A.sum_duplicates()
        n = A.shape[0]
        cplx = np.iscomplexobj(A.data)
        rng = np.random.default_rng(0)
        B3 = rng.standard_normal((n, 3)) * (1 + 1j if cplx else 1)
        res = {}
        for cls in installed():
            tf, solver, runs_f = timed(lambda: SPDSolver(A, backend=cls), no_repeat_over=args.single_over)
            t1, _, _ = timed(lambda: solver.solve(B3[:, 0]))
            t3, X, _ = timed(lambda: solver.solve(B3))
            res[cls] = dict(f=tf, s1=t1, s3=t3, res=residual(A, X, B3), star="*" if runs_f == 1 else "")
            del solver, X
        base = res.get(B.CvxoptCholmod)
        for cls, r in res.items():
            rows.append([mesh, n, label(cls, cplx), "GPL" if cls.gpl else "permissive", seconds(r["f"]) + r["star"],
                         seconds(r["s1"]), seconds(r["s3"]), f"{r['res']:.1e}",
                         ratio(r["f"], base and base["f"]), ratio(r["s3"], base and base["s3"]),
                         ratio(r["f"] + r["s1"], base and base["f"] + base["s1"])])
        one = {c: r["f"] + r["s1"] for c, r in res.items()}
        multi = {c: r["f"] + MULTI_SOLVES * r["s3"] for c, r in res.items()}
        p1, g1 = default_for(cplx, 1, True), default_for(cplx, 1, False)
        line = [mesh, n, seconds(one[g1]), f"{label(g1, cplx)}", label(p1, cplx), seconds(one[p1]),
                ratio(one[p1], one[g1])]
        if cplx:
            line += ["", "", "", ""]
        else:
            pm, gm = default_for(False, 3, True), default_for(False, 3, False)
            line += [label(gm, False), seconds(multi[gm]), seconds(multi[pm]), ratio(multi[pm], multi[gm])]
        summary.append(line)
        print(f"<!-- {mesh} n={n} done at {time.perf_counter() - t_start:.0f} s -->", file=sys.stderr, flush=True)
    return rows, summary


def _cli_times(uvtool_main, argv, mode):
    """(in-process best of 3, whole-process best of 3) seconds of one `uvtool` command line."""
    saved = os.environ.get(B.ENV)
    os.environ[B.ENV] = mode

    def inproc():
        rc = uvtool_main(argv)
        if rc:
            raise RuntimeError(f"uvtool {' '.join(argv)} exited {rc}")

    try:
        t_in, _, _ = timed(inproc)
    finally:
        if saved is None:
            os.environ.pop(B.ENV)
        else:
            os.environ[B.ENV] = saved
    env = dict(os.environ, **{B.ENV: mode})

    def run():
        p = subprocess.run([sys.executable, "-m", "uvtool", *argv], env=env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE, text=True)
        if p.returncode:
            raise RuntimeError(p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit {p.returncode}")

    t_proc, _, _ = timed(run)
    return t_in, t_proc


def bench_cli(args):
    """Whole `uvtool unwrap` runs, the permissive default vs the cholmod extra."""
    from uvtool.cli.main import main as uvtool_main

    out_rows = []
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="uvtool-bench-"))
    for name in CLI_MESHES:
        path = args.mesh_dir / name
        if not path.exists():
            continue
        try:
            V, F = load_disk(path)
        except Exception as exc:  # not a single disk
            print(f"<!-- {name}: skipped ({exc}) -->", file=sys.stderr)
            continue
        for method in ("lscm", "harmonic"):
            out = tmp / f"{path.stem}-{method}.obj"
            argv = ["-q", "unwrap", str(path), "-o", str(out), "-m", method]
            times = {}
            try:
                for mode in ("permissive", "auto"):
                    times[mode] = _cli_times(uvtool_main, argv, mode)
            except RuntimeError as exc:
                out_rows.append([path.stem, len(F), method, f"failed: {exc}", "", "", "", "", ""])
                continue
            (pi, pp), (gi, gp) = times["permissive"], times["auto"]
            out_rows.append([path.stem, len(F), method, seconds(gi), seconds(pi), ratio(pi, gi),
                             seconds(gp), seconds(pp), ratio(pp, gp)])
    return out_rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="10k,40k,160k", help="comma-separated subset of " + ",".join(SIZES))
    ap.add_argument("--mesh-dir", type=pathlib.Path, default=SHARED_MESHES / "disk",
                    help="folder with mountain.obj and the other disks")
    ap.add_argument("--no-real", action="store_true", help="skip the real harmonic/LSCM systems")
    ap.add_argument("--no-cli", action="store_true", help="skip the whole `uvtool unwrap` runs")
    ap.add_argument("--single-over", type=float, default=20.0, help="do not repeat runs slower than this (s)")
    args = ap.parse_args(argv)
    args.sizes = [s.strip() for s in args.sizes.split(",") if s.strip()]
    t_start = time.perf_counter()

    print("# Sparse SPD solvers: the permissive default against the GPL `uvtool[cholmod]` extra\n")
    print("\n".join(machine_header(("cvxopt", "cholespy", "qdldl", "trimesh"))))
    print(f"- command: python benchmarks/solvers.py --sizes {','.join(args.sizes)}"
          + (" --no-real" if args.no_real else "") + (" --no-cli" if args.no_cli else ""))
    print("- backends installed: " + ", ".join(f"{c.name} ({c.licence})" for c in installed()))
    print("- times: best of 3 (runs over %.0f s not repeated: *); ratios are time / time of cvxopt-cholmod "
          "on the same matrix\n" % args.single_over)

    W = sp.diags(np.arange(1.0, 11.0)).tocsr()  # warm up imports and first calls
    for cls in installed():
        SPDSolver(W, backend=cls).solve(np.ones((10, 3)))
        SPDSolver(W + 0j, backend=cls).solve(np.ones((10, 3)))

    rows, summary = bench_matrices(args, t_start)
    print("## Every backend\n")
    print(table(["matrix", "n", "backend", "licence", "factor s", "solve s (1 col)", "solve s (3 cols)", "residual",
                 "factor / cvxopt", "solve 3 / cvxopt", "factor+solve 1 / cvxopt"], rows))
    print("\n## The speed cost of the permissive default\n")
    print(f"One column: factor + one 1-column solve. Many columns: factor + {MULTI_SOLVES} three-column solves.\n")
    print(table(["matrix", "n", "GPL default s (1 col)", "GPL default", "permissive default", "permissive s (1 col)",
                 "cost ratio (1 col)", "GPL default (3 cols)", f"GPL s (1 + {MULTI_SOLVES}x3)",
                 f"permissive s (1 + {MULTI_SOLVES}x3)", "cost ratio (3 cols)"], summary))
    if not args.no_cli:
        cli = bench_cli(args)
        print("\n## Whole `uvtool unwrap` runs\n")
        print("`auto` = the default with the cholmod extra installed; `permissive` = `UVTOOL_SPD_BACKEND=permissive`, "
              "what the default install does. In-process: the CLI's `main` (best of 3); process: "
              "`python -m uvtool ...` wall time (best of 3).\n")
        print(table(["mesh", "F", "method", "auto in-process s", "permissive in-process s", "ratio",
                     "auto process s", "permissive process s", "ratio"], cli))
    print(f"\n- total benchmark time: {time.perf_counter() - t_start:.0f} s; load average at end: {load_average()}")


if __name__ == "__main__":
    main()
