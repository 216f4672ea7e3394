"""Pixel-level coverage of UV triangles: the independent checker of an atlas.

Pixel ``(i, j)`` of an ``R x R`` grid is the closed square ``[i/R, (i+1)/R] x [j/R, (j+1)/R]``
(``i`` the column, along u; ``j`` the row, along v); its flat index is ``j * R + i``, so a
flat array reshaped to ``(R, R)`` is an image indexed ``[row j, column i]``.

Two coverages:

* `conservative_pixels`: every pixel whose closed square meets the closed triangle (exact,
  by the separating-axis test: the square's two axes and the triangle's three edge normals).
  Zero-area triangles cover the pixels their segments or points touch.
* `center_coverage`: every pixel whose centre lies inside or on the edge of a triangle (the
  usual rasterization rule, used for utilization).

`atlas_pixel_report` combines them into the packing checks: pixels of different charts
closer than the padding, the fraction of the atlas covered, points out of ``[0, 1]^2``.
"""

import numpy as np
from scipy import ndimage

from .boxes import CHUNK as _CHUNK, emit as _emit, grouped_boxes as _grouped_boxes


def _min3(A):
    return np.minimum(np.minimum(A[:, 0], A[:, 1]), A[:, 2])


def _max3(A):
    return np.maximum(np.maximum(A[:, 0], A[:, 1]), A[:, 2])


def sat_pixels(X, resolution, eps=0.0, chunk=_CHUNK):
    """Pixels whose closed square, grown by `eps`, meets each closed triangle (all in pixel units).

    Parameters
    ----------
    X : (m, 3, 2) float64
        Triangle corners in pixel units (pixel ``i`` spans ``[i, i+1]``). A segment ``(a, b)``
        is the triangle ``(a, b, b)``, a point ``(a, a, a)``.
    resolution : int or None
        Grid size ``R``: pixels outside ``[0, R)^2`` are left out (None: no clipping).
    eps : float
        Grow every square by this many pixels on each side (0: exact test).

    Yields
    ------
    t : (n,) int64 triangle id of each covered pixel
    i, j : (n,) int64 column and row of the pixel (each ``(t, i, j)`` once over all chunks)
    """
    R = np.iinfo(np.int64).max // 4 if resolution is None else int(resolution)
    lo = _min3(X)
    hi = _max3(X)
    # the two square axes: pixel i meets [lo, hi] iff i <= hi and i + 1 >= lo
    i0 = np.maximum(np.ceil(lo[:, 0] - eps) - 1, 0).astype(np.int64)
    j0 = np.maximum(np.ceil(lo[:, 1] - eps) - 1, 0).astype(np.int64)
    i1 = np.minimum(np.floor(hi[:, 0] + eps), R - 1).astype(np.int64)
    j1 = np.minimum(np.floor(hi[:, 1] + eps), R - 1).astype(np.int64)
    # the three outward edge normals n_k (zero for coincident corners): the triangle projects
    # to [pmin_k, pmax_k], the square centred at c to c.n_k +- rad_k. With the box, the tests
    # c.n_k - rad_k <= pmax_k are the whole SAT: for a triangle of nonzero area the
    # opposite-side tests are implied, and a zero-area triangle has edges in both directions
    # along its line, so each side of the line is tested by one of them.
    E = np.roll(X, -1, axis=1) - X  # (m, 3, 2)
    o = np.sign(E[:, 0, 0] * E[:, 1, 1] - E[:, 0, 1] * E[:, 1, 0])
    o[o == 0] = 1
    N = o[:, None, None] * np.stack([E[..., 1], -E[..., 0]], axis=-1)
    nx, ny = N[..., 0], N[..., 1]  # (m, 3)
    proj = np.stack([nx * X[:, l, None, 0] + ny * X[:, l, None, 1] for l in range(3)], axis=1)
    pmax = _max3(proj) + (0.5 + eps) * (np.abs(nx) + np.abs(ny))  # (m, 3)
    for t, ci, cj, valid, _ in _grouped_boxes(i0, i1, j0, j1, None, chunk):
        cx = ci + 0.5
        cy = cj + 0.5
        ok = valid
        for k in range(3):
            # s = c . n_k, as a sum of a row term and a column term (one full-size add)
            s = cx * nx[t, k, None, None] + cy * ny[t, k, None, None]
            ok_k = s <= pmax[t, k, None, None]
            ok = ok_k if ok is None else ok & ok_k
        yield _emit(t, ci, cj, ok)


