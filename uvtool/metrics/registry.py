"""The registry of per-face metrics: add an entry here and every image command offers it
(``--color-by``, heatmaps). Targets are `uvtool.metrics.faces.FaceMetric` objects."""

from ..registry import Entry, Registry

_F = "uvtool.metrics.faces:"
FACE_METRICS = Registry("face metric", [
    Entry("stretch", _F + "STRETCH", "Sander et al.'s L2 stretch of each face (1 ideal)"),
    Entry("area", _F + "AREA", "log2 of the area scale of each face (0 ideal)"),
    Entry("conformal", _F + "CONFORMAL", "conformal distortion s1/s2 of each face (1 ideal)"),
    Entry("flips", _F + "FLIPS", "1 where a face is flipped relative to its chart"),
    Entry("chart", _F + "CHART", "chart id of each face (connected over shared UV edges)"),
], default="stretch")
