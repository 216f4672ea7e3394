"""Colours: the checker's two colours, colour maps (through the `cmap` library), colour parsing.

All colours are float RGB in [0, 1]; images are float until they are written.
"""

import numpy as np

from ..errors import InputError

#: checkerboard squares: light where floor(u n) + floor(v n) is even, dark where it is odd
CHECKER_LIGHT = np.array([235, 235, 228]) / 255.0
CHECKER_DARK = np.array([214, 96, 40]) / 255.0
#: faces that are flipped in their chart: a colour none of the maps below contains
FLIP_COLOR = np.array([1.0, 0.0, 1.0])
#: pixels covered by two charts in a layout image
OVERLAP_COLOR = np.array([1.0, 0.0, 0.0])
#: faces with no value (zero area: the metric is undefined)
NAN_COLOR = np.array([0.55, 0.55, 0.55])
#: faces of the `flips` metric that are not flipped
OK_COLOR = np.array([0.80, 0.80, 0.78])

_NAMED = {
    "white": (1.0, 1.0, 1.0), "black": (0.0, 0.0, 0.0), "grey": (0.5, 0.5, 0.5),
    "gray": (0.5, 0.5, 0.5), "transparent": (1.0, 1.0, 1.0),
}


def parse_color(text):
    """``"#rrggbb"``, ``"rrggbb"``, ``"r,g,b"`` (0-255 or 0-1 floats) or a name, as (3,) float.

    Raises
    ------
    InputError
        A string that is none of those.
    """
    s = str(text).strip().lower()
    if s in _NAMED:
        return np.array(_NAMED[s])
    h = s.removeprefix("#")
    if len(h) == 6 and all(ch in "0123456789abcdef" for ch in h):
        return np.array([int(h[k:k + 2], 16) for k in (0, 2, 4)]) / 255.0
    try:
        vals = np.array([float(t) for t in s.split(",")])
    except ValueError:
        vals = np.zeros(0)
    if len(vals) == 3 and np.isfinite(vals).all() and vals.min() >= 0:
        if vals.max() <= 1 and any("." in t for t in s.split(",")):
            return vals
        if vals.max() <= 255:
            return vals / 255.0
    raise InputError(f"unknown colour {text!r} (use #rrggbb, r,g,b or one of {', '.join(_NAMED)})")


def colormap_lut(name, n=256):
    """The colour map `name` (any name the `cmap` library knows) as an (n, 3) float table."""
    from cmap import Colormap

    return np.asarray(Colormap(name).lut(n), dtype=np.float64)[:, :3]


def apply_colormap(values, lo, hi, name, n=256):
    """Colours of `values` on the map `name` over ``[lo, hi]`` (clamped), NaN in `NAN_COLOR`.

    Entry ``k`` of the n-entry table is the colour of ``lo + (hi - lo) k / (n - 1)``, and a
    value takes the nearest entry: a value equal to a table point gets exactly its colour.

    Returns
    -------
    (len(values), 3) float64
    """
    lut = colormap_lut(name, n)
    v = np.asarray(values, dtype=np.float64)
    span = hi - lo if hi > lo else 1.0
    with np.errstate(invalid="ignore"):
        x = np.clip((v - lo) / span, 0.0, 1.0)
    idx = np.rint(np.nan_to_num(x) * (n - 1)).astype(np.int64)
    out = lut[idx]
    out[~np.isfinite(v)] = NAN_COLOR
    return out


def categorical_colors(labels):
    """Distinct colours for integer labels (glasbey, without its white), cycling past 255."""
    from cmap import Colormap

    lut = np.asarray(Colormap("glasbey").lut(256), dtype=np.float64)[1:, :3]
    return lut[np.asarray(labels, dtype=np.int64) % len(lut)]
