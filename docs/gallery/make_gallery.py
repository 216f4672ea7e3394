"""Build the UV gallery: one PNG per shared mesh (checker render | UV layout) and README.md.

Every mesh in ``<meshes>/closed`` and ``<meshes>/disk`` (default ``<repo>/../shared/meshes``,
or ``$UVTOOL_SHARED_MESHES``, or ``--meshes DIR``) is unwrapped with uvtool's defaults
(`uvtool.jobs.unwrap.unwrap_file`: a single disk is flattened as one chart, anything else goes
through the atlas pipeline), written to a temporary folder, read back and drawn:

* left: `uvtool.render.scene.render_mesh`, one perspective view, the checkerboard seen
  through the UVs;
* right: `uvtool.render.layout.layout_image`, the unit UV square with the same checkerboard,
  chart outlines in black (and the UV wireframe when the faces are big enough to see).

Both tiles use the same checker density, chosen per mesh so that about
`SQUARES_ACROSS` squares span the mesh's largest bounding-box side in the render (from the
report's ``uv.scale``, UV length per unit of model length), rounded and clamped to
[`CHECKER_MIN`, `CHECKER_MAX`] squares per unit of UV (`CHECKER` overrides it per mesh).
Up axis and view can be set per mesh in `UP` and `VIEW`.

Statistics of every mesh drawn so far are kept in ``gallery.json`` beside this script, so
``--only NAME ...`` redraws some meshes and still writes the full table. Run from the repo:

    .venv/bin/python docs/gallery/make_gallery.py [--only NAME ...] [--size 256]
"""

import argparse
import json
import os
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(REPO))  # the checkout's uvtool, even without an installed package

from uvtool.io import read_mesh  # noqa: E402
from uvtool.io.image import write_image  # noqa: E402
from uvtool.render.layout import layout_image  # noqa: E402
from uvtool.render.scene import render_mesh  # noqa: E402
from uvtool.jobs.unwrap import unwrap_file  # noqa: E402

GROUPS = ("closed", "disk")
EXTENSIONS = (".obj", ".off", ".ply", ".stl", ".glb", ".gltf")
STATS = HERE / "gallery.json"

#: checker squares across the mesh's largest side in the render
SQUARES_ACROSS = 12
CHECKER_MIN, CHECKER_MAX = 8, 48
#: squares per unit of UV for meshes the rule above does not suit
CHECKER = {
    # a Hilbert-curve strip on a cylinder, about 1/20 of the height wide: 12 squares across the
    # height would be wider than the strip
    "hilbert": 240,
}
#: draw the UV wireframe only when the layout has at least this many pixels per face
WIRE_PIXELS_PER_FACE = 30

#: up axis per mesh (default "y"; every mesh of the shared set renders upright with Y up)
UP = {}
#: view per mesh (default "three-quarter", i.e. azimuth 35, elevation 25): a name of
#: `uvtool.render.camera.VIEWS` or (azimuth, elevation) in degrees
VIEW = {
    "armadillo": (20.0, 10.0),  # the default shows mostly its shell and the side of its head
    "rocker-arm": (70.0, 30.0),  # through the hole of the arm's pivot
}
#: remarks printed under a mesh's image in README.md
NOTES = {
    "hilbert": "A thick Hilbert curve wrapped on a cylinder: a strip about 0.16 wide (for a height of "
               "3.3) whose arms leave gaps, white in the render. It is one disk, so it is flattened as one "
               "chart: a long, thin, nearly isometric strip, which the packer turns along the diagonal of "
               "the square; hence the very low utilization and a layout that shows little more than a line. "
               "The checker is denser here (240) so that squares fit across the strip.",
    "annulus": "Two boundary loops, so not a disk: the atlas pipeline cuts it into two charts.",
    "beetle-11holes": "Eleven holes (windows, wheel arches), so it goes through the atlas pipeline.",
}


def mesh_files(root, only=None):
    """(group, name, path) of every mesh under root/closed and root/disk, sorted by name."""
    out = []
    for group in GROUPS:
        folder = root / group
        if not folder.is_dir():
            continue
        for p in sorted(folder.iterdir()):
            if p.suffix.lower() in EXTENSIONS and p.is_file():
                out.append((group, p.stem, p))
    if only:
        known = {name for _, name, _ in out}
        missing = [n for n in only if n not in known]
        if missing:
            raise SystemExit(f"unknown mesh name(s): {', '.join(missing)} (known: {', '.join(sorted(known))})")
        out = [t for t in out if t[1] in only]
    return out


def checker_density(name, rep, V):
    """Squares per unit of UV: about SQUARES_ACROSS squares over the mesh's largest side."""
    if name in CHECKER:
        return CHECKER[name]
    scale = (rep.get("uv") or {}).get("scale")
    extent = float(np.max(V.max(axis=0) - V.min(axis=0)))
    if not scale or not extent > 0:
        return 16
    return int(np.clip(round(SQUARES_ACROSS / (scale * extent)), CHECKER_MIN, CHECKER_MAX))


