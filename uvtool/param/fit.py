"""Fitting a UV layout into the unit square."""

import numpy as np

from ..geometry.measures import signed_doublearea_2d


def orient_positive(UV, F):
    """Mirror u if the layout's total signed area is negative, so faces keep the 3D winding.

    Returns (UV, mirrored).
    """
    if signed_doublearea_2d(UV, F).sum() < 0:
        UV = UV.copy()
        UV[:, 0] = -UV[:, 0]
        return UV, True
    return UV, False


def fit_unit_square(UV):
    """Fit UVs into [0, 1]^2 with one uniform scale and a translation (aspect kept).

    The longer side spans [0, 1]; the shorter one is centred.

    Returns
    -------
    UV_fit : (n, 2) float64
    scale : float
        ``UV_fit = scale * UV + offset``.
    offset : (2,) float64
    """
    lo, hi = UV.min(axis=0), UV.max(axis=0)
    ext = hi - lo
    size = float(ext.max())
    scale = 1.0 / size if size > 0 else 1.0
    offset = -lo * scale + (1.0 - ext * scale) / 2.0
    out = np.clip(UV * scale + offset, 0.0, 1.0)  # clip only removes round-off
    return out, scale, offset
