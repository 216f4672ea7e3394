"""Pixel-level coverage of UV triangles: the independent checker of an atlas.

Pixel ``(i, j)`` of an ``R x R`` grid is the closed square ``[i/R, (i+1)/R] x [j/R, (j+1)/R]``
(``i`` the column, along u; ``j`` the row, along v); its flat index is ``j * R + i``, so a
flat array reshaped to ``(R, R)`` is an image indexed ``[row j, column i]``.

Two coverages:

* `conservative_pixels`: every pixel whose closed square meets the closed triangle (exact:
  the triangle's section with each pixel row, and on ties the separating-axis test of the
  square's two axes and the triangle's three edge normals). Zero-area triangles cover the
  pixels their segments or points touch.
* `center_coverage`: every pixel whose centre lies inside or on the edge of a triangle (the
  usual rasterization rule, used for utilization).

Both work row by row (`uvtool.raster.spans`): the cost is the rows a triangle spans plus the
pixels it covers, so long slivers (fans) cost what they cover, not their bounding box.

`atlas_pixel_report` combines them into the packing checks: pixels of different charts
closer than the padding, the fraction of the atlas covered, points out of ``[0, 1]^2``.
"""

import numpy as np

from .spans import CHUNK as _CHUNK
from .spans import ROWS
from .fill import LOOPS as fill_loops
from .fill import fill_labels, fill_set
from .spans import line_range, span_pixels, span_runs, strip_range
from .window import square_blocks


#: triangles set up at once: the per-triangle scan setup (a few hundred bytes each) of a
#: million boundary pieces or sliver triangles would otherwise take gigabytes; at 1 << 14 it is
#: about 5 MB (a 1000-triangle soup's footprints, 100k boundary pieces: 89 -> 76 MB at peak),
#: for no measurable time
TRIANGLE_BLOCK = 1 << 14
#: (face, pixel) pairs per chunk in `atlas_pixel_report`: its temporaries are then about
#: 5 MB (at 1 << 17, 20 MB; at 1 << 19, 60 MB): the peak of a small run (a 100-face fan:
#: 91 -> 78 MB) for 10% of the report's time on a 200k-face grid (a hundred chunks at 2048)
REPORT_CHUNK = 1 << 15


def _min3(A):
    return np.minimum(np.minimum(A[:, 0], A[:, 1]), A[:, 2])


def _max3(A):
    return np.maximum(np.maximum(A[:, 0], A[:, 1]), A[:, 2])


def _box(lo, hi, s_lo, k_lo, s_hi, R):
    """Inclusive integer ranges ``ceil(lo + s_lo) + k_lo .. floor(hi + s_hi)`` clipped to
    ``[0, R)``, per axis, as columns ``i0, i1`` and rows ``j0, j1``; empty for triangles with a
    non-finite corner."""
    live = (np.isfinite(lo) & np.isfinite(hi)).all(axis=1)[:, None]
    lo = np.where(live, lo, 0.0)
    hi = np.where(live, hi, 0.0)
    a = np.maximum(np.ceil(lo + s_lo) + k_lo, 0)
    b = np.where(live, np.minimum(np.floor(hi + s_hi), R - 1), -1)
    a, b = a.astype(np.int64), b.astype(np.int64)
    return a[:, 0], b[:, 0], a[:, 1], b[:, 1]


