"""Optional compiled loops: whether an extension module was built, and whether to run it.

uvtool's C extensions (setup.py) are optional: built at install where a C compiler is,
skipped where not. Each module that has one keeps a `Loops` of it; its numpy loops give the
same results when ``enabled`` is False (not built, ``UVTOOL_NO_COMPILED=1`` in the
environment, or a test comparing the two).
"""

import importlib
import os


class Loops:
    """The optional extension module `name` (``native``, None when not built) and the switch
    that runs it (``enabled``)."""

    def __init__(self, name):
        try:
            self.native = importlib.import_module(name)
        except ImportError:  # built without a C compiler
            self.native = None
        self.enabled = self.native is not None and not os.environ.get("UVTOOL_NO_COMPILED")
