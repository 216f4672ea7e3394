"""An STL reader, binary and ASCII, held to the file's own counts.

Read here rather than through trimesh, whose import costs a CAD user 0.7 s on every run for
a format of two layouts: binary (an 80-byte header, a little-endian uint32 facet count, then
50 bytes a facet: normal, three corners as float32, a uint16 attribute) and ASCII
(``solid .. facet normal .. outer loop vertex x y z (x3) endloop endfacet .. endsolid``,
several solids concatenated). A binary file whose size is not ``84 + 50 n`` for its count
is refused (a truncated download), unless it is ASCII; an ASCII facet without exactly three
vertices is refused. Corners come three per facet, as stored (`uvtool.io.read` welds them).
"""

import numpy as np

from ..errors import InputError

#: a binary facet: normal, three corners, attribute byte count
_FACET = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attr", "<u2")])


def read_stl(path):
    """The corners and facets of an STL file.

    Parameters
    ----------
    path : str

    Returns
    -------
    V : (3 m, 3) float64
        Three corners per facet, in file order (binary float32 values exactly).
    F : (m, 3) int64
        ``[[0, 1, 2], [3, 4, 5], ..]``.

    Raises
    ------
    InputError
        A truncated or malformed file, or one without facets.
    """
    with open(path, "rb") as fh:
        data = fh.read()
    if len(data) >= 84:
        n = int.from_bytes(data[80:84], "little")
        if len(data) == 84 + 50 * n:
            C = np.frombuffer(data, dtype=_FACET, count=n, offset=84)["corners"]
            return _facets(C.reshape(-1, 3).astype(np.float64), path)
    if data.lstrip()[:5].lower() == b"solid":
        return _ascii(data, path)
    if len(data) < 84:
        raise InputError(f"not an STL file: {len(data)} bytes, shorter than a binary STL's header", path)
    raise InputError(f"truncated binary STL: the header counts {n} facets ({84 + 50 * n} bytes), "
                     f"the file has {len(data)} bytes", path)


def _ascii(data, path):
    try:
        tokens = data.decode("ascii").split()
    except UnicodeDecodeError:
        raise InputError("ASCII STL with non-ASCII bytes (a binary STL whose size does not match its count?)",
                         path) from None
    low = [t.lower() for t in tokens]
    at = [i for i, t in enumerate(low) if t == "vertex"]
    facets = low.count("facet")
    if facets * 3 != len(at):
        raise InputError(f"ASCII STL: {facets} facets but {len(at)} vertices (three per facet expected)", path)
    try:
        V = np.array([tokens[i + 1:i + 4] for i in at], dtype=np.float64).reshape(-1, 3)
    except ValueError:
        raise InputError("ASCII STL: a vertex without three numbers", path) from None
    return _facets(V, path)


def _facets(V, path):
    if len(V) == 0:
        raise InputError("no faces in file", path)
    return V, np.arange(len(V), dtype=np.int64).reshape(-1, 3)
