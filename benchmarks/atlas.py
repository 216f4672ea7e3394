"""Atlas unwrapping: uvtool against xatlas, same meshes, same run, same metrics.

Runs `uvtool.jobs.compare.compare_file` (uvtool's default `unwrap`, then
``unwrap --method xatlas`` with xatlas 0.0.11's default chart and pack options
in a subprocess) at resolution 2048 and padding 4 on:

- every mesh in ``../shared/meshes/closed``, ``disk`` and ``dirty`` (or
  ``$UVTOOL_SHARED_MESHES``), those without usable triangles are listed as
  errors for both tools;
- synthetic large meshes, written to a temporary folder: ``spot.obj``
  subdivided twice with `trimesh.remesh.subdivide` (368,992 faces), a noisy
  torus of 1,000,000 faces, and an icosphere of 81,920 faces (xatlas
  crashes on it);

- with ``--soups 1000,5000,...``: triangle soups (m separate triangles, centres uniform in
  [0, 10]^3, corners centre + N(0, 0.05), seed 0: the reproducer of the soup issue), every
  triangle its own chart (uvtool's row packer from 1000 charts on);

and prints the compare table, then a summary of the atlas targets:
speed ratio on meshes over 100k faces, utilization against xatlas, median
utilization and L2 stretch, chart counts on the scanned meshes.

``time s``: the computation alone (uvtool: repair + segmentation + packing;
xatlas: its own call timed inside the worker). Single runs (the big meshes
take minutes with xatlas). Usage::

    python benchmarks/atlas.py [--only NAME ...] [--no-large] [--atlas] [--soups SIZES] [--json FILE]
"""

import argparse
import json
import os
import statistics
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from common import SHARED_MESHES, machine_header  # noqa: E402

from uvtool.jobs.compare import compare_file, format_markdown  # noqa: E402

SCANNED = ("bff-face.obj", "mountain.obj", "armadillo.obj", "camelhead.off")


def shared_meshes():
    out = []
    for sub in ("closed", "disk", "dirty"):
        d = SHARED_MESHES / sub
        if d.is_dir():
            out += sorted(str(p) for p in d.iterdir() if p.suffix.lower() in (".obj", ".off", ".ply", ".stl"))
    return out