def draw(name, path, work, size):
    """Unwrap, render and lay out one mesh; write docs/gallery/<name>.png; return its row."""
    out_obj = work / f"{name}.obj"
    t0 = time.perf_counter()
    rep = unwrap_file(path, out_obj, report=None, layout=None, heatmap=None, image_size=size)
    t_unwrap = time.perf_counter() - t0
    mesh = read_mesh(out_obj, with_uv=True)
    checker = checker_density(name, rep, mesh.V)
    up = UP.get(name, "y")
    view = VIEW.get(name, "three-quarter")
    t0 = time.perf_counter()
    img, rinfo = render_mesh(mesh.V, mesh.F, mesh.UV, mesh.FUV, size, size, views=(view,),
                             checker=checker, up=up, aa=2)
    wire = size * size / max(len(mesh.F), 1) >= WIRE_PIXELS_PER_FACE
    lay, linfo = layout_image(mesh.V, mesh.F, mesh.UV, mesh.FUV, size=size, background="checker",
                              checker=checker, aa=2, wireframe=wire)
    t_render = time.perf_counter() - t0
    png = HERE / f"{name}.png"
    write_image(png, np.concatenate([img, lay], axis=1))
    out_obj.unlink()
    m = rep["metrics"]
    return {
        "name": name, "file": path.name, "faces": rep["mesh"]["faces"], "mode": rep["mode"],
        "method": rep["method"], "charts": rep["charts"], "stretch_l2": m.get("stretch_l2"),
        "utilization": rep["utilization"], "unwrap_s": round(t_unwrap, 2), "render_s": round(t_render, 2),
        "checker": checker, "up": up, "view": view if isinstance(view, str) else list(view),
        "wireframe": wire, "covered_pixels": rinfo["covered_pixels"], "layout_covered": linfo["covered_pixels"],
        "flipped": linfo["flipped"], "overlap_pixels": linfo.get("overlap_pixels"),
        "image": png.name, "image_bytes": png.stat().st_size, "size": size,
    }


def _f(x, fmt):
    return "-" if x is None else format(x, fmt)


HEADER = ("name", "faces", "mode", "charts", "L2 stretch", "utilization", "unwrap s", "render s")


def table_rows(rows):
    return [(r["name"], f"{r['faces']:,}", r["mode"], str(r["charts"]), _f(r["stretch_l2"], ".3f"),
             _f(r["utilization"], ".1%"), _f(r["unwrap_s"], ".1f"), _f(r["render_s"], ".2f")) for r in rows]


def print_table(rows):
    cells = [HEADER] + table_rows(rows)
    w = [max(len(c[i]) for c in cells) for i in range(len(HEADER))]
    for k, c in enumerate(cells):
        print("  ".join(s.ljust(w[i]) if i in (0, 2) else s.rjust(w[i]) for i, s in enumerate(c)))
        if k == 0:
            print("  ".join("-" * x for x in w))


