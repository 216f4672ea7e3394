"""File-level jobs, one module per command: read through `uvtool.io`, call the library, write
atomically, return (and write) a report built with `report`."""


def _import_scipy_lean():
    """Import scipy's array API layer without numpy's lazily loaded submodules.

    That layer clones numpy (``from numpy import *`` and every name of ``dir(numpy)``), which
    imports f2py, testing, ma, polynomial, ... : 0.1 s of a 0.3 s numpy + scipy.sparse start,
    paid by every command run on a file (docs/benchmarks.md, "Whole-process time"). They are
    hidden from numpy's ``__all__`` and ``__dir__`` for that one import; whoever needs them
    later imports them as usual.
    """
    import numpy

    full, listing = numpy.__all__, getattr(numpy, "__dir__", None)
    lazy = {n for n in full if n not in vars(numpy)}
    if not lazy or listing is None:
        return
    numpy.__all__ = [n for n in full if n not in lazy]
    numpy.__dir__ = lambda: [n for n in listing() if n not in lazy]
    try:
        import scipy._lib._array_api  # noqa: F401
    except ImportError:  # (a scipy without it: nothing to save)
        pass
    finally:
        numpy.__all__, numpy.__dir__ = full, listing


_import_scipy_lean()
