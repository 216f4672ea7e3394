"""Map values to image channels: the colour encodings of the baked maps.

Every map is written as an image of ``R x R`` texels, row 0 at the top (``v = 1``), with these
encodings (``float`` formats, EXR, keep the raw values where one is given):

- ``normal``: the tangent-space normal ``x`` as ``(x + 1) / 2`` in RGB; +X along the tangent
  (increasing u), +Y along the bitangent (increasing v, image up: glTF's and OpenGL's
  convention), +Z out of the surface; background (0.5, 0.5, 1), the flat normal.
- ``object-normal``: HIGH's normal in the model's coordinates, ``(n + 1) / 2``.
- ``position``: PNG/TIFF: ``(p - lo) / (hi - lo)`` per axis over the bounding box the report
  gives (``position_range``); EXR: the coordinates.
- ``displacement``: the signed distance ``d`` from LOW to HIGH along LOW's normal (positive
  outwards); PNG/TIFF: ``0.5 + d / (2 D)`` with ``D`` the report's ``displacement_scale`` (the
  ray distance); EXR: ``d``. One channel.
- ``ao``: the unoccluded fraction (1 open, 0 occluded); one channel.
- ``id``: a colour per part of HIGH (material, else connected component), from the palette the
  caller gives; background black.
"""

import numpy as np

from .maps import MAP_CHANNELS

#: the value of texels no chart covers, per map (before encoding)
BACKGROUND = {"normal": (0.0, 0.0, 1.0), "object-normal": (0.0, 0.0, 0.0), "position": (0.0, 0.0, 0.0),
              "displacement": (0.0,), "ao": (1.0,), "id": (-1.0,)}


def encode(result, name, raw, palette=None, position_range=None, displacement_scale=1.0):
    """The image of one baked map, and which texels it covers.

    Parameters
    ----------
    result : uvtool.bake.core.BakeResult
    name : str
        A key of `result.maps`.
    raw : bool
        A float format: positions and distances as they are.
    palette : (k, 3) float, optional
        Colours of the ids 0 .. k-1 (``id`` map).
    position_range : ((3,), (3,)) float, optional
        The box positions are normalized into (integer formats).
    displacement_scale : float
        ``D`` of the displacement encoding.

    Returns
    -------
    image : (R, R, c) float32
    covered : (R, R) bool
    """
    R = result.resolution
    v = np.asarray(result.maps[name], dtype=np.float64)
    c = MAP_CHANNELS[name]
    flat = np.tile(np.asarray(BACKGROUND[name], dtype=np.float64), (R * R, 1))
    flat[result.pixel] = v
    if name in ("normal", "object-normal"):
        flat = 0.5 * (flat + 1.0)
    elif name == "position" and not raw:
        lo, hi = (np.asarray(x, dtype=np.float64) for x in position_range)
        flat = np.clip((flat - lo) / np.where(hi > lo, hi - lo, 1.0), 0.0, 1.0)
    elif name == "displacement" and not raw:
        flat = np.clip(0.5 + flat / (2.0 * displacement_scale), 0.0, 1.0)
    elif name == "id":
        ids = flat[:, 0].astype(np.int64)
        pal = np.asarray(palette, dtype=np.float64)
        flat = np.zeros((R * R, 3))
        ok = ids >= 0
        flat[ok] = pal[ids[ok] % len(pal)]
        c = 3
    covered = np.zeros(R * R, dtype=bool)
    covered[result.pixel] = True
    return flat.reshape(R, R, c).astype(np.float32), covered.reshape(R, R)
