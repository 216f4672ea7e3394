"""The registry of parameterization methods.

One entry per method: adding a method is one module with its function plus one
line here. Entries name the function by "module:function" so that listing the
methods (for ``--help``) imports nothing heavy.
"""

import importlib
from dataclasses import dataclass


@dataclass(frozen=True)
class Method:
    """A parameterization method.

    Attributes
    ----------
    name : str
        CLI name.
    target : str
        "module:function" of ``func(V, F, **options) -> UV (n, 2)``.
    kind : str
        "fixed-boundary", "free-boundary" or "nonlinear".
    summary : str
        One line for ``--help`` and the docs.
    options : tuple of str
        Generic options the function accepts: ``boundary``, ``iterations``, ``info``,
        ``init`` (a starting map).
    """

    name: str
    target: str
    kind: str
    summary: str
    options: tuple = ()

    @property
    def func(self):
        mod, name = self.target.split(":")
        return getattr(importlib.import_module(mod), name)


_P = "uvtool.param."
METHODS = {m.name: m for m in [
    Method("tutte", _P + "tutte:tutte", "fixed-boundary",
           "uniform weights, boundary on a convex curve (Tutte 1963)", ("boundary",)),
    Method("harmonic", _P + "harmonic:harmonic", "fixed-boundary",
           "cotangent weights, boundary on a convex curve (Eck et al. 1995)", ("boundary",)),
    Method("mean-value", _P + "mean_value:mean_value", "fixed-boundary",
           "Floater's mean value coordinates, boundary on a convex curve (Floater 2003)", ("boundary",)),
    Method("lscm", _P + "lscm:lscm", "free-boundary",
           "least squares conformal map, two pinned vertices (Levy et al. 2002)"),
    Method("dcp", _P + "dcp:dcp", "free-boundary",
           "discrete conformal parameterization, natural boundary (Desbrun et al. 2002)"),
    Method("scp", _P + "scp:scp", "free-boundary",
           "spectral conformal map, no pins (Mullen et al. 2008)", ("iterations",)),
    Method("arap", _P + "arap:arap", "nonlinear",
           "as-rigid-as-possible, local/global, one factorization (Liu et al. 2008)",
           ("iterations", "info", "init")),
    Method("slim", _P + "slim:slim", "nonlinear",
           "symmetric Dirichlet by SLIM from a Tutte map, never flips (Rabinovich et al. 2017)",
           ("iterations", "info", "init")),
]}


def get_method(name):
    """Look up a method by name (KeyError lists the known names)."""
    try:
        return METHODS[name]
    except KeyError:
        raise KeyError(f"unknown method {name!r}; known: {', '.join(sorted(METHODS))}") from None
