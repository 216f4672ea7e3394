"""Per-face distortion values, the targets of the registry behind ``--color-by`` and the heatmaps.

Each entry maps a mesh with UVs to one value per face, plus how to show it: a continuous
value on a perceptual colour map with a default display range, or categories. The maps are
those of `distortion_metrics`, face by face, with the UVs rescaled to the surface's total
area so that a uniform scale of the UVs changes nothing (1 is ideal for every ratio).

Faces of zero 3D or UV area get NaN (shown in the "no value" colour).
"""

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..geometry.measures import doublearea, signed_doublearea_2d, unit_box
from .atlas import flipped_faces
from .distortion import face_singular_values
from .registry import FACE_METRICS


@dataclass(frozen=True)
class FaceMetric:
    """How one per-face value is computed and shown.

    Attributes
    ----------
    compute : callable (V, F, UV, FUV) -> (m,) float64
    label : str
        Caption of the colour bar.
    colormap : str or None
        A `cmap` colour map name (None: categories).
    range : callable (values) -> (lo, hi)
        Default display range (values outside are clamped and marked on the colour bar).
    """

    compute: Callable
    label: str
    colormap: str | None
    range: Callable


def _normalized_singular_values(V, F, UV, FUV):
    V, _ = unit_box(np.asarray(V, dtype=np.float64))
    UV, _ = unit_box(np.asarray(UV, dtype=np.float64))
    s1, s2, _ = face_singular_values(V, F, UV, FUV)
    a3 = doublearea(V, F) / 2
    auv = np.abs(signed_doublearea_2d(UV, FUV)) / 2
    tot3, totuv = a3.sum(), auv.sum()
    norm = np.sqrt(totuv / tot3) if tot3 > 0 and totuv > 0 else 1.0
    bad = (a3 <= 1e-12 * a3.max(initial=0.0)) | (auv <= 1e-12 * auv.max(initial=0.0))
    a1, a2 = np.abs(s1) / norm, np.abs(s2) / norm
    a1[bad] = np.nan
    a2[bad] = np.nan
    return a1, a2


def stretch(V, F, UV, FUV):
    """Sander et al.'s L2 stretch of each face: ``sqrt((1/s1^2 + 1/s2^2) / 2)`` (1 ideal)."""
    a1, a2 = _normalized_singular_values(V, F, UV, FUV)
    with np.errstate(divide="ignore"):
        return np.sqrt((1 / a1 ** 2 + 1 / a2 ** 2) / 2)


def area(V, F, UV, FUV):
    """log2 of the area scale ``s1 s2`` of each face (0 ideal; +1: twice the texture area)."""
    a1, a2 = _normalized_singular_values(V, F, UV, FUV)
    with np.errstate(divide="ignore"):
        return np.log2(a1 * a2)


def conformal(V, F, UV, FUV):
    """Conformal distortion ``s1 / s2`` of each face (1 ideal)."""
    a1, a2 = _normalized_singular_values(V, F, UV, FUV)
    with np.errstate(divide="ignore"):
        return a1 / a2


def flips(V, F, UV, FUV):
    """1 where a face is flipped relative to its chart, else 0."""
    return flipped_faces(V, F, UV, FUV)[0].astype(np.float64)


def chart(V, F, UV, FUV):
    """Chart id of each face (connected over shared UV edges)."""
    return flipped_faces(V, F, UV, FUV)[1].astype(np.float64)


def _upper(lo):
    """Display range from min(`lo`, 0.5th percentile) to the 99.5th percentile."""
    def rng(v):
        v = v[np.isfinite(v)]
        if not len(v):
            return lo, lo + 1.0
        a = min(lo, float(np.percentile(v, 0.5)))
        return a, max(float(np.percentile(v, 99.5)), a + 1e-3)
    return rng


def _symmetric(v):
    v = v[np.isfinite(v)]
    r = float(np.percentile(np.abs(v), 99.5)) if len(v) else 1.0
    return -max(r, 1e-3), max(r, 1e-3)


def _categories(v):
    return 0.0, float(np.nanmax(v)) if np.isfinite(v).any() else 0.0


# the registry entries' targets (`uvtool.metrics.registry.FACE_METRICS`)
STRETCH = FaceMetric(stretch, "L2 stretch", "viridis", _upper(1.0))
AREA = FaceMetric(area, "log2 area scale", "vik", _symmetric)
CONFORMAL = FaceMetric(conformal, "conformal s1/s2", "viridis", _upper(1.0))
FLIPS = FaceMetric(flips, "flipped", None, lambda v: (0.0, 1.0))
CHART = FaceMetric(chart, "chart", None, _categories)


def face_values(name, V, F, UV, FUV=None):
    """Per-face values of the metric `name` (a key of `uvtool.metrics.registry.FACE_METRICS`).

    Returns
    -------
    (m,) float64
    """
    F = np.asarray(F, dtype=np.int64)
    FUV = F if FUV is None else np.asarray(FUV, dtype=np.int64)
    return FACE_METRICS[name].load().compute(np.asarray(V, dtype=np.float64), F, np.asarray(UV, dtype=np.float64), FUV)
