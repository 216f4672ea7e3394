"""UV-space images: checkerboard textures and layout images of a mesh's UVs.

A layout image shows the unit square of texture space (u to the right, v up, so row 0 is
v = 1, as a texture image is stored): the faces filled with the checkerboard (or with a
per-face metric, a heatmap), the wireframe of the UV mesh, chart outlines (UV boundary
edges), flipped faces in `FLIP_COLOR` and pixels that two charts cover in `OVERLAP_COLOR`.
"""

import numpy as np

from ..errors import InputError
from ..metrics.atlas import flipped_faces
from ..raster.coverage import pixel_chunks
from ..raster.zbuffer import rasterize
from .colors import CHECKER_DARK, CHECKER_LIGHT, FLIP_COLOR, OVERLAP_COLOR
from .draw import downsample, segment_mask
from .scene import face_colors, key_strip

#: outside every face
EMPTY_COLOR = np.array([0.93, 0.93, 0.93])
WIRE_COLOR = np.array([0.25, 0.25, 0.25])
OUTLINE_COLOR = np.array([0.0, 0.0, 0.0])


def checker_texture(size=1024, squares=16, lines=False):
    """A checkerboard texture image, consistent with the renders' checker.

    Pixel (row r, column c) shows the checker at its centre ``u = (c + 0.5) / size``,
    ``v = 1 - (r + 0.5) / size``: light where ``floor(u n) + floor(v n)`` is even. Sampled
    through a mesh's UVs it shows what `uvtool checker-render` shows.

    Parameters
    ----------
    size : int or (width, height)
    squares : float
        Squares per unit of texture coordinate (along each axis).
    lines : bool
        Darken the one-pixel rows and columns where the square changes.

    Returns
    -------
    (height, width, 3) float64
    """
    w, h = (size, size) if np.isscalar(size) else (int(size[0]), int(size[1]))
    iu = np.floor((np.arange(w) + 0.5) / w * squares).astype(np.int64)
    iv = np.floor((1.0 - (np.arange(h) + 0.5) / h) * squares).astype(np.int64)
    odd = ((iv[:, None] + iu[None, :]) & 1).astype(bool)
    img = np.where(odd[..., None], CHECKER_DARK, CHECKER_LIGHT)
    if lines:
        eu = np.r_[True, iu[1:] != iu[:-1]]
        ev = np.r_[True, iv[1:] != iv[:-1]]
        grid = ev[:, None] | eu[None, :]
        img[grid] = 0.6 * img[grid] + 0.4 * 0.59
    return img


def checker_image(size=1024, squares=16):
    """`checker_texture` with lines, as a uint8 RGB image (the texture of GLB outputs).

    Returns
    -------
    (size, size, 3) uint8
    """
    return np.ascontiguousarray(np.rint(checker_texture(size, squares, lines=True) * 255).astype(np.uint8))


