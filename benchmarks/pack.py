"""Atlas packing: pixel utilization and time of `uvtool.atlas.pack.pack_charts`.

First table: uvtool's own charts (`uvtool.atlas.pipeline.segment`, ARAP, 10 iterations) of
every shared mesh in closed/, disk/ and dirty/ (cached as .npz in --cache), packed by us; with
--xatlas also xatlas's own atlas of the same cleaned mesh, measured the same way (pixel
centres at R, chart = connected UV component). Median over the meshes at the end.

Second table: xatlas's charts of shared closed meshes (each chart rescaled to its 3D area,
repacked by us; xatlas's own atlas measured on the same pixel grid), synthetic sets
(random convex polygons, L shapes, rough star shapes, a mix), a round disk, and a large
set (2000 star charts, 880k faces), and triangle soups of 1k, 5k and 20k charts (the
isometric flattenings of the soup issue's random triangles). Utilization = fraction of pixel centres inside
triangles (`atlas_pixel_report`); the padding check must give 0 overlapping pixels.

    python benchmarks/pack.py [--resolution 2048] [--padding 4] [--xatlas] [--real-only]
                              [--strategy grid|skyline|rows] [--large] [--assets] [--cache DIR]
"""

import argparse
import time

import numpy as np

from common import SHARED_MESHES
from uvtool.atlas.pack import pack_charts
from uvtool.raster.coverage import atlas_pixel_report


def star(rng, scale, nb, rings, rough=0.3, convex=False):
    """A star-shaped (or convex) polygon meshed by `rings` concentric rings, counter-clockwise."""
    if convex:
        from scipy.spatial import ConvexHull

        pts = rng.normal(size=(nb, 2)) * [1, rng.uniform(0.3, 1)]
        H = pts[ConvexHull(pts).vertices]
        H = H - H.mean(0)
    else:
        t = np.sort(rng.random(nb)) * 2 * np.pi
        rad = np.exp(rough * np.sin(t * rng.integers(1, 4)) + 0.2 * rough * rng.normal(size=nb))
        H = np.stack([rad * np.cos(t), rad * np.sin(t)], 1) * [1, rng.uniform(0.4, 1)]
    m = len(H)
    P = np.concatenate([np.zeros((1, 2))] + [H * k / rings for k in range(1, rings + 1)]) * scale
    j = np.arange(m)
    F = [np.stack([np.zeros(m, int), 1 + j, 1 + (j + 1) % m], 1)]
    for k in range(1, rings):
        a, b = 1 + (k - 1) * m, 1 + k * m
        F += [np.stack([a + j, b + j, b + (j + 1) % m], 1), np.stack([a + j, b + (j + 1) % m, a + (j + 1) % m], 1)]
    return P, np.concatenate(F)


def l_shape(rng, scale):
    a, b = rng.uniform(0.2, 0.6, 2)
    P = np.array([[0, 0], [b, 0], [1, 0], [1, a], [b, a], [0, a], [b, 1], [0, 1]]) * scale
    return P, np.array([[0, 1, 4], [0, 4, 5], [1, 2, 3], [1, 3, 4], [5, 4, 6], [5, 6, 7]])


def synthetic(kind, n, seed=0):
    rng = np.random.default_rng(seed)
    make = {
        "convex": lambda s: star(rng, s, int(rng.integers(5, 30)), 3, convex=True),
        "L": lambda s: l_shape(rng, s),
        "star": lambda s: star(rng, s, 60, 4, rough=0.5),
    }
    kinds = ["convex", "L", "star"] if kind == "mixed" else [kind]
    return [make[kinds[i % len(kinds)]](np.exp(rng.normal(0, 0.6))) for i in range(n)]


def soup(m, seed=0):
    """The charts of a soup of m triangles: centres uniform in [0, 10]^3 (irrelevant to the
    charts), corners centre + N(0, 0.05), each triangle flattened isometrically, counter-clockwise."""
    rng = np.random.default_rng(seed)
    rng.uniform(0, 10, (m, 3))
    P = rng.normal(0, 0.05, (m, 3, 3))
    e1, e2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
    l1 = np.linalg.norm(e1, axis=1)
    a = np.sum(e2 * e1, axis=1) / l1
    b = np.linalg.norm(np.cross(e1, e2), axis=1) / l1
    F = np.array([[0, 1, 2]])
    return [(np.array([[0.0, 0.0], [l1[i], 0.0], [a[i], b[i]]]), F) for i in range(m)]


