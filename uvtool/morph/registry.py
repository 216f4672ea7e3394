"""The registry of shape interpolation methods: add a method here and `uvtool morph` offers it."""

from .methods import LinearMorph, PoissonMorph, ShellMorph

#: name -> class with ``__init__(keys, F, **options)`` and ``frame(w) -> (V, info)``
MORPH_METHODS = {
    "linear": LinearMorph,
    "poisson": PoissonMorph,
    "shells": ShellMorph,
}

#: the default of `uvtool morph`
DEFAULT_METHOD = "poisson"
