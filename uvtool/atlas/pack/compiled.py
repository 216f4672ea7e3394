"""The packer's compiled loops: `_packc`, built from ``_packc.c`` by setup.py.

``LOOPS.native`` is the extension module (grid placement `native.Atlas`, orientations
`native.orientations`, footprint runs `native.footprint_runs`), or None where it was not
built (`uvtool.compiled.Loops`). The numpy loops of `uvtool.atlas.pack.grid` and
`uvtool.atlas.pack.footprint` give the same placements and runs, several times slower
(docs/benchmarks.md); tests set ``LOOPS.enabled`` to False to compare the two, and
``UVTOOL_NO_COMPILED=1`` in the environment runs the numpy loops (benchmarks).
"""

from ...compiled import Loops

LOOPS = Loops("uvtool.atlas.pack._packc")
