"""The registry of shape interpolation methods: add an entry here and `uvtool morph` offers it.

Targets are classes with ``__init__(keys, F, **options)`` and ``frame(w) -> (V, info)``.
"""

from ..registry import Entry, Registry

_M = "uvtool.morph.methods:"
MORPH_METHODS = Registry("morph method", [
    Entry("linear", _M + "LinearMorph", "vertex blending (shape keys)"),
    Entry("poisson", _M + "PoissonMorph",
          "per-triangle rotations and stretches, Poisson reconstruction (Xu et al. 2005)"),
    Entry("shells", _M + "ShellMorph",
          "blended lengths, dihedral angles and areas under the discrete shell energy (Winkler et al. 2010)",
          ("lam", "iterations")),
], default="poisson")
