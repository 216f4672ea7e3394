"""The one compiled part of uvtool: the atlas packer's placement loop (`uvtool.atlas.pack._packc`).

Optional: where no C compiler is available the build skips it and the packer runs its numpy
placement (same results, several times slower: docs/benchmarks.md). Everything else is in
pyproject.toml.
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("uvtool.atlas.pack._packc", ["uvtool/atlas/pack/_packc.c"], optional=True)])
