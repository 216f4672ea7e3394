"""Lightmap atlases: charts on the texel grid of the lightmap's (minimum) resolution.

Game engines bake lightmaps at a resolution chosen per object and want every chart at least a
few texels from the others there (bleeding), and chart corners on the texel grid (no half-lit
texels along straight edges). `snap_to_texels` moves a packed atlas onto the grid: each chart
first by a translation that puts the lower-left corner of its box on a grid point (corners: a
texel's corner; centres: a texel's centre), then vertex by vertex to the nearest grid point,
where that keeps every triangle of the chart counter-clockwise with positive area and its
boundary free of crossings (else the chart keeps the translation alone). A translation or a
vertex moves by at most half a texel per axis, so a chart's conservatively covered pixels grow
by at most one texel on each side: an atlas packed with ``padding + SNAP_MARGIN`` texels keeps
``padding`` after snapping (the job packs so, and checks the result at ``padding``).
Charts are packed axis-aligned already (`uvtool.atlas.pack`: each chart turned to its best
rectangle, then only by quarter turns).
"""

import numpy as np

from ..geometry.measures import signed_doublearea_2d
from ..metrics.distortion import boundary_self_intersections

#: texels of padding the packing adds for the snap (two charts each grow by one toward the other)
SNAP_MARGIN = 2
#: where chart vertices go: a texel's corners (integer multiples of 1/R) or its centres
SNAPS = ("corners", "centres")


def snap_to_texels(UV, FUV, chart, resolution, snap="corners"):
    """Move a packed atlas's charts onto the texel grid of `resolution` (module docstring).

    Parameters
    ----------
    UV : (k, 2) float64
        Packed UVs in ``[0, 1]^2``; each UV index belongs to one chart.
    FUV : (m, 3) int64
    chart : (m,) int64
        Chart of each face (ids ``0..c-1``).
    resolution : int
        Texels a side.
    snap : {"corners", "centres"}

    Returns
    -------
    UV : (k, 2) float64
        The snapped UVs, still in ``[0, 1]^2``.
    info : dict
        ``snap``, ``resolution``, ``charts``, ``vertices_snapped`` (charts whose every vertex
        is on the grid) and ``translated_only`` (charts whose vertices could not all be
        snapped: a triangle would collapse or turn, or the boundary cross itself).
    """
    if snap not in SNAPS:
        raise ValueError(f"snap must be one of {SNAPS}, not {snap!r}")
    R = float(resolution)
    half = 0.5 if snap == "centres" else 0.0
    UV = np.asarray(UV, dtype=np.float64)
    FUV = np.asarray(FUV, dtype=np.int64)
    chart = np.asarray(chart, dtype=np.int64)
    n = int(chart.max()) + 1 if len(chart) else 0
    vchart = np.full(len(UV), -1, dtype=np.int64)
    vchart[FUV.ravel()] = np.repeat(chart, 3)
    used = vchart >= 0
    T = UV * R - half  # in texels, grid points at integers
    # 1. per chart, the translation that puts the box corner on a grid point
    lo, hi = np.full((n, 2), np.inf), np.full((n, 2), -np.inf)
    np.minimum.at(lo, vchart[used], T[used])
    np.maximum.at(hi, vchart[used], T[used])
    top = R - 2 * half  # the grid points inside the square: 0 .. top
    shift = np.round(lo) - lo
    # a chart at the border is moved inwards: down where rounding up would leave the square,
    # up where rounding down would
    shift = np.where(hi + shift > top, np.floor(lo) - lo, shift)
    shift = np.where(lo + shift < 0, np.ceil(lo) - lo, shift)
    moved = T.copy()
    moved[used] += shift[vchart[used]]
    moved[used] = np.clip(moved[used], 0.0, top)  # (only a chart as wide as the square)
    # 2. every vertex to its grid point, chart by chart where that stays a valid chart
    snapped = np.round(moved)
    area = signed_doublearea_2d(snapped, FUV)
    bad = np.zeros(n, dtype=bool)
    np.logical_or.at(bad, chart, ~(area > 0))
    for c in np.flatnonzero(~bad):
        faces = FUV[chart == c]
        if boundary_self_intersections(snapped, faces, weld=False):
            bad[c] = True
    keep = used & ~bad[np.maximum(vchart, 0)]
    out = np.where(keep[:, None], snapped, moved)
    # points no face uses (where the job puts degenerate faces back) to the grid as well
    out[~used] = np.round(np.clip(T[~used], 0.0, top))
    out = (out + half) / R
    return out, {"snap": snap, "resolution": int(resolution), "charts": n,
                 "vertices_snapped": int(n - bad.sum()), "translated_only": int(bad.sum())}
