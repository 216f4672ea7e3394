"""Sparse SPD solvers on mesh matrices: CHOLMOD (cvxopt, cholespy) vs QDLDL vs SuperLU.

The matrix is ``A = S + M`` (cotangent stiffness plus lumped mass, symmetric
positive definite) of two mesh families at about 10k, 40k and 160k vertices:

* ``icosphere``: ``trimesh.creation.icosphere(subdivisions=5, 6, 7)``
  (10,242 / 40,962 / 163,842 vertices), a closed surface;
* ``bumpy-disk``: ``uvtool.synthetic.bumpy_disk(rings=58, 115, 230)``
  (10,267 / 40,021 / 159,391 vertices), a disk like the ones we unwrap.

For each matrix and method: the factorization time, the time of one solve with
three right-hand sides (best of 3 runs each) and the relative residual
``max_j |A x_j - b_j| / |b_j|``. Methods:

* ``SPDSolver cholmod``: `uvtool.solvers.SPDSolver(A, backend="cholmod")`
  (CHOLMOD through cvxopt, with the OpenBLAS of its wheels; the default and the
  baseline of the ratio columns);
* ``SPDSolver cholespy``: `SPDSolver(A, backend="cholespy")` (CHOLMOD through
  cholespy, which bundles the reference BLAS);
* ``SPDSolver ldl``: `SPDSolver(A, backend="ldl")` (QDLDL, AMD ordering);
* ``cholespy raw`` / ``qdldl raw``: the same libraries called directly on
  prepared triangles, to show the wrapper's own overhead;
* ``splu COLAMD``: `scipy.sparse.linalg.splu(A)` (default options);
* ``splu MMD sym``: ``splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0,
  options={"SymmetricMode": True})``, and ``splu MMD`` without the symmetric
  mode. SuperLU's minimum degree ordering is very slow on these matrices (tens
  of seconds at 40k), so both run only up to ``--mmd-max`` unknowns.

Plus the systems the unwrap methods really factor, on ``disk/mountain.obj``
(25,600 vertices) and its subdivision ``mountain-sub1`` (101,761 vertices, as in
benchmarks/unwrap_disk.py): ``harmonic S_ii`` (interior block of the
cotangent stiffness) and ``lscm H_ff`` (the complex Hermitian conformal energy
matrix minus the two pinned vertices; only the cholmod backend and splu take
complex matrices), next to ``lscm Q_ff``, its real 2n x 2n form (what LSCM factored
before, and what libigl's ``lscm`` factors). Real files have a different vertex
order from the synthetic meshes, which changes the fill of the orderings noticeably.

A run longer than ``--single-over`` seconds is not repeated (marked ``*``).

Usage: ``python benchmarks/solvers.py [--sizes 10k,40k,160k] [--mmd-max 50000] [--no-real]``
"""

import argparse
import pathlib
import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from common import SHARED_MESHES, free_block, load_average, machine_header, ratio, seconds, subdivided_mountain, table, timed

from uvtool.operators import cotangent_stiffness, mass_matrix
from uvtool.solvers import SPDSolver

SIZES = {"10k": (5, 58), "40k": (6, 115), "160k": (7, 230)}  # icosphere subdivisions, bumpy_disk rings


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
    from uvtool.param.conformal import conformal_energy_matrix, default_pins, real_form
    from uvtool.topology import boundary_loops

    from common import load_disk

    path = mesh_dir / "mountain.obj"
    if not path.exists():
        return
    for name, (V, F) in (("mountain", load_disk(path)), ("mountain-sub1", subdivided_mountain(path))):
        n = len(V)
        loop = boundary_loops(F)[0]
        yield f"{name} harmonic S_ii", free_block(cotangent_stiffness(V, F), loop)[0]
        p, _ = default_pins(V, loop)
        H = conformal_energy_matrix(V, F)
        yield f"{name} lscm H_ff", free_block(H, p)[0]
        yield f"{name} lscm Q_ff", free_block(real_form(H), np.concatenate([p, p + n]))[0]


def residual(A, X, B):
    return float(max(np.linalg.norm(A @ X[:, j] - B[:, j]) / np.linalg.norm(B[:, j]) for j in range(B.shape[1])))


class _CholespyRaw:
    def __init__(self, n, rows, cols, vals):
        import cholespy

        self._s = cholespy.CholeskySolverD(n, rows, cols, vals, cholespy.MatrixType.COO)

    def solve(self, B):
        X = np.zeros_like(B)
        self._s.solve(B, X)
        return X


class _QdldlRaw:
    def __init__(self, U):
        import qdldl

        self._s = qdldl.Solver(U, upper=True)

    def solve(self, B):
        return np.stack([self._s.solve(B[:, j]) for j in range(B.shape[1])], axis=1)


