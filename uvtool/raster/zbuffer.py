"""A vectorized z-buffer rasterizer: which face is seen at every pixel centre, and where on it.

Every face is cut into the pixel rows it spans (`uvtool.raster.spans`): on each row the
projected triangle meets the centre line on an interval, whose pixel centres are the
candidates (a centre inside or on the edge of the triangle); a centre within rounding of an
interval end is decided by the face's edge functions, the ones `interpolate` uses. The
cost is the rows and pixels a face covers, not its bounding box (slivers, fans).

The z-test is one ``np.minimum.at`` over 64-bit keys ``(depth, face id)``: the float32
depth's bits in the high word (non-negative floats order like their bit patterns) and the
face id in the low word, so the nearest face wins and exact ties go to the lowest face id.
The result depends on nothing but the input: deterministic.
"""

import numpy as np

from .spans import line_range, span_pixels

_EMPTY = np.iinfo(np.uint64).max
#: pixels interpolated at once
_PIXEL_BLOCK = 1 << 16


def edge_setup(P, F):
    """Edge-function coefficients of the triangles F over points P, oriented so inside is >= 0.

    Edge k of a face runs from corner k to k+1; ``e_k(c) = A_k c_y - B_k c_x - C_k`` is twice
    the signed area of (corner k, corner k+1, c), times the sign that makes the face's
    interior positive. Each edge is evaluated from its lower vertex id to its higher one and
    only then given its sign, so the two faces of a shared edge get exactly opposite values:
    a pixel centre on the edge is in both (the z-test then picks one), never in neither.

    Returns
    -------
    A, B, C : (m, 3) float64
    area2 : (m,) float64
        Twice the screen area, positive (zero for faces edge-on to the camera).
    """
    P = np.asarray(P, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    a, b = F, F[:, [1, 2, 0]]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    # np.take: much faster than fancy indexing for row gathers
    p = np.take(P, lo, axis=0)
    D = np.take(P, hi, axis=0) - p
    X = np.take(P, F, axis=0)
    E = X[:, [1, 2, 0]] - X
    area2 = E[:, 0, 0] * E[:, 1, 1] - E[:, 0, 1] * E[:, 1, 0]
    sign = np.where(area2 < 0, -1.0, 1.0)[:, None] * np.where(a > b, -1.0, 1.0)
    A, B = D[..., 0], D[..., 1]
    C = A * p[..., 1] - B * p[..., 0]
    return A * sign, B * sign, C * sign, np.abs(area2)


def rasterize(P, key, F, width, height, setup=None):
    """The nearest face at every pixel centre.

    Parameters
    ----------
    P : (n, 2) float64
        Vertex positions in pixels (x right, y down; pixel (i, j) has its centre at
        (i + 0.5, j + 0.5)).
    key : (n,) or (m, 3) float64
        Depth of each vertex (or of each face corner), non-negative, smaller nearer, affine
        in screen space (so that it interpolates linearly over a projected triangle; see
        `Camera.project`).
    F : (m, 3) int64
        Triangles, any winding (both sides are drawn). Faces of zero screen area (edge-on)
        cover nothing.
    width, height : int
    setup : tuple, optional
        ``edge_setup(P, F)``, when the caller has it already.

    Returns
    -------
    (height, width) int32
        Face id seen at each pixel, -1 where no face covers the centre.
    """
    W, H = int(width), int(height)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    X = np.take(np.asarray(P, dtype=np.float64), F, axis=0)
    Z = np.asarray(key, dtype=np.float64)
    Z = Z[F] if Z.ndim == 1 else Z.reshape(-1, 3)
    buf = np.full(W * H, _EMPTY, dtype=np.uint64)
    if len(F) >= 1 << 31:
        raise ValueError("too many faces for the 32-bit face ids of the z-buffer")
    lo = np.minimum(np.minimum(X[:, 0], X[:, 1]), X[:, 2])
    hi = np.maximum(np.maximum(X[:, 0], X[:, 1]), X[:, 2])
    with np.errstate(invalid="ignore"):
        i0 = np.maximum(np.ceil(lo[:, 0] - 0.5), 0)
        j0 = np.maximum(np.ceil(lo[:, 1] - 0.5), 0)
        i1 = np.minimum(np.floor(hi[:, 0] - 0.5), W - 1)
        j1 = np.minimum(np.floor(hi[:, 1] - 0.5), H - 1)
    A, B, C, area2 = edge_setup(P, F) if setup is None else setup
    live = np.isfinite(lo).all(axis=1) & np.isfinite(hi).all(axis=1) & (area2 > 0)
    # an empty box for dead faces
    i1 = np.where(live, i1, -1).astype(np.int64)
    i0 = np.where(live, i0, 0).astype(np.int64)
    j0 = np.where(live, j0, 0).astype(np.int64)
    j1 = np.where(live, j1, -1).astype(np.int64)
    inv = np.where(live, 1.0 / np.where(live, area2, 1.0), 0.0)
    # depth as a plane over the screen, z = zx x + zy y + z0 (corner c's weight is e_{c+1})
    Zr = Z[:, [2, 0, 1]] * inv[:, None]
    zx, zy, z0 = -(B * Zr).sum(axis=1), (A * Zr).sum(axis=1), -(C * Zr).sum(axis=1)

    def test(f, i, j):
        cx = i + 0.5
        cy = j + 0.5
        ok = np.ones(len(f), dtype=bool)
        for k in range(3):
            ok &= (A[f, k] * cy - C[f, k]) - B[f, k] * cx >= 0
        return ok

    def section(S, j):
        return line_range(S, j + 0.5)

    for f, px, py in span_pixels(X, i0, i1, j0, j1, section, (-0.5, -0.5), test):
        z = zx[f] * (px + 0.5) + zy[f] * (py + 0.5) + z0[f]
        zk = np.maximum(z, 0.0).astype(np.float32).view(np.uint32).astype(np.uint64)
        np.minimum.at(buf, py * W + px, (zk << np.uint64(32)) | f.astype(np.uint64))
    # the low words are the face ids; an empty pixel's low word is all ones, i.e. int32 -1
    low = buf.view(np.uint32)[0::2] if np.little_endian else buf.view(np.uint32)[1::2]
    return low.view(np.int32).reshape(H, W)


def interpolate(face, setup, q, attributes):
    """Perspective-correct values of per-corner attributes at the covered pixel centres.

    Parameters
    ----------
    face : (h, w) int
        Output of `rasterize`.
    setup : tuple
        ``edge_setup(P, F)`` of the same projection.
    q : (m, 3) float, or callable
        ``1 / z`` at each face corner (ones for orthographic). A callable takes face ids
        and returns their rows: only the faces seen are then ever looked at.
    attributes : (m, 3, d) float, or callable
        Attribute values at each face corner (UVs, normals, ...); a callable as for `q`.

    Returns
    -------
    pix : (k,) int64
        Flat indices of the covered pixels.
    values : (k, d) float32
        ``sum_c b_c q_c a_c / sum_c b_c q_c`` with ``b`` the screen barycentric coordinates:
        the attribute at the 3D point seen through the pixel centre.

    Notes
    -----
    Everything a pixel needs from its face is packed in one column per visible face and
    gathered once: random access over the faces is what costs, not the arithmetic.
    """
    w = face.shape[1]
    flat = face.ravel()
    pix = np.flatnonzero(flat >= 0)
    f = flat[pix]
    # compact to the faces seen (a large mesh at a small size shows few of its faces)
    seen = np.zeros(len(setup[3]), dtype=bool)
    seen[f] = True
    ids = np.flatnonzero(seen)
    f = (np.cumsum(seen) - 1)[f]
    A, B, C, area2 = (a[ids] for a in setup)
    q = q(ids) if callable(q) else np.asarray(q)[ids]
    attributes = attributes(ids) if callable(attributes) else np.asarray(attributes)[ids]
    inv = 1.0 / np.where(area2 > 0, area2, 1.0)[:, None]
    m, _, d = attributes.shape
    # barycentric weight of corner c is the edge function of edge c + 1 (opposite corner c)
    # one column per face (rows: normalized edge functions A, B, C per corner, q, the
    # attributes), so that every per-pixel operation below runs over long contiguous rows
    table = np.concatenate([(A * inv)[:, [1, 2, 0]], (B * inv)[:, [1, 2, 0]], (C * inv)[:, [1, 2, 0]],
                            np.asarray(q, dtype=np.float64).reshape(m, 3),
                            np.asarray(attributes, dtype=np.float64).transpose(0, 2, 1).reshape(m, 3 * d)],
                           axis=1).T.copy()
    out = np.empty((d, len(pix)), dtype=np.float32)
    # in blocks small enough for the caches (and for malloc to reuse, not to map fresh pages)
    for s0 in range(0, len(pix), _PIXEL_BLOCK):
        sl = slice(s0, s0 + _PIXEL_BLOCK)
        pb = pix[sl]
        t = np.take(table, f[sl], axis=1)
        cx = pb % w + 0.5
        cy = pb // w + 0.5
        b = [((t[c] * cy - t[6 + c]) - t[3 + c] * cx) * t[9 + c] for c in range(3)]
        tot = b[0] + b[1] + b[2]
        for j in range(d):
            a = t[12 + 3 * j:15 + 3 * j]
            out[j, sl] = (b[0] * a[0] + b[1] * a[1] + b[2] * a[2]) / tot
    return pix, out.T
