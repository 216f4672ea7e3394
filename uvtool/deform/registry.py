"""The registry of deformation methods: add a method here and `uvtool deform` offers it."""

from .methods import Arap, BiLaplacian, GradientEditing, Laplacian, Shells

#: name -> class with ``__init__(V, F, ids, weight=None, **options)`` and
#: ``solve(targets, init=None, fraction=1.0) -> (V, info)``
DEFORM_METHODS = {
    "bilaplacian": BiLaplacian,
    "laplacian": Laplacian,
    "gradient": GradientEditing,
    "arap": Arap,
    "shells": Shells,
}

DEFAULT_METHOD = "arap"
