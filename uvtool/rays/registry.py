"""The registry of ray-casting backends.

Targets are classes ``Backend(V, F)`` with ``.first_hits(origins, directions, tmax)``
returning ``(face, t)`` (face -1 where nothing is hit within ``tmax``); `uvtool.rays.cast`
refines every hit in float64 whatever the backend.
"""

from ..registry import Entry, Registry

_R = "uvtool.rays."
RAY_BACKENDS = Registry("ray backend", [
    Entry("embree", _R + "embree:EmbreeBackend",
          "Intel Embree through embreex (x86-64 wheels; single precision traversal)"),
    Entry("numpy", _R + "bvh:NumpyBVH", "a bounding volume hierarchy traversed breadth first in numpy (any platform)"),
], default="embree")


def available(name):
    """Whether a backend can run here (Embree needs its wheel)."""
    if name == "embree":
        import importlib.util

        return importlib.util.find_spec("embreex") is not None
    return name in RAY_BACKENDS


def default_backend():
    """Embree where it installs, else the numpy BVH."""
    return "embree" if available("embree") else "numpy"