def xatlas_charts(path):
    """xatlas's charts of a mesh, each rescaled to its 3D area; and xatlas's own atlas."""
    import trimesh
    import xatlas
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = trimesh.load(path, process=False, force="mesh")
    V, F = np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)
    vmap, I, UV = xatlas.parametrize(V, F)
    I = I.astype(np.int64)
    n = len(UV)
    A = coo_matrix((np.ones(I.size), (I.ravel(), np.roll(I, 1, 1).ravel())), shape=(n, n))
    _, lab = connected_components(A, directed=False)
    charts = []
    for c in np.unique(lab[I[:, 0]]):
        vi, inv = np.unique(I[lab[I[:, 0]] == c], return_inverse=True)
        Fc, P, V3 = inv.reshape(-1, 3), UV[vi].astype(float), V[vmap[vi]]
        a3 = 0.5 * np.linalg.norm(np.cross(V3[Fc[:, 1]] - V3[Fc[:, 0]], V3[Fc[:, 2]] - V3[Fc[:, 0]]), axis=1).sum()
        d1, d2 = P[Fc[:, 1]] - P[Fc[:, 0]], P[Fc[:, 2]] - P[Fc[:, 0]]
        a2 = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]).sum()
        charts.append((P * np.sqrt(a3 / abs(a2)) if a2 else P, Fc))
    return charts, (UV.astype(float), I, lab[I[:, 0]])


def evaluate(charts, R, pad, strategy=None):
    t0, c0 = time.perf_counter(), time.process_time()
    placed, info = pack_charts(charts, R, pad, strategy=strategy)
    dt = time.perf_counter() - t0
    info["cpu_s"] = time.process_time() - c0  # steadier than wall time on a shared machine
    off = np.cumsum([0] + [len(p) for p in placed])
    F = np.concatenate([f + o for (_, f), o in zip(charts, off)])
    chart = np.repeat(np.arange(len(charts)), [len(f) for _, f in charts])
    rep = atlas_pixel_report(np.concatenate(placed), F, chart, R, pad)
    return dt, info, rep


def _large_mesh_files(cache):
    """The large meshes of benchmarks/atlas.py (spot subdivided twice, noisy torus, icosphere),
    written once into `cache`."""
    import atlas as atlas_bench

    d = cache / "large"
    if not d.is_dir():
        d.mkdir(parents=True)
        atlas_bench.large_meshes(str(d))
    return sorted(d.iterdir())


def real_chart_sets(cache, large=False, assets=False):
    """(group/name, charts, cleaned V, F) of every shared mesh with faces, charts cached; with
    `large` also the large meshes of benchmarks/atlas.py, with `assets` the low-poly game
    assets of shared/meshes/assets (segmented in this process: workers=1)."""
    from uvtool.atlas.pipeline import segment
    from uvtool.io import read_mesh
    from uvtool.topology.repair import clean_mesh, normalize_positions

    cache.mkdir(parents=True, exist_ok=True)
    groups = [(grp, sorted((SHARED_MESHES / grp).iterdir())) for grp in ("closed", "disk", "dirty")]
    if assets and (SHARED_MESHES / "assets").is_dir():
        groups.append(("assets", sorted((SHARED_MESHES / "assets").iterdir())))
    if large:
        groups.append(("large", _large_mesh_files(cache)))
    for grp, paths in groups:
        for p in paths:
            try:
                m = read_mesh(str(p))
                if m.F is None or len(m.F) == 0:
                    continue
                Vn, _, _ = normalize_positions(m.V)
                c = clean_mesh(Vn, m.F)
                dst = cache / f"{grp}__{p.name}.npz"
                if not dst.exists():
                    seg = segment(c.V, c.F, method="arap", flatten_options={"iterations": 10, "tol": 1e-3},
                                  workers=1)
                    np.savez(dst, n=len(seg.charts), **{f"uv{i}": ch.UV for i, ch in enumerate(seg.charts)},
                             **{f"f{i}": ch.F for i, ch in enumerate(seg.charts)})
            except Exception as exc:  # a mesh the pipeline cannot chart: listed, not packed
                print(f"<!-- {grp}/{p.name}: {type(exc).__name__}: {exc} -->", flush=True)
                continue
            with np.load(dst) as z:
                charts = [(z[f"uv{i}"], z[f"f{i}"]) for i in range(int(z["n"]))]
            yield f"{grp}/{p.name}", charts, c.V, c.F


