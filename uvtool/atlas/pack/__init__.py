"""Packing of charts into the unit square at one texel density, with a pixel-exact padding.

Each chart is rotated (no reflection) and translated; all charts share one uniform scale
``s`` (texels per 3D unit), so texel density is equal across charts. The guarantee is at
pixel level: on the ``R x R`` grid of `resolution`, no pixel conservatively covered by one
chart (`uvtool.raster.coverage.conservative_pixels`) lies within `padding` pixels (Chebyshev
distance) of a pixel covered by another chart, and every chart stays `border` pixels from
the atlas border. Padding is between charts: the atlas border is no chart, and a chart may touch it (``border=0``, the default; as xatlas):
atlas textures are sampled clamp-to-edge (a UV outside the chart never wraps to the opposite
side), so a border texel bleeds into nothing. For textures sampled with wrapping, pass
``border=ceil(padding / 2)``: two charts at opposite borders are then ``padding`` apart
across the seam, and every chart keeps that distance from the border.

Modules
-------
footprint
    The charts prepared once (each turned to its minimum-area bounding rectangle) and
    their footprints at a trial scale: the pixels or cells they cover conservatively,
    dilated by ``r = ceil(padding / 2)`` (two disjoint footprints are more than
    ``2r >= padding`` pixels apart).
grid
    Placement on an occupancy grid (at most `uvtool.atlas.pack.search.GRID_MAX_CHARTS`
    charts), by an exact best-first search over orientations and offsets (compiled:
    `uvtool.atlas.pack.compiled`).
skyline
    Placement by drops onto a skyline, chart by chart (`strategy="skyline"`: looser and, with
    the compiled grid search, slower than the grid).
rows
    Placement of whole rows of footprints onto a skyline (very many charts: soups), vectorized
    over the charts, with a scale search of few trials.
search
    `pack_charts`: the strategy by the chart count, the search of the common scale, the
    other placement configurations (polish) and the final transform.

All strategies share everything else (footprint pieces, orientations, scale search, final
transform). Integer (cell) offsets keep every footprint exact.
"""

from .footprint import ChartArrays
from .search import pack_chart_arrays, pack_charts

__all__ = ["ChartArrays", "pack_chart_arrays", "pack_charts"]