def noisy_torus(n_major, n_minor, noise=0.0025, seed=0):
    """Torus grid with 2 * n_major * n_minor faces and Gaussian radial noise (sigma relative to the tube
    radius; 0.0025 is a fifth of the edge length at n_minor = 500, like a scan)."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    u, v = 2 * np.pi * i / n_major, 2 * np.pi * j / n_minor
    r = 0.3 * (1 + noise * rng.standard_normal(u.shape))
    V = np.stack([(1 + r * np.cos(v)) * np.cos(u), (1 + r * np.cos(v)) * np.sin(u), r * np.sin(v)], -1).reshape(-1, 3)
    a = (i * n_minor + j).ravel()
    b = (((i + 1) % n_major) * n_minor + j).ravel()
    c = (((i + 1) % n_major) * n_minor + (j + 1) % n_minor).ravel()
    d = (i * n_minor + (j + 1) % n_minor).ravel()
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return V, F


def large_meshes(tmp):
    import trimesh

    from uvtool.io import read_mesh, write_ply

    out = []
    spot = SHARED_MESHES / "closed" / "spot.obj"
    if spot.is_file():
        m = read_mesh(spot)
        V, F = m.V, m.F
        for _ in range(2):
            V, F = trimesh.remesh.subdivide(V, F)
        p = os.path.join(tmp, f"spot-subdiv2-{len(F)}.ply")
        write_ply(p, V, F)
        out.append(p)
    V, F = noisy_torus(1000, 500)
    p = os.path.join(tmp, f"noisy-torus-{len(F)}.ply")
    write_ply(p, V, F)
    out.append(p)
    ico = trimesh.creation.icosphere(subdivisions=6)
    p = os.path.join(tmp, f"icosphere-{len(ico.faces)}.ply")
    write_ply(p, np.asarray(ico.vertices), np.asarray(ico.faces))
    out.append(p)
    return out


def soup_meshes(tmp, sizes):
    """Triangle soups of the given sizes written as OBJ into `tmp` (see the module docstring)."""
    from uvtool.io import write_obj

    out = []
    for m in sizes:
        rng = np.random.default_rng(0)
        C = rng.uniform(0, 10, (m, 3))
        V = (C[:, None, :] + rng.normal(0, 0.05, (m, 3, 3))).reshape(-1, 3)
        p = os.path.join(tmp, f"soup-{m}.obj")
        write_obj(p, V, np.arange(3 * m).reshape(m, 3))
        out.append(p)
    return out


def faces_of(res):
    return res.get("faces")


def summary(results):
    lines = []
    ok = [r for r in results if not r["rows"][0]["error"]]
    both = [r for r in ok if not r["rows"][1]["error"]]
    big = [r for r in ok if r["faces"] > 100_000]
    for r in big:
        u, x = r["rows"]
        ratio = (x["time_s"] / u["time_s"]) if not x["error"] else None
        lines.append(f"- {os.path.basename(r['input'])} ({r['faces']} faces): uvtool {u['time_s']:.1f} s, "
                     + (f"xatlas {x['time_s']:.1f} s, xatlas/uvtool {ratio:.1f}x" if ratio else f"xatlas: {x['error']}"))
    util = [r["rows"][0]["utilization"] for r in ok]
    at_least = [r for r in both if r["rows"][0]["utilization"] >= r["rows"][1]["utilization"] - 1e-9]
    l2 = [r["rows"][0]["stretch_l2"] for r in ok if r["rows"][0]["stretch_l2"] is not None]
    lines.append(f"- utilization >= xatlas's on {len(at_least)}/{len(both)} meshes where both ran "
                 f"({100 * len(at_least) / max(len(both), 1):.0f}%)")
    lines.append(f"- median utilization {statistics.median(util):.3f} (xatlas "
                 f"{statistics.median([r['rows'][1]['utilization'] for r in both]):.3f}) over {len(util)} meshes")
    lines.append(f"- median L2 stretch {statistics.median(l2):.4f} (xatlas: "
                 f"{statistics.median([r['rows'][1]['stretch_l2'] for r in both if r['rows'][1]['stretch_l2']] or [float('nan')]):.4f})")
    for r in ok:
        if os.path.basename(r["input"]) in SCANNED:
            u, x = r["rows"]
            lines.append(f"- charts on {os.path.basename(r['input'])}: uvtool {u['charts']}, xatlas "
                         f"{x['charts'] if not x['error'] else x['error']}")
    for key in ("flipped", "overlapping_pixels", "mirrored_charts"):
        lines.append(f"- uvtool {key}: total {sum(r['rows'][0][key] or 0 for r in ok)}; xatlas total "
                     f"{sum(r['rows'][1][key] or 0 for r in both)}")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="substrings of mesh names to run")
    ap.add_argument("--no-large", action="store_true", help="skip the synthetic large meshes")
    ap.add_argument("--atlas", action="store_true", help="uvtool in atlas mode on disks too")
    ap.add_argument("--xatlas-timeout", type=float, default=900)
    ap.add_argument("--soups", help="comma-separated sizes of triangle soups to add (e.g. 1000,5000,20000)")
    ap.add_argument("--json", help="write all results as JSON")
    args = ap.parse_args()
    from uvtool.io import read_mesh

    print("\n".join(machine_header(("xatlas",))))
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        paths = shared_meshes() + ([] if args.no_large else large_meshes(tmp))
        if args.soups:
            paths += soup_meshes(tmp, [int(x) for x in args.soups.split(",")])
        if args.only:
            paths = [p for p in paths if any(s in os.path.basename(p) for s in args.only)]
        for p in paths:
            try:
                nf = len(read_mesh(p).F)
            except Exception:  # noqa: BLE001 (an unreadable mesh is a row with errors)
                nf = 0
            res = compare_file(p, atlas=args.atlas, xatlas_timeout=args.xatlas_timeout)
            res["faces"] = nf
            results.append(res)
            print("\n".join(format_markdown([res]).splitlines()[2:]), flush=True)
    print()
    print(format_markdown(results))
    print(summary(results))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=2)


if __name__ == "__main__":
    main()
