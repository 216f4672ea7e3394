"""The packer's compiled loops: `_packc`, built from ``_packc.c`` by setup.py.

``LOOPS.native`` is the extension module (grid placement `native.Atlas`, footprint runs
`native.footprint_runs`), or None where it was not built (no C compiler at install: the
build skips it). The numpy loops of `uvtool.atlas.pack.grid` and
`uvtool.atlas.pack.footprint` give the same placements and runs, several times slower
(docs/benchmarks.md); tests set ``LOOPS.enabled`` to False to compare the two, and
``UVTOOL_NO_COMPILED=1`` in the environment runs the numpy loops (benchmarks).
"""

import os

try:
    from . import _packc
except ImportError:  # built without a C compiler
    _packc = None


class _Loops:
    """Which placement and footprint loops the packer runs."""

    #: the extension module, or None
    native = _packc
    #: use it (True when it was built)
    enabled = _packc is not None and not os.environ.get("UVTOOL_NO_COMPILED")


LOOPS = _Loops()
