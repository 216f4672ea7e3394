"""`uvtool checker-render`, `uvtool checker-texture` and `uvtool layout`."""

import logging

import click

from ..metrics.registry import FACE_METRICS
from .options import INPUT, JSON, REPORT, output_option, print_json, verbosity

log = logging.getLogger("uvtool")


def _size(ctx, param, value):
    """``N`` or ``WxH`` in pixels."""
    try:
        parts = [int(p) for p in str(value).lower().split("x")]
    except ValueError:
        parts = []
    if len(parts) == 1:
        parts = parts * 2
    if len(parts) != 2 or min(parts) < 8 or max(parts) > 16384:
        raise click.BadParameter(f"{value!r}: use N or WxH, 8 to 16384 pixels a side")
    return tuple(parts)


def _color(ctx, param, value):
    from ..errors import InputError
    from ..render.colors import parse_color

    try:
        return parse_color(value)
    except InputError as exc:
        raise click.BadParameter(exc.message) from None


_checker = click.option("--checker", type=click.FloatRange(0, 4096, min_open=True), default=16,
                        show_default=True, metavar="N", help="Checker squares per unit of texture coordinate.")
_aa = click.option("--aa", type=click.IntRange(1, 8), default=2, show_default=True,
                   help="Anti-aliasing: samples per pixel along each axis (1: none).")
_range = click.option("--range", "value_range", type=float, nargs=2, default=None, metavar="LO HI",
                      help="Colour-bar range of the metric (default: from its values, clamped at the "
                           "0.5th/99.5th percentiles).")


def _done(rep, as_json):
    log.info("%s written in %.3f s", rep["output"], rep["timings"]["total"])
    print_json(rep, as_json)


@click.command("checker-render")
@INPUT
@output_option("image")
@click.option("--size", default="1024", callback=_size, show_default=True, metavar="N|WxH",
              help="Image size in pixels (several views share it as a grid).")
@click.option("--view", "views", multiple=True, default=("three-quarter",), show_default=True, metavar="VIEW",
              help="front, back, side (=right), left, top, bottom, three-quarter, AZIMUTH,ELEVATION in "
                   "degrees, or grid (front, side, top, three-quarter). Repeat for a grid of views.")
@_checker
@click.option("--color-by", type=click.Choice(list(FACE_METRICS)), default=None,
              help="Colour faces by a metric instead of the checker (with a colour bar; flipped faces "
                   "in magenta).")
@_range
@click.option("--background", default="white", callback=_color, show_default=True, metavar="COLOUR",
              help="#rrggbb, r,g,b or a name.")
@_aa
@click.option("--up", type=click.Choice(["y", "z"]), default="y", show_default=True, help="The mesh's up axis.")
@click.option("--ortho", is_flag=True, help="Orthographic projection instead of perspective.")
@click.option("--fov", type=click.FloatRange(1, 120), default=30.0, show_default=True,
              help="Vertical field of view in degrees (perspective).")
@click.option("--flat", is_flag=True, help="Flat shading (face normals) instead of smooth.")
@click.option("--texture", type=click.Path(dir_okay=False), default=None, metavar="IMAGE",
              help="Colour the mesh with this image through its UVs instead of the checkerboard.")
@click.option("--normal-map", type=click.Path(dir_okay=False), default=None, metavar="IMAGE",
              help="Shade with this tangent-space normal map (uvtool bake's: MikkTSpace frames of the "
                   "mesh's normals, +Y up).")
@REPORT
@JSON
@verbosity
def checker_render(input_path, output, size, views, checker, color_by, value_range, background, aa, up, ortho,
                   fov, flat, texture, normal_map, report, as_json):
    """Render a mesh with UVs: a checkerboard through its UVs (or faces coloured by a metric),
    headlight-shaded, auto-framed. The format follows OUT's extension (PNG, JPEG, TIFF, EXR)."""
    from ..jobs.images import checker_render_file

    rep = checker_render_file(input_path, output, size=size, views=views, checker=checker, color_by=color_by,
                              value_range=value_range, background=background, aa=aa, up=up, ortho=ortho,
                              fov=fov, shading="flat" if flat else "smooth", texture=texture,
                              normal_map=normal_map, report=report)
    _done(rep, as_json)


@click.command("checker-texture")
@output_option("image")
@click.option("--size", default="1024", callback=_size, show_default=True, metavar="N|WxH",
              help="Image size in pixels.")
@_checker
@click.option("--lines", is_flag=True, help="Darken the pixel rows and columns between squares.")
@REPORT
@JSON
@verbosity
def checker_texture(output, size, checker, lines, report, as_json):
    """Write a checkerboard texture image (the pattern checker-render draws through the UVs)."""
    from ..jobs.images import checker_texture_file

    _done(checker_texture_file(output, size=size, checker=checker, lines=lines, report=report), as_json)


@click.command("layout")
@INPUT
@output_option("image")
@click.option("--size", type=click.IntRange(8, 16384), default=1024, show_default=True,
              help="Side of the texture square in pixels.")
@click.option("--background", type=click.Choice(["checker", "heatmap", "plain"]), default="checker",
              show_default=True, help="Fill of the faces: checkerboard, a metric (--color-by), or grey.")
@click.option("--color-by", type=click.Choice(list(FACE_METRICS)), default=FACE_METRICS.default, show_default=True,
              help="Metric of the heatmap background.")
@_range
@_checker
@_aa
@click.option("--no-wireframe", is_flag=True, help="Draw only the chart outlines, not every UV edge.")
@REPORT
@JSON
@verbosity
def layout(input_path, output, size, background, color_by, value_range, checker, aa, no_wireframe, report,
           as_json):
    """Write an image of a mesh's UV layout: charts over the checker or a heatmap, with the
    wireframe and chart outlines; flipped faces in magenta, pixels two charts cover in red."""
    from ..jobs.images import layout_file

    rep = layout_file(input_path, output, size=size, background=background, color_by=color_by, checker=checker,
                      value_range=value_range, aa=aa, wireframe=not no_wireframe, report=report)
    if rep.get("overlap_pixels"):
        log.warning("%s: %d pixels covered by two charts", input_path, rep["overlap_pixels"])
    _done(rep, as_json)
