"""The registry of deformation methods: add an entry here and `uvtool deform` offers it.

Targets are classes with ``__init__(V, F, ids, weight=None, handles=None, **options)`` and
``solve(targets, init=None, fraction=1.0) -> (V, info)``.
"""

from ..registry import Entry, Registry

_D = "uvtool.deform.methods:"
DEFORM_METHODS = Registry("deform method", [
    Entry("bilaplacian", _D + "BiLaplacian", "thin-plate energy, linear, one factorization"),
    Entry("laplacian", _D + "Laplacian", "membrane energy, linear, one factorization"),
    Entry("gradient", _D + "GradientEditing",
          "gradient editing: handle rotations propagated harmonically, Poisson solve"),
    Entry("arap", _D + "Arap",
          "as-rigid-as-possible (Sorkine and Alexa 2007) with the smooth-rotation term of SR-ARAP",
          ("iterations", "smoothness", "tol")),
    Entry("shells", _D + "Shells", "discrete shell energy, Gauss-Newton, from the arap shape",
          ("iterations", "smoothness", "lam")),
], default="arap")
