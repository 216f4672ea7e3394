"""`uvtool bake`."""

import logging

import click

from ..bake.maps import MAP_CHANNELS
from ..rays.registry import RAY_BACKENDS
from .options import JSON, REPORT, RESOLUTION, print_json, verbosity

log = logging.getLogger("uvtool")


def _maps(ctx, param, value):
    names = [m.strip() for m in value.split(",") if m.strip()]
    bad = [m for m in names if m not in MAP_CHANNELS]
    if bad or not names:
        raise click.BadParameter(f"{bad[0] if bad else value!r} is not a map; use a comma-separated list of "
                                 f"{', '.join(MAP_CHANNELS)}")
    return names


@click.command()
@click.argument("high", type=click.Path(dir_okay=False))
@click.argument("low", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "outdir", required=True, type=click.Path(file_okay=False), metavar="OUTDIR",
              help="Folder of the maps (OUTDIR/<map>.<format>), made if missing.")
@click.option("--maps", default="normal", show_default=True, callback=_maps, metavar="LIST",
              help=f"Comma-separated maps: {', '.join(MAP_CHANNELS)}.")
@RESOLUTION
@click.option("--max-distance", type=click.FloatRange(0, min_open=True), default=None, metavar="D",
              help="Ray reach either side of LOW, in model units [default: 5% of LOW's bounding-box diagonal].")
@click.option("--cage", type=click.Path(dir_okay=False), default=None, metavar="MESH",
              help="LOW pushed outwards (same vertices and faces): rays go from it through LOW instead.")
@click.option("--dilate", "dilation", type=click.IntRange(0, 1024), default=None, metavar="TEXELS",
              help="Gutter: texels each map grows outward from its charts [default: resolution/128, at least 4].")
@click.option("--format", "fmt", type=click.Choice(["png", "tif", "exr"]), default="png", show_default=True,
              help="Image format: PNG/TIFF 8 or 16 bits, EXR float.")
@click.option("--bits", type=click.Choice(["8", "16"]), default="8", show_default=True, help="PNG/TIFF depth.")
@click.option("--ao-rays", type=click.IntRange(1, 4096), default=32, show_default=True,
              help="Hemisphere rays per texel of the ao map.")
@click.option("--ao-distance", type=click.FloatRange(0, min_open=True), default=None, metavar="D",
              help="Occluder reach of the ao map [default: a quarter of HIGH's bounding-box diagonal].")
@click.option("--rays", type=click.Choice(list(RAY_BACKENDS)), default=None,
              help="Ray backend [default: embree where installed, else numpy]: " + RAY_BACKENDS.help())
@REPORT
@JSON
@verbosity
def bake(high, low, outdir, maps, resolution, max_distance, cage, dilation, fmt, bits, ao_rays, ao_distance, rays,
         report, as_json):
    """Bake HIGH (a detailed mesh) into the texture atlas of LOW (a mesh with UVs).

    For every texel LOW's atlas covers, a ray along LOW's interpolated normal (both ways, the
    nearest hit within --max-distance; or from --cage through LOW) finds HIGH, whose normal,
    position, distance, occlusion or part id is stored. Tangent-space normals are in LOW's
    MikkTSpace frame (glTF's convention: +Y up in the image); every map is dilated into the
    gutters. See docs/bake.md."""
    from ..jobs.bake import bake_files

    rep = bake_files(high, low, outdir, maps=maps, resolution=resolution, max_distance=max_distance, cage=cage,
                     dilation=dilation, fmt=fmt, bits=int(bits), ao_rays=ao_rays, ao_distance=ao_distance, rays=rays,
                     report=report)
    log.info("%s -> %s: %d texels, %d misses, %.2f s", high, outdir, rep["texels"], rep["misses"],
             rep["timings"]["total"])
    for n in rep["notes"]:
        log.warning("%s", n)
    print_json(rep, as_json)