def _corners(P, F, resolution):
    P = np.asarray(P, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    return P[F] * float(resolution)  # (m, 3, 2) in pixel units


def conservative_pixels(P, F, resolution, return_faces=False):
    """Pixels whose closed square meets a closed triangle (exact conservative rasterization).

    Separating-axis test of each triangle against each pixel square of its bounding box,
    over the square's two axes and the triangle's three edge normals; zero-area triangles
    cover the pixels their segments or points touch. Vectorized over all candidate pixels,
    in bounded chunks.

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
    return _pixels_out(sat_pixels(_corners(P, F, R), R), R, return_faces)


def _pixels_out(chunks, R, return_faces):
    """Flat indices from (t, i, j) chunks: unique through a bitmap, or (pixel, face) pairs."""
    if return_faces:
        pix, tri = [np.zeros(0, dtype=np.int64)], [np.zeros(0, dtype=np.int64)]
        for t, i, j in chunks:
            pix.append(j * R + i)
            tri.append(t)
        return np.concatenate(pix), np.concatenate(tri)
    hit = np.zeros(R * R, dtype=bool)  # a bitmap is faster than sorting
    for t, i, j in chunks:
        hit[j * R + i] = True
    return np.flatnonzero(hit)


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
    return _pixels_out(_center_pixels(_corners(P, F, R), R), R, return_faces)


def _center_pixels(X, R):
    """Chunks (t, i, j) of the pixels of an R x R grid whose centre is in triangle t of X (m, 3, 2)."""
    lo = _min3(X)
    hi = _max3(X)
    # centres c = i + 0.5 inside [lo, hi]
    i0 = np.maximum(np.ceil(lo[:, 0] - 0.5), 0).astype(np.int64)
    j0 = np.maximum(np.ceil(lo[:, 1] - 0.5), 0).astype(np.int64)
    i1 = np.minimum(np.floor(hi[:, 0] - 0.5), R - 1).astype(np.int64)
    j1 = np.minimum(np.floor(hi[:, 1] - 0.5), R - 1).astype(np.int64)
    D = np.roll(X, -1, axis=1) - X  # edge vectors b - a, (m, 3, 2)
    # orient every triangle counter-clockwise, so inside means all edge functions >= 0;
    # zero-area triangles keep their centres with all edge functions == 0
    o = np.sign(D[:, 0, 0] * D[:, 1, 1] - D[:, 0, 1] * D[:, 1, 0])
    flat = o == 0
    o[flat] = 1
    D = D * o[:, None, None]
    off = D[..., 0] * X[..., 1] - D[..., 1] * X[..., 0]  # (m, 3)
    for t, ci, cj, valid, two_sided in _grouped_boxes(i0, i1, j0, j1, flat):
        cx = ci + 0.5
        cy = cj + 0.5
        ok = valid
        for k in range(3):
            # edge function cross(b - a, c - a) = D_x c_y - D_y c_x - off
            e = (D[t, k, 0, None, None] * cy - off[t, k, None, None]) - D[t, k, 1, None, None] * cx
            ok_k = (e == 0) if two_sided else (e >= 0)
            ok = ok_k if ok is None else ok & ok_k
        yield _emit(t, ci, cj, ok)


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
    pix, face = conservative_pixels(UV, FUV, R, return_faces=True)
    lab = chart[face].astype(np.int32)
    big = np.iinfo(np.int32).max  # exact as the filters' float cval
    hi = np.full(R * R, -1, dtype=np.int32)
    lo = np.full(R * R, big, dtype=np.int32)
    np.maximum.at(hi, pix, lab)
    np.minimum.at(lo, pix, lab)
    hi = hi.reshape(R, R)
    lo = lo.reshape(R, R)
    covered = hi >= 0
    if p > 0:
        hi = ndimage.maximum_filter(hi, size=2 * p + 1, mode="constant", cval=-1)
        lo = ndimage.minimum_filter(lo, size=2 * p + 1, mode="constant", cval=big)
    overlapping = int(np.count_nonzero(covered & (hi > lo)))
    used = np.unique(FUV)
    Q = np.asarray(UV, dtype=np.float64)[used]
    oob = int(np.count_nonzero(((Q < -1e-9) | (Q > 1 + 1e-9)).any(axis=1)))
    util = len(center_coverage(UV, FUV, R)) / float(R * R)
    return {
        "overlapping_pixels": overlapping,
        "utilization": util,
        "out_of_bounds": oob,
        "covered_pixels": int(np.count_nonzero(covered)),
    }