def sat_pixels(X, resolution, eps=0.0, chunk=_CHUNK, as_runs=False):
    """Pixels whose closed square, grown by `eps`, meets each closed triangle (all in pixel units).

    Row by row (`uvtool.raster.spans`): on row ``j`` the triangle's section with the strip
    ``j - eps <= y <= j + 1 + eps`` spans ``[xmin, xmax]``, and the covered columns are
    ``ceil(xmin - eps) - 1 .. floor(xmax + eps)``. Columns on a tie (an end within rounding of
    a pixel border) are decided by the separating-axis test of the square against the
    triangle (the square's two axes, the triangle's three edge normals). Cost: the rows and
    the pixels covered, not the bounding box.

    Parameters
    ----------
    X : (m, 3, 2) float64
        Triangle corners in pixel units (pixel ``i`` spans ``[i, i+1]``). A segment ``(a, b)``
        is the triangle ``(a, b, b)``, a point ``(a, a, a)``.
    resolution : int or None
        Grid size ``R``: pixels outside ``[0, R)^2`` are left out (None: no clipping).
    eps : float
        Grow every square by this many pixels on each side (0: exact test).
    chunk : int
        About how many pixels each chunk holds.
    as_runs : bool
        Yield runs of pixels instead (`uvtool.raster.spans.span_runs`).

    Yields
    ------
    t : (n,) int64 triangle id of each covered pixel
    i, j : (n,) int64 column and row of the pixel (each ``(t, i, j)`` once over all chunks)
    or, with `as_runs`, ``t, j, a, b``: the pixels ``(a..b, j)`` of triangle ``t``
    """
    R = np.iinfo(np.int64).max // 4 if resolution is None else int(resolution)
    X = np.asarray(X, dtype=np.float64).reshape(-1, 3, 2)
    for b in range(0, len(X), TRIANGLE_BLOCK):
        for t, *rest in _sat_block(X[b:b + TRIANGLE_BLOCK], R, float(eps), chunk, as_runs):
            yield (t + b, *rest)


def _sat_block(X, R, eps, chunk, as_runs=False):
    """`sat_pixels` of one block of triangles."""
    # the two square axes: pixel i meets [lo, hi] iff i <= hi and i + 1 >= lo
    i0, i1, j0, j1 = _box(_min3(X), _max3(X), -eps, -1, eps, R)
    # the three outward edge normals n_k (zero for coincident corners): the triangle projects
    # to [pmin_k, pmax_k], the square centred at c to c.n_k +- rad_k. With the box, the tests
    # c.n_k - rad_k <= pmax_k are the whole SAT: for a triangle of nonzero area the
    # opposite-side tests are implied, and a zero-area triangle has edges in both directions
    # along its line, so each side of the line is tested by one of them.
    with np.errstate(invalid="ignore", over="ignore"):  # non-finite triangles cover nothing
        E = np.roll(X, -1, axis=1) - X  # (m, 3, 2)
        o = np.sign(E[:, 0, 0] * E[:, 1, 1] - E[:, 0, 1] * E[:, 1, 0])
        o[o == 0] = 1
        N = o[:, None, None] * np.stack([E[..., 1], -E[..., 0]], axis=-1)
        nx, ny = N[..., 0], N[..., 1]  # (m, 3)
        proj = np.stack([nx * X[:, k, None, 0] + ny * X[:, k, None, 1] for k in range(3)], axis=1)
        pmax = _max3(proj) + (0.5 + eps) * (np.abs(nx) + np.abs(ny))  # (m, 3)

    def test(t, i, j):
        # the edge-normal tests at the square's centre c (the box test holds: i, j in the box)
        cx = i + 0.5
        cy = j + 0.5
        ok = np.ones(len(t), dtype=bool)
        for k in range(3):
            ok &= cx * nx[t, k] + cy * ny[t, k] <= pmax[t, k]
        return ok

    def section(S, j):
        return strip_range(S, j - eps, j + 1.0 + eps)

    yield from (span_runs if as_runs else span_pixels)(X, i0, i1, j0, j1, section, (-1.0 - eps, eps), test, chunk,
                                                       _rows(chunk))


