"""The compiled parts of uvtool: the atlas packer's placement loop (`uvtool.atlas.pack._packc`),
the rasterizers' run fills (`uvtool.raster._fillc`) and ARAP of small charts (`uvtool.param._arapc`).

Optional: where no C compiler is available the build skips them and uvtool runs the numpy
loops beside them (same results, several times slower: docs/benchmarks.md). Everything else
is in pyproject.toml.
"""

import sys

from setuptools import Extension, setup

# float64 expressions evaluated as written: no fused multiply-adds (GCC contracts them by
# default on ARM), so that the compiled loops decide exactly as the numpy ones
FLAGS = [] if sys.platform == "win32" else ["-ffp-contract=off"]

setup(ext_modules=[
    Extension("uvtool.atlas.pack._packc", ["uvtool/atlas/pack/_packc.c"], optional=True, extra_compile_args=FLAGS),
    Extension("uvtool.raster._fillc", ["uvtool/raster/_fillc.c"], optional=True, extra_compile_args=FLAGS),
    Extension("uvtool.param._arapc", ["uvtool/param/_arapc.c"], optional=True, extra_compile_args=FLAGS),
])
