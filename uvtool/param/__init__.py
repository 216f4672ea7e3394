"""Parameterization (flattening) of disk-topology meshes.

Every method is a module with a function ``f(V, F, **options) -> UV`` and one entry in
`registry.METHODS`; the CLI's ``--method`` choices are read from it.
"""

from .registry import METHODS, get_method

__all__ = ["METHODS", "get_method"]