def write_readme(rows, size, version):
    closed = [r for r in rows if r["group"] == "closed"]
    disk = [r for r in rows if r["group"] == "disk"]

    def methods(mode):
        return ", ".join(sorted({r["method"] for r in rows if r["mode"] == mode})) or "-"

    intro = (
        "Every mesh of the shared test set (`../shared/meshes/closed` and `../shared/meshes/disk`), "
        f"unwrapped with uvtool {version}'s defaults (`uvtool.jobs.unwrap.unwrap_file`): a single disk is "
        f"flattened as one chart ({methods('disk')}); closed meshes, and open ones that are not one disk, "
        f"go through the atlas pipeline ({methods('atlas')} charts, packed into the unit square at "
        "2048 px with 4 px padding). Each image shows, left, a perspective render with the checkerboard "
        "seen through the UVs (`uvtool.render.scene.render_mesh`, 2x2 anti-aliasing) and, right, the UV "
        "layout over the same checkerboard (`uvtool.render.layout.layout_image`, u to the right and v up; "
        "chart outlines in black, the UV wireframe only where faces are big enough to see; flipped faces "
        f"would be magenta and pixels covered by two charts red). Tiles are {size} px a side.",
        "Both tiles use the same checker density, chosen per mesh so that about "
        f"{SQUARES_ACROSS} squares span the mesh's largest side: `{SQUARES_ACROSS} / (uv.scale x extent)` "
        f"squares per unit of UV, rounded and clamped to {CHECKER_MIN}-{CHECKER_MAX}, where `uv.scale` is "
        "the report's UV length per unit of model length and `extent` the largest side of the bounding "
        f"box ({', '.join(sorted(CHECKER)) or 'no'} excepted, see below). Where the "
        "squares look square and of one size, the distortion is low.",
        "`--size N` changes the tile size, `--meshes DIR` the mesh folder; the statistics of every mesh "
        "are kept in `gallery.json`. Times are wall-clock seconds on a 2-core machine: *unwrap* is the "
        "whole `unwrap_file` call (read, repair, flatten, pack, measure, write), *render* the render plus "
        "the layout image. *L2 stretch* is the Sander et al. stretch of `uvtool stats`, normalized by "
        "the total areas (1 is ideal); *utilization* the fraction of the 2048 x 2048 texture's pixels "
        "covered by charts; *checker* the squares per unit of UV.",
    )
    wrap = [textwrap.fill(t, 100, break_on_hyphens=False, break_long_words=False) for t in intro]
    lines = [
        "# Gallery", "", wrap[0], "", wrap[1], "",
        "Regenerate (under two minutes; the unwrapped OBJs go to a temporary folder and are deleted):",
        "",
        "```sh",
        ".venv/bin/python docs/gallery/make_gallery.py                     # every mesh",
        ".venv/bin/python docs/gallery/make_gallery.py --only spot fandisk  # redraw some (table kept)",
        "```",
        "", wrap[2], "",
    ]
    for title, group in (("Closed meshes (`closed/`)", closed), ("Open meshes (`disk/`)", disk)):
        if not group:
            continue
        lines += [f"## {title}", "", "| " + " | ".join(HEADER) + " | checker |",
                  "|" + "|".join(["---"] + ["--:"] + ["---"] + ["--:"] * 6) + "|"]
        for r, cells in zip(group, table_rows(group)):
            lines.append("| " + " | ".join(cells) + f" | {r['checker']} |")
        lines.append("")
        for r in group:
            extra = f"{r['faces']:,} faces, {r['mode']} ({r['method']}), {r['charts']} chart" + \
                    ("s" if r["charts"] != 1 else "") + f", L2 stretch {_f(r['stretch_l2'], '.3f')}, " + \
                    f"utilization {_f(r['utilization'], '.1%')}, checker {r['checker']}"
            lines += [f"### {r['name']}", "", extra + "."]
            if r["name"] in NOTES:
                lines += ["", NOTES[r["name"]]]
            lines += ["", f"![{r['name']}]({r['image']})", ""]
    (HERE / "README.md").write_text("\n".join(lines))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--meshes", type=Path, default=None,
                    help="folder with closed/ and disk/ (default: $UVTOOL_SHARED_MESHES or <repo>/../shared/meshes)")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="redraw only these meshes (file names without extension)")
    ap.add_argument("--size", type=int, default=256, help="tile size in pixels (default 256; the PNG is 2N x N)")
    ap.add_argument("--work", type=Path, default=None, help="folder for the unwrapped OBJs (default: a temporary one)")
    args = ap.parse_args(argv)
    root = args.meshes or Path(os.environ.get("UVTOOL_SHARED_MESHES") or REPO.parent / "shared" / "meshes")
    if not any((root / g).is_dir() for g in GROUPS):
        print(f"no meshes: {root}/closed and {root}/disk are missing; nothing to do")
        return 0
    todo = mesh_files(root, args.only)
    old = {}
    if STATS.is_file():
        old = {r["name"]: r for r in json.loads(STATS.read_text())["meshes"]}
    if not args.only:
        old = {}
    import uvtool

    work_ctx = tempfile.TemporaryDirectory(prefix="uvtool-gallery-") if args.work is None else None
    work = Path(work_ctx.name) if work_ctx else args.work
    work.mkdir(parents=True, exist_ok=True)
    try:
        for i, (group, name, path) in enumerate(todo, 1):
            print(f"[{i}/{len(todo)}] {group}/{path.name} ...", flush=True)
            row = draw(name, path, work, args.size)
            row["group"] = group
            old[name] = row
            print(f"    {row['mode']}, {row['charts']} charts, L2 {_f(row['stretch_l2'], '.3f')}, "
                  f"checker {row['checker']}, unwrap {row['unwrap_s']:.1f} s, render {row['render_s']:.2f} s, "
                  f"{row['image_bytes'] / 1024:.0f} kB", flush=True)
    finally:
        if work_ctx:
            work_ctx.cleanup()
    order = {g: k for k, g in enumerate(GROUPS)}
    rows = sorted(old.values(), key=lambda r: (order.get(r["group"], 9), r["name"]))
    STATS.write_text(json.dumps({"uvtool_version": uvtool.__version__, "meshes": rows}, indent=1) + "\n")
    write_readme(rows, args.size, uvtool.__version__)
    print()
    print_table(rows)
    total = sum((HERE / r["image"]).stat().st_size for r in rows if (HERE / r["image"]).is_file())
    print(f"\n{len(rows)} images, {total / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
