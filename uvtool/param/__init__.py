"""Parameterization (flattening) of disk-topology meshes.

Every method is a module with a function ``f(V, F, **options) -> UV`` and one
entry in `METHODS` (see `registry`); the CLI lists the registry.
"""

from .registry import METHODS, Method, get_method

__all__ = ["METHODS", "Method", "get_method"]
