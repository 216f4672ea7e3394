"""The compiled parts of uvtool: the atlas packer's placement loop (`uvtool.atlas.pack._packc`)
and the rasterizers' run fills (`uvtool.raster._fillc`).

Optional: where no C compiler is available the build skips them and uvtool runs the numpy
loops beside them (same results, several times slower: docs/benchmarks.md). Everything else
is in pyproject.toml.
"""

from setuptools import Extension, setup

setup(ext_modules=[
    Extension("uvtool.atlas.pack._packc", ["uvtool/atlas/pack/_packc.c"], optional=True),
    Extension("uvtool.raster._fillc", ["uvtool/raster/_fillc.c"], optional=True),
])
