"""Runs of pixels filled into flat images: what the rasterizers' consumers do with their spans.

A run is a flat start index and a length (``image[start:start + length]``), from
`uvtool.raster.spans.span_runs`. `fill_set` marks the pixels; `fill_labels` writes a label
per run and marks a pixel covered by two labels. The loops are compiled (``_fillc.c``,
setup.py) where a C compiler was at install; else numpy expands the runs into pixels (the
same images, several times slower: `tests/raster/test_fill.py` compares the two;
``UVTOOL_NO_COMPILED=1`` in the environment runs them).
"""

import numpy as np

from ..compiled import Loops
from .spans import runs as _expand

#: the compiled fills (`uvtool.compiled.Loops`; tests switch them off to compare)
LOOPS = Loops("uvtool.raster._fillc")


def fill_set(image, start, length):
    """``image[s:s + l] = True`` for every run, in place.

    Parameters
    ----------
    image : (N,) bool or uint8, C-contiguous
    start, length : (n,) int64
        Runs inside the image (``0 <= s``, ``s + l <= N``, ``l >= 0``).
    """
    start = np.ascontiguousarray(start, dtype=np.int64)
    length = np.ascontiguousarray(length, dtype=np.int64)
    if LOOPS.enabled:
        LOOPS.native.fill_set(image, start, length)
        return
    _check(len(image), start, length)
    for r, i in _expand(start, start + length - 1):
        image[i] = True


def fill_labels(L, start, length, labels, multi):
    """Labels over runs, in place: a pixel of no label (``< 0``) takes the run's, a pixel of
    another label becomes `multi` (``multi`` stays).

    Parameters
    ----------
    L : (N,) int16 or int32, C-contiguous
        Labels so far: ``-1`` none, ``0 <= c < multi`` one chart, `multi` two or more.
    start, length : (n,) int64
        Runs inside the image.
    labels : (n,) like `L`
        Label of each run, ``0 <= c < multi``.
    multi : int
    """
    start = np.ascontiguousarray(start, dtype=np.int64)
    length = np.ascontiguousarray(length, dtype=np.int64)
    labels = np.ascontiguousarray(labels, dtype=L.dtype)
    if LOOPS.enabled:
        LOOPS.native.fill_labels(L, start, length, labels, int(multi))
        return
    _check(len(L), start, length)
    for r, pix in _expand(start, start + length - 1):
        c = labels[r]
        old = L[pix]
        L[pix] = c
        # another label there before, or a write of these runs that another's overwrote
        L[pix[((old >= 0) & (old != c)) | (L[pix] != c)]] = multi


def _check(n, start, length):
    if len(start) != len(length) or ((length < 0) | (start < 0) | (start > n - length)).any():
        raise ValueError("fill: a run outside the image")