def _uv_edges(FUV):
    """Unique UV edges (e, 2) and which of them are boundary edges (used by one face)."""
    E = np.sort(np.concatenate([FUV[:, [0, 1]], FUV[:, [1, 2]], FUV[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(E, axis=0, return_counts=True)
    return uniq, count == 1


def overlap_pixels(UV, FUV, chart, resolution):
    """Pixels of an R x R grid whose centre lies in faces of two or more charts.

    Returns
    -------
    (R, R) bool
        Image rows top (v = 1) to bottom.
    """
    R = int(resolution)
    chart = np.asarray(chart, dtype=np.int64).reshape(-1)
    if not len(chart) or chart.min() == chart.max():
        return np.zeros((R, R), dtype=bool)  # one chart overlaps no other
    # two or more charts at a pixel: its smallest and largest chart differ (folded chunk by
    # chunk, the (pixel, face) pairs are never all held)
    lo = np.full(R * R, np.iinfo(np.int64).max)
    hi = np.full(R * R, np.iinfo(np.int64).min)
    for face, pix in pixel_chunks(UV, FUV, R, "center"):
        np.minimum.at(lo, pix, chart[face])
        np.maximum.at(hi, pix, chart[face])
    return (hi > lo).reshape(R, R)[::-1]


def layout_image(V, F, UV, FUV=None, size=1024, background="checker", color_by="stretch",
                 checker=16, value_range=None, wireframe=True, outlines=True, aa=2,
                 mark_overlaps=True):
    """An image of a mesh's UV layout.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    UV : (k, 2) float64
    FUV : (m, 3) int64, optional
    size : int
        Side of the texture square in pixels (a heatmap adds a colour-bar strip on the right).
    background : {"checker", "heatmap", "plain"}
        What fills the faces: the checkerboard, the per-face `color_by` metric, or grey.
    color_by : str
        Metric of the heatmap (a key of `FACE_METRICS`).
    checker : float
        Squares per unit of texture coordinate.
    wireframe, outlines : bool
        Draw every UV edge thinly / the UV boundary edges (chart outlines) thickly.
    aa : int
        Samples per pixel along each axis.
    mark_overlaps : bool
        Paint pixels covered by two charts in `OVERLAP_COLOR` (flipped faces are always
        painted `FLIP_COLOR`).

    Returns
    -------
    image : (size, size [+ strip], 3) float64
    info : dict
        ``flipped`` faces, ``overlap_pixels`` (at `size`), ``covered_pixels``, and the
        heatmap's range.
    """
    if UV is None:
        raise InputError("the mesh has no texture coordinates (run `uvtool unwrap` first)")
    if background not in ("checker", "heatmap", "plain"):
        raise InputError(f"unknown layout background {background!r} (use checker, heatmap or plain)")
    size, aa = int(size), int(aa)
    if not 8 <= size <= 16384:
        raise InputError(f"image size {size} out of range (8 to 16384)")
    F = np.asarray(F, dtype=np.int64)
    FUV = F if FUV is None else np.asarray(FUV, dtype=np.int64)
    UV = np.asarray(UV, dtype=np.float64)
    R = size * aa
    P = np.stack([UV[:, 0] * R, (1.0 - UV[:, 1]) * R], axis=1)
    metric = color_by if background == "heatmap" else "flips"
    orientation = flipped_faces(V, F, UV, FUV)  # flips and charts, shared by the fill and the overlaps
    colors, key = face_colors(metric, V, F, UV, FUV, value_range if background == "heatmap" else None,
                              orientation=orientation)
    # flipped faces drawn on top (they usually lie over their chart's other faces)
    flip = np.all(colors == FLIP_COLOR, axis=1)
    face = rasterize(P, np.repeat(np.where(flip, 0.0, 1.0)[:, None], 3, axis=1), FUV, R, R).ravel()
    covered = face >= 0
    img = np.tile(EMPTY_COLOR, (R * R, 1))
    if background == "checker":
        img[covered] = checker_texture(R, checker).reshape(-1, 3)[covered]
        on_flip = np.flatnonzero(covered)[flip[face[covered]]]
        img[on_flip] = FLIP_COLOR
    elif background == "heatmap":
        img[covered] = colors[face[covered]]
    else:
        img[covered] = colors[face[covered]]  # grey, flipped faces in the flip colour
    img = img.reshape(R, R, 3)
    if wireframe or outlines:
        E, boundary = _uv_edges(FUV)
        if wireframe:
            m = segment_mask(P[E[:, 0]], P[E[:, 1]], R, R, thickness=max(1, aa // 2))
            img[m] = 0.5 * img[m] + 0.5 * WIRE_COLOR
        if outlines and boundary.any():
            Eb = E[boundary]
            m = segment_mask(P[Eb[:, 0]], P[Eb[:, 1]], R, R, thickness=max(1, aa))
            img[m] = OUTLINE_COLOR
    img = downsample(img, aa)
    info = {"flipped": key["flipped"], "covered_pixels": int(np.count_nonzero(
        covered.reshape(R, R).reshape(size, aa, size, aa).any(axis=(1, 3))))}
    if mark_overlaps:
        over = overlap_pixels(UV, FUV, orientation[1], size)
        img[over] = OVERLAP_COLOR
        info["overlap_pixels"] = int(over.sum())
    if background == "heatmap":
        strip = key_strip(key, size, max(64, size // 5), np.ones(3))
        img = np.concatenate([img, strip], axis=1)
        info.update({k: v for k, v in key.items() if k in ("lo", "hi", "clipped_low", "clipped_high")})
        info["color_by"] = color_by
    return img, info