def xatlas_utilization(V, F, R, pad):
    """xatlas's own atlas of (V, F), pixel-centre utilization on the R x R grid."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from uvtool.baselines.xatlas import run_xatlas

    res = run_xatlas(V, F, R, pad)
    UV, I = res["UV"], res["FUV"]
    A = coo_matrix((np.ones(I.size), (I.ravel(), np.roll(I, 1, 1).ravel())), shape=(len(UV), len(UV)))
    _, lab = connected_components(A, directed=False)
    return atlas_pixel_report(UV, I, lab[I[:, 0]], R, pad)["utilization"]


def real_table(R, pad, cache, with_xatlas, strategy=None, large=False, assets=False):
    print("| mesh | charts | faces | utilization | xatlas | time s | cpu s | scales tried | strategy | overlapping px |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    utils, wins, nx = [], 0, 0
    for name, charts, V, F in real_chart_sets(cache, large, assets):
        try:
            dt, info, rep = evaluate(charts, R, pad, strategy)
        except Exception as exc:  # e.g. a mesh whose charting left no chart: listed, not packed
            print(f"<!-- {name}: {type(exc).__name__}: {exc} -->", flush=True)
            continue
        xa = ""
        if with_xatlas:
            try:
                u = xatlas_utilization(V, F, R, pad)
                xa, nx, wins = f"{u:.3f}", nx + 1, wins + (rep["utilization"] >= u)
            except Exception as exc:
                xa = type(exc).__name__
        utils.append(rep["utilization"])
        print(f"| {name} | {len(charts)} | {sum(len(f) for _, f in charts)} | {rep['utilization']:.3f} | {xa} | "
              f"{dt:.2f} | {info['cpu_s']:.2f} | {info['trials']} | {info['strategy']} | {rep['overlapping_pixels']} |",
              flush=True)
    print(f"\nmedian utilization {np.median(utils):.3f} over {len(utils)} meshes"
          + (f"; at least xatlas's on {wins}/{nx}" if nx else "") + "\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--resolution", type=int, default=2048)
    ap.add_argument("--padding", type=int, default=4)
    ap.add_argument("--xatlas", action="store_true", help="also measure xatlas's own atlas of each mesh")
    ap.add_argument("--real-only", action="store_true", help="only the table of uvtool's charts")
    ap.add_argument("--strategy", choices=["grid", "skyline", "rows"],
                    help="force a placement strategy (default: by chart count)")
    ap.add_argument("--cache", default="/tmp/uvtool-pack-charts", help="directory of the cached chart sets")
    ap.add_argument("--large", action="store_true", help="also the large meshes of benchmarks/atlas.py (369k to 1M faces)")
    ap.add_argument("--assets", action="store_true", help="also the low-poly game assets of shared/meshes/assets")
    args = ap.parse_args()
    R, pad = args.resolution, args.padding
    import pathlib

    print(f"resolution {R}, padding {pad}\n")
    real_table(R, pad, pathlib.Path(args.cache), args.xatlas, args.strategy, args.large, args.assets)
    if args.real_only:
        return
    sets = []
    for name in ["fandisk.obj", "kitten-genus1.obj", "rocker-arm.obj", "armadillo.obj"]:
        p = SHARED_MESHES / "closed" / name
        if p.exists():
            charts, (UV, I, lab) = xatlas_charts(p)
            xa = atlas_pixel_report(UV, I, lab, R, 0)["utilization"]
            sets.append((f"xatlas charts: {name}", charts, f"{xa:.3f}"))
    for kind in ["convex", "L", "star", "mixed"]:
        for n in (30, 200):
            sets.append((f"{kind} x{n}", synthetic(kind, n), ""))
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    disk = np.r_[[[0, 0]], np.stack([np.cos(t), np.sin(t)], 1)], np.array([[0, 1 + i, 1 + (i + 1) % 400] for i in range(400)])
    sets.append(("round disk", [disk], ""))
    rng = np.random.default_rng(3)
    sets.append(("2000 stars", [star(rng, np.exp(rng.normal(0, 0.5)), 40, 6, 0.15) for _ in range(2000)], ""))
    for m in (1000, 5000, 20000):
        sets.append((f"soup x{m}", soup(m), ""))
    print("| chart set | charts | faces | utilization | xatlas own atlas | overlapping px | time s | scales tried | strategy |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, charts, xa in sets:
        dt, info, rep = evaluate(charts, R, pad, args.strategy)
        nf = sum(len(f) for _, f in charts)
        print(f"| {name} | {len(charts)} | {nf} | {rep['utilization']:.3f} | {xa} | {rep['overlapping_pixels']} | "
              f"{dt:.2f} | {info['trials']} | {info['strategy']} |", flush=True)


if __name__ == "__main__":
    main()