def methods(A, mmd):
    """(name, factor callable) pairs; each callable returns an object with .solve(B)."""
    n = A.shape[0]
    Acsc = A.tocsc()
    if np.iscomplexobj(A.data):
        return [("SPDSolver cholmod", lambda: SPDSolver(A, backend="cholmod")), ("splu COLAMD", lambda: spla.splu(Acsc))]
    L = sp.tril(A).tocoo()
    L_rows, L_cols = L.row.astype(np.int32), L.col.astype(np.int32)
    L_vals = np.ascontiguousarray(L.data, dtype=np.float64)
    U = sp.triu(A, format="csc")
    out = [
        ("SPDSolver cholmod", lambda: SPDSolver(A, backend="cholmod")),
        ("SPDSolver cholespy", lambda: SPDSolver(A, backend="cholespy")),
        ("SPDSolver ldl", lambda: SPDSolver(A, backend="ldl")),
        ("cholespy raw", lambda: _CholespyRaw(n, L_rows, L_cols, L_vals)),
        ("qdldl raw", lambda: _QdldlRaw(U)),
        ("splu COLAMD", lambda: spla.splu(Acsc)),
    ]
    if mmd:
        out.append(("splu MMD sym", lambda: spla.splu(Acsc, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                                      options={"SymmetricMode": True})))
        out.append(("splu MMD", lambda: spla.splu(Acsc, permc_spec="MMD_AT_PLUS_A")))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="10k,40k,160k", help="comma-separated subset of " + ",".join(SIZES))
    ap.add_argument("--mmd-max", type=int, default=50_000, help="largest n for the SuperLU MMD orderings")
    ap.add_argument("--mesh-dir", type=pathlib.Path, default=SHARED_MESHES / "disk",
                    help="folder with mountain.obj for the real harmonic/LSCM systems")
    ap.add_argument("--no-real", action="store_true", help="skip the real harmonic/LSCM systems")
    ap.add_argument("--single-over", type=float, default=20.0, help="do not repeat runs slower than this (s)")
    args = ap.parse_args(argv)
    sizes = [s.strip() for s in args.sizes.split(",") if s.strip()]
    t_start = time.perf_counter()

    print("# Sparse SPD solvers on mesh matrices\n")
    print("\n".join(machine_header(("cvxopt", "cholespy", "qdldl", "trimesh"))))
    print(f"- command: python benchmarks/solvers.py --sizes {','.join(sizes)} --mmd-max {args.mmd_max}"
          + (" --no-real" if args.no_real else ""))
    print("- matrices: icosphere / bumpy-disk = S + M (cotangent stiffness + lumped mass); "
          "mountain* = the free blocks harmonic and LSCM factor"
          + ("" if (args.mesh_dir / "mountain.obj").exists() or args.no_real else " (mountain.obj absent: skipped)"))
    print("- times: best of 3 runs (runs over %.0f s are not repeated: marked *); solve = one call with 3 "
          "right-hand sides; ratios are time / time of `SPDSolver cholmod` on the same matrix\n" % args.single_over)

    # warm up imports and first-call overheads outside the timings
    W = sp.diags(np.arange(1.0, 11.0)).tocsr()
    for _, make in methods(W, True):
        make().solve(np.ones((10, 3)))

    rows = []
    summary = []

    def systems():
        for size in sizes:
            for mesh, V, F in meshes(size):
                yield mesh, (cotangent_stiffness(V, F) + mass_matrix(V, F)).tocsr()
        if not args.no_real:
            yield from real_systems(args.mesh_dir)

    for mesh, A in systems():
        A = sp.csr_matrix(A)
        A.sum_duplicates()
        n = A.shape[0]
        B = np.random.default_rng(0).standard_normal((n, 3)) * (1 + 1j if np.iscomplexobj(A.data) else 1)
        results = {}
        for name, make in methods(A, n <= args.mmd_max):
            tf, solver, runs_f = timed(make, no_repeat_over=args.single_over)
            ts, X, runs_s = timed(lambda: solver.solve(B), no_repeat_over=args.single_over)
            results[name] = (tf, ts, residual(A, X, B), runs_f)
            del solver, X
        base_f, base_s = results["SPDSolver cholmod"][:2]
        for name, (tf, ts, res, runs_f) in results.items():
            star = "*" if runs_f == 1 else ""
            rows.append([mesh, n, name, seconds(tf) + star, seconds(ts), f"{res:.1e}",
                         ratio(tf, base_f), ratio(ts, base_s), ratio(tf + ts, base_f + base_s)])
        if n > args.mmd_max:
            rows.append([mesh, n, "splu MMD (sym)", "skipped", "", "", "", "", ""])
        total = {name: r[0] + r[1] for name, r in results.items()}
        base = total["SPDSolver cholmod"]
        summary.append([mesh, n, f"{A.nnz}", seconds(base)]
                       + [ratio(total[k], base) if k in total else "" for k in
                          ("SPDSolver cholespy", "SPDSolver ldl", "splu COLAMD")]
                       + [min(total, key=total.get)])
        print(f"<!-- {mesh} n={n} done at {time.perf_counter() - t_start:.0f} s -->", file=sys.stderr, flush=True)

    print("## Factor and solve\n")
    print(table(["mesh", "n", "method", "factor s", "solve s (3 rhs)", "residual", "factor / cholmod",
                 "solve / cholmod", "total / cholmod"], rows))
    print("\n## Backends side by side (factor + solve)\n")
    print(table(["mesh", "n", "nnz(A)", "cholmod (cvxopt) s", "cholespy / cholmod", "ldl / cholmod",
                 "splu / cholmod", "fastest"], summary))
    print(f"\n- total benchmark time: {time.perf_counter() - t_start:.0f} s; load average at end: {load_average()}")


if __name__ == "__main__":
    main()
