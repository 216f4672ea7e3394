"""An OFF reader that holds the file to its header: counts, indices and lines all checked.

OFF is ``[ST][C][N]OFF``, then ``nv nf ne`` (on the keyword's line or the next), ``nv``
vertex lines (x y z, then per-vertex extras such as colours or normals, ignored) and ``nf``
face lines (``k i_1 .. i_k``, then an optional colour); ``#`` starts a comment. A file with
fewer vertex or face lines than its header says, or with data after the last face, is
refused rather than read short: a truncated download must not become a mesh with a face
missing. Polygons are fan-triangulated; indices are checked as Python integers before any
array is built.
"""

import numpy as np

from ..errors import InputError
from .obj import _short


def _lines(text):
    """Non-empty lines without comments, with their 1-based line numbers."""
    for lineno, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if line:
            yield lineno, line


def _count(tok, what, path):
    try:
        c = int(tok)
    except ValueError:
        raise InputError(f"OFF header: {what} count {tok[:30]!r} is not an integer", path) from None
    if c < 0:
        raise InputError(f"OFF header: negative {what} count {c}", path)
    return c


def _body(lines, count, what, path):
    """The next `count` lines ``(lineno, line)``, refused when the file ends before them."""
    for k in range(count):
        item = next(lines, None)
        if item is None:
            raise InputError(f"file ends after {k} of {count} {what}", path)
        yield item


def read_off(path):
    """Parse an OFF file.

    Returns
    -------
    V : (n, 3) float64
        Vertices in file order.
    F : (m, 3) int64
        Triangles (polygons fan-triangulated, in file order).

    Raises
    ------
    InputError
        A missing or malformed header, counts that disagree with the body (short or long),
        malformed numbers, faces with fewer than 3 corners, indices out of range.
    """
    with open(path, "rb") as fh:
        text = fh.read().decode("utf-8", errors="replace")
    lines = _lines(text)
    first = next(lines, None)
    if first is None:
        raise InputError("no OFF header", path)
    lineno, line = first
    head = line.split()
    key = head[0]
    if not key.endswith("OFF") or any(ch not in "STCN" for ch in key[:-3]):
        raise InputError(f"not an OFF file (first word {key[:20]!r}; 4OFF and nOFF are not supported)", path)
    counts = head[1:]
    if not counts:
        nxt = next(lines, None)
        if nxt is None:
            raise InputError("OFF header has no vertex and face counts", path)
        lineno, line = nxt
        counts = line.split()
    if len(counts) < 2:
        raise InputError(f"OFF header on line {lineno} needs vertex and face counts", path)
    nv, nf = _count(counts[0], "vertex", path), _count(counts[1], "face", path)

    rows = [line.split()[:3] for _, line in _body(lines, nv, "vertices", path)]
    try:
        V = np.array(rows, dtype=np.float64).reshape(-1, 3)
    except ValueError:
        raise InputError("malformed vertex line (expected 3 numbers)", path) from None
    tris = []
    for lineno, line in _body(lines, nf, "faces", path):
        parts = line.split()
        try:
            k = int(parts[0])
            idx = [int(x) for x in parts[1:1 + k]]
        except ValueError:
            raise InputError(f"malformed face on line {lineno}", path) from None
        if k < 3 or len(idx) != k:
            raise InputError(f"face on line {lineno} has {len(idx)} of {k} corners (at least 3 needed)", path)
        if min(idx) < 0 or max(idx) >= nv:
            bad = next(i for i in idx if not 0 <= i < nv)
            raise InputError(f"face index {_short(bad)} out of range on line {lineno} (vertices: {nv})", path)
        tris.extend((idx[0], idx[j], idx[j + 1]) for j in range(1, k - 1))
    extra = next(lines, None)
    if extra is not None:
        raise InputError(f"data after the last face on line {extra[0]} (the header says {nv} vertices, "
                         f"{nf} faces)", path)
    if not tris:
        raise InputError("no faces in file", path)
    return V, np.array(tris, dtype=np.int64)