def _rows(chunk):
    """Triangle rows cut at once for chunks of `chunk` pixels (`ROWS` at the default `CHUNK`)."""
    return max(ROWS * chunk // _CHUNK, 1024)


def _corners(P, F, resolution):
    P = np.asarray(P, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    return P[F] * float(resolution)  # (m, 3, 2) in pixel units


def conservative_pixels(P, F, resolution, return_faces=False):
    """Pixels whose closed square meets a closed triangle (exact conservative rasterization).

    The section of each triangle with each pixel row gives a run of pixels (`sat_pixels`);
    ties on pixel borders go through the separating-axis test over the square's two axes
    and the triangle's three edge normals. Zero-area triangles cover the pixels their
    segments or points touch. Vectorized over all rows, in bounded chunks.

    Parameters
    ----------
    P : (k, 2) float64
        UV coordinates (the grid covers ``[0, 1]^2``; pixels outside it are left out).
    F : (m, 3) int64
        Triangles.
    resolution : int
        Grid size ``R``; pixel ``(i, j)`` is ``[i/R, (i+1)/R] x [j/R, (j+1)/R]``.
    return_faces : bool
        Also return, for every covered (pixel, face) pair, the face.

    Returns
    -------
    pixels : (n,) int64
        Flat indices ``j * R + i``: sorted and unique, or, with `return_faces`, one entry per
        (pixel, face) pair.
    faces : (n,) int64
        Only with `return_faces`: the face of each entry of `pixels`.

    Examples
    --------
    >>> import numpy as np
    >>> conservative_pixels(np.array([[0.1, 0.1], [0.4, 0.1], [0.1, 0.4]]), np.array([[0, 1, 2]]), 2)
    array([0])
    """
    R = int(resolution)
    return _pixels_out(pixel_chunks(P, F, R, as_runs=not return_faces), R, return_faces)


def pixel_chunks(P, F, resolution, rule="conservative", chunk=_CHUNK, as_runs=False):
    """The (face, pixel) pairs of `conservative_pixels` or `center_coverage`, chunk by chunk.

    For folding the pairs into per-pixel images without holding them all (a fan of
    slivers has many per pixel).

    Parameters
    ----------
    P : (k, 2) float64
    F : (m, 3) int64
    resolution : int
    rule : {"conservative", "center"}
    chunk : int
        About how many pairs each chunk holds.
    as_runs : bool
        Yield runs of pixels instead: ``faces, starts, lengths``, the flat pixels
        ``start .. start + length - 1`` of a face (one row each; length 0 for none).

    Yields
    ------
    faces : (n,) int64
    pixels : (n,) int64
        Flat indices ``j * R + i``; each (pixel, face) pair once over all chunks.
    """
    R = int(resolution)
    X = _corners(P, F, R)
    chunks = sat_pixels(X, R, chunk=chunk, as_runs=as_runs) if rule == "conservative" else \
        _center_pixels(X, R, chunk, as_runs)
    if as_runs:
        for t, j, a, b in chunks:
            yield t, j * R + a, np.maximum(b - a + 1, 0)
        return
    for t, i, j in chunks:
        yield t, j * R + i


def _pixels_out(chunks, R, return_faces):
    """Flat indices from (face, pixel) chunks: unique through a bitmap, or (pixel, face) pairs."""
    if return_faces:
        pix, tri = [np.zeros(0, dtype=np.int64)], [np.zeros(0, dtype=np.int64)]
        for t, p in chunks:
            pix.append(p)
            tri.append(t)
        return np.concatenate(pix), np.concatenate(tri)
    return np.flatnonzero(_bitmap(chunks, R))


def _bitmap(chunks, R):
    """(R * R,) bool: the pixels of (face, start, length) run chunks (a bitmap is faster than sorting)."""
    hit = np.zeros(R * R, dtype=bool)
    for _, start, length in chunks:
        fill_set(hit, start, length)
    return hit


def center_coverage(P, F, resolution, return_faces=False):
    """Pixels whose centre lies inside or on the edge of a triangle (standard rasterization).

    Parameters
    ----------
    P : (k, 2) float64
        UV coordinates.
    F : (m, 3) int64
        Triangles, either orientation; a zero-area triangle covers the centres on it.
    resolution : int
        Grid size ``R``; the centre of pixel ``(i, j)`` is ``((i + 0.5)/R, (j + 0.5)/R)``.
    return_faces : bool
        Also return the face of each (pixel, face) pair.

    Returns
    -------
    pixels : (n,) int64
        Flat indices ``j * R + i``, sorted and unique (or one per pair with `return_faces`).
    faces : (n,) int64
        Only with `return_faces`.
    """
    R = int(resolution)
    return _pixels_out(pixel_chunks(P, F, R, "center", as_runs=not return_faces), R, return_faces)


def _center_pixels(X, R, chunk=_CHUNK, as_runs=False):
    """Chunks (t, i, j) of the pixels of an R x R grid whose centre is in triangle t of X (m, 3, 2).

    Row by row: the triangle meets the centre line ``y = j + 0.5`` on ``[xmin, xmax]``, which
    holds the centres of columns ``ceil(xmin - 0.5) .. floor(xmax - 0.5)``; centres on a tie
    are decided by the triangle's edge functions.
    """
    X = np.asarray(X, dtype=np.float64).reshape(-1, 3, 2)
    for b in range(0, len(X), TRIANGLE_BLOCK):
        for t, *rest in _center_block(X[b:b + TRIANGLE_BLOCK], R, chunk, as_runs):
            yield (t + b, *rest)


def _center_block(X, R, chunk, as_runs=False):
    """`_center_pixels` of one block of triangles."""
    # centres c = i + 0.5 inside [lo, hi]
    i0, i1, j0, j1 = _box(_min3(X), _max3(X), -0.5, 0, -0.5, R)
    with np.errstate(invalid="ignore", over="ignore"):  # non-finite triangles cover nothing
        D = np.roll(X, -1, axis=1) - X  # edge vectors b - a, (m, 3, 2)
        # orient every triangle counter-clockwise, so inside means all edge functions >= 0;
        # zero-area triangles keep their centres with all edge functions == 0
        o = np.sign(D[:, 0, 0] * D[:, 1, 1] - D[:, 0, 1] * D[:, 1, 0])
        flat = o == 0
        o[flat] = 1
        D = D * o[:, None, None]
        off = D[..., 0] * X[..., 1] - D[..., 1] * X[..., 0]  # (m, 3)

    def test(t, i, j):
        cx = i + 0.5
        cy = j + 0.5
        two_sided = flat[t]
        ok = np.ones(len(t), dtype=bool)
        for k in range(3):
            # edge function cross(b - a, c - a) = D_x c_y - D_y c_x - off
            e = (D[t, k, 0] * cy - off[t, k]) - D[t, k, 1] * cx
            ok &= np.where(two_sided, e == 0, e >= 0)
        return ok

    def section(S, j):
        return line_range(S, j + 0.5)

    yield from (span_runs if as_runs else span_pixels)(X, i0, i1, j0, j1, section, (-0.5, -0.5), test, chunk,
                                                       _rows(chunk))


def atlas_pixel_report(UV, FUV, chart, resolution, padding):
    """Pixel-level checks of a packed atlas: chart proximity, utilization, bounds.

    Parameters
    ----------
    UV : (k, 2) float64
        UV coordinates.
    FUV : (m, 3) int64
        UV triangles.
    chart : (m,) int
        Chart id of each face.
    resolution : int
        Grid size ``R``.
    padding : int
        Required gap in pixels: a pixel conservatively covered by one chart must be more than
        `padding` pixels (Chebyshev distance) from every pixel covered by another chart.

    Returns
    -------
    dict
        ``overlapping_pixels`` (int): pixels conservatively covered by a chart and within
        Chebyshev distance ``<= padding`` of a pixel covered by another chart (with padding 0:
        pixels covered by two charts); ``utilization`` (float): fraction of the ``R*R`` pixel
        centres inside some triangle (`center_coverage`, each pixel once); ``out_of_bounds``
        (int): UV points used by a face that lie outside ``[0, 1]^2`` by more than 1e-9;
        ``covered_pixels`` (int): pixels conservatively covered.

    Notes
    -----
    Self-overlap inside one chart is not measured here. Pixels of the grid's outside are not
    counted. The proximity test uses two label images: the largest and the smallest chart id
    covering each pixel (background -1 and +inf respectively). Over a ``(2p+1)^2`` window the
    maximum of the first equals the minimum of the second exactly when one chart alone
    covers the window's pixels, so a covered pixel is "overlapping" when they differ.
    """
    R = int(resolution)
    p = int(padding)
    FUV = np.asarray(FUV, dtype=np.int64).reshape(-1, 3)
    chart = np.asarray(chart, dtype=np.int64).reshape(-1)
    # the narrowest signed type that holds every id and the two backgrounds (-1, its maximum):
    # the two label images are the report's largest arrays (2 x 8 MB at 2048 instead of 2 x 16)
    lab = chart.astype(np.int16 if len(chart) == 0 or int(chart.max()) < np.iinfo(np.int16).max else np.int32)
    # one label image: -1 no chart, c the one chart c, `multi` two or more (the report's
    # largest array: 8 MB at 2048 in int16); the faces' runs of pixels are filled in chunk by
    # chunk, never held (a fan of slivers has many per pixel)
    several = bool(len(lab)) and bool((lab != lab[0]).any())
    multi = np.iinfo(lab.dtype).max
    if several and int(lab.max()) >= multi:
        lab = chart.astype(np.int32)
        multi = np.iinfo(np.int32).max
    if several:
        L = np.full(R * R, -1, dtype=lab.dtype)
        for t, start, length in pixel_chunks(UV, FUV, R, chunk=REPORT_CHUNK, as_runs=True):
            fill_labels(L, start, length, lab[t], multi)
    else:  # one chart: a coverage bitmap, then -1 none, 0 the chart
        L = _bitmap(pixel_chunks(UV, FUV, R, chunk=REPORT_CHUNK, as_runs=True), R).view(np.int8) - 1
    L = L.reshape(R, R)
    overlapping, covered_pixels = 0, None
    if several and fill_loops.enabled:  # (the same count as the windows below, without their temporaries)
        overlapping, covered_pixels = fill_loops.native.proximity(L, R, p, int(multi))
    elif several:
        # over a (2p+1)^2 window: the largest label (a `multi` pixel the largest of all), and
        # the smallest with no chart counted as `multi` and `multi` as -1: they differ exactly
        # when two charts, or a pixel of two, lie in the window
        size = 2 * p + 1

        def low(rows):
            return np.where(rows < 0, multi, np.where(rows == multi, -1, rows)).astype(L.dtype)

        for (a, b, H), (_, _, Lo) in zip(square_blocks(L, size, -1, "max"),
                                         square_blocks(L, size, multi, "min", view=low)):
            overlapping += int(np.count_nonzero((L[a:b] >= 0) & (H > Lo)))
    if covered_pixels is None:
        covered_pixels = int(np.count_nonzero(L >= 0))
    L = None  # freed before the centre bitmap
    used = np.zeros(len(UV), dtype=bool)  # (a mask: a sort of every corner costs more)
    used[FUV.ravel()] = True
    Q = np.asarray(UV, dtype=np.float64)[used]
    oob = int(np.count_nonzero(((Q < -1e-9) | (Q > 1 + 1e-9)).any(axis=1)))
    util = np.count_nonzero(_bitmap(pixel_chunks(UV, FUV, R, "center", chunk=REPORT_CHUNK, as_runs=True), R)) / \
        float(R * R)
    return {
        "overlapping_pixels": overlapping,
        "utilization": util,
        "out_of_bounds": oob,
        "covered_pixels": covered_pixels,
    }
