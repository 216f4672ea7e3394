"""Packing of charts into the unit square at one texel density, with a pixel-exact padding.

Each chart is rotated (no reflection) and translated; all charts share one uniform scale
``s`` (texels per 3D unit), so texel density is equal across charts. The guarantee is at
pixel level: on the ``R x R`` grid of `resolution`, no pixel conservatively covered by one
chart (`uvtool.atlas.raster.conservative_pixels`) lies within `padding` pixels (Chebyshev
distance) of a pixel covered by another chart, and every chart stays
``ceil(padding / 2)`` pixels from the border.

How
---
1. Every chart is turned to its minimum-area bounding rectangle (rotating calipers over the
   convex hull; a single chart instead to the angle of smallest bounding square).
2. At a trial scale ``s`` every chart gets a pixel footprint: the pixels its boundary
   segments touch (split into short pieces, conservative test grown by 1e-6 pixel), plus
   the pixels of its zero-area or clockwise triangles. For a chart whose triangles are
   counter-clockwise, every covered pixel lies, in its column and row, between touched
   ones (the winding number of the boundary is constant between them), so the per-column
   lowest/highest and per-row leftmost/rightmost touched pixels bound the coverage. These
   profiles are dilated by ``r = ceil(padding / 2)`` pixels: two disjoint dilated footprints
   are more than ``2r >= padding`` pixels apart. The cost scales with the boundary length,
   not the face count.
3. Charts, largest area first, are dropped onto a skyline ("tetris"): for each orientation
   (4 turns by 90 degrees; 8 orientations for charts above 0.1% of the atlas) and each
   column offset ``x`` (a coarse stride, then refined) the lowest ``y`` with
   ``y + bottom[c] >= skyline[x + c]``; the placement with the lowest resulting top plus
   mean empty height under the chart wins, and the skyline is raised to the chart's top
   profile. Integer offsets keep every footprint exact.
4. The scale is searched: pack into the full width, compare the used height with ``R``,
   rescale (height grows like ``s^2``), then bisect; the largest scale that fits is kept.
"""

import math

import numpy as np
from scipy import ndimage
from scipy.spatial import ConvexHull

from ..errors import InputError, ProcessingError
from .raster import _sat_pixels

#: grow of the footprint's pixel test, in pixels: absorbs the rounding of the final transform
_EPS = 1e-6
#: boundary segments are split into pieces at most this long (pixels) before the pixel test
_PIECE = 4.0
#: sentinel for empty profile entries
_BIG = 1 << 40


def _validate(charts):
    """Concatenate the charts: UV (N, 2), global faces (M, 3), offsets and chart ids."""
    if len(charts) == 0:
        raise InputError("pack_charts: no charts given")
    UVs, Fs = [], []
    for c, ch in enumerate(charts):
        try:
            UV, F = ch
        except (TypeError, ValueError):
            raise InputError(f"pack_charts: chart {c} is not a (UV, F) pair") from None
        UV = np.asarray(UV, dtype=np.float64)
        F = np.asarray(F, dtype=np.int64)
        if UV.ndim != 2 or UV.shape[1] != 2 or not np.isfinite(UV).all():
            raise InputError(f"pack_charts: chart {c}: UV must be a finite (k, 2) array")
        F = F.reshape(-1, 3) if F.size else np.zeros((0, 3), dtype=np.int64)
        if F.size and (F.min() < 0 or F.max() >= len(UV)):
            raise InputError(f"pack_charts: chart {c}: face indices out of range")
        UVs.append(UV)
        Fs.append(F)
    nv = np.array([len(u) for u in UVs], dtype=np.int64)
    nf = np.array([len(f) for f in Fs], dtype=np.int64)
    voff = np.r_[0, np.cumsum(nv)]
    V = np.concatenate(UVs) if voff[-1] else np.zeros((0, 2))
    F = np.concatenate([f + o for f, o in zip(Fs, voff[:-1])]) if nf.sum() else np.zeros((0, 3), np.int64)
    vchart = np.repeat(np.arange(len(charts)), nv)
    return V, F, voff, vchart, np.repeat(np.arange(len(charts)), nf)


def _boundary_segments(F, n_vertices):
    """Boundary chain of the faces: directed edges whose uses do not cancel.

    Parameters
    ----------
    F : (m, 3) int64
    n_vertices : int

    Returns
    -------
    S : (s, 2) int64
        Directed segments (each once): the 1-chain boundary of the sum of the oriented faces,
        so the winding number of `S` around a point is (#ccw - #cw) faces covering it.
    """
    a = F.reshape(-1)
    b = np.roll(F, -1, axis=1).reshape(-1)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo * n_vertices + hi
    order = np.argsort(key, kind="stable")
    key = key[order]
    sign = np.where(a < b, 1, -1)[order]
    start = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    net = np.add.reduceat(sign, start) if len(start) else np.zeros(0, np.int64)
    k = start[net != 0]
    net = net[net != 0]
    u, v = lo[order][k], hi[order][k]
    return np.where((net > 0)[:, None], np.stack([u, v], 1), np.stack([v, u], 1))


def _rect_angle(P, square=False):
    """Rotation angle turning the point set to its min-area (or min-square) bounding rectangle.

    Parameters
    ----------
    P : (k, 2) float64
    square : bool
        Minimize the larger side of the bounding box instead of its area (single charts).

    Returns
    -------
    float
        Angle ``t``: the points rotated by ``t`` (counter-clockwise) have that box.
    """
    try:
        H = P[ConvexHull(P).vertices]
    except Exception:  # fewer than 3 points, or collinear / coincident ones
        d = P - P[0]
        far = d[np.argmax((d * d).sum(1))] if len(P) else np.zeros(2)
        return -math.atan2(far[1], far[0]) if far.any() else 0.0
    e = np.roll(H, -1, axis=0) - H
    t = -np.arctan2(e[:, 1], e[:, 0])  # rotating calipers: one side along a hull edge
    if square:  # the smallest square is not always at an edge angle: add a fine grid
        t = np.r_[t, np.linspace(0, np.pi / 2, 361)]
    best, best_t = np.inf, 0.0
    for c0 in range(0, len(t), 512):  # (h, 512) projections at a time
        tt = t[c0:c0 + 512]
        cs, sn = np.cos(tt), np.sin(tt)
        x = H[:, :1] * cs - H[:, 1:] * sn
        y = H[:, :1] * sn + H[:, 1:] * cs
        w = x.max(0) - x.min(0)
        h = y.max(0) - y.min(0)
        score = np.maximum(w, h) if square else w * h
        k = int(np.argmin(score))
        if score[k] < best * (1 - 1e-12):  # the first of near-ties (deterministic)
            best, best_t = score[k], float(tt[k])
    return best_t


class _Charts:
    """Charts prepared once: rotated coordinates, boundary segments, extra triangles.

    Attributes
    ----------
    Q : (N, 2) float64 -- every vertex, rotated to its chart's box and shifted to min 0
    ext : (n, 2) float64 -- extents of each rotated chart
    seg : (s, 2) int64 -- boundary segments (vertex ids), seg_chart (s,)
    tri : (t, 3) int64 -- triangles rasterized in full (zero-area or clockwise, unused
        vertices as points, charts without boundary), tri_chart (t,)
    area : (n,) float64 -- chart areas
    angle : (n,) float64 -- rotation of each chart into its box
    """

    def __init__(self, charts):
        V, F, voff, vchart, fchart = _validate(charts)
        n = len(charts)
        self.n, self.voff = n, voff
        d1 = V[F[:, 1]] - V[F[:, 0]]
        d2 = V[F[:, 2]] - V[F[:, 0]]
        area2 = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        self.area = 0.5 * np.bincount(fchart, np.abs(area2), minlength=n)
        seg = _boundary_segments(F, max(len(V), 1))
        seg_chart = vchart[seg[:, 0]] if len(seg) else np.zeros(0, np.int64)
        # faces rasterized in full: not counter-clockwise, or in a chart without boundary
        no_bnd = np.bincount(seg_chart, minlength=n) == 0
        extra = (area2 <= 0) | no_bnd[fchart]
        used = np.zeros(len(V), dtype=bool)
        used[F.reshape(-1)] = True
        lone = np.flatnonzero(~used)
        self.tri = np.concatenate([F[extra], np.repeat(lone[:, None], 3, axis=1)])
        self.tri_chart = np.r_[fchart[extra], vchart[lone]]
        keep = ~no_bnd[seg_chart]
        self.seg, self.seg_chart = seg[keep], seg_chart[keep]
        # rotate each chart to its bounding rectangle (hull of its referenced vertices)
        self.angle = np.zeros(n)
        for c in range(n):
            P = V[voff[c]:voff[c + 1]]
            if len(P) >= 2:
                self.angle[c] = _rect_angle(P, square=(n == 1))
        self.vchart = vchart
        self.V = V
        # large footprints are also tried turned by 45 degrees
        self.variants = [self._turn(self.angle + a) for a in VARIANTS]

    def _turn(self, angle):
        """Rotate each chart by `angle` (n,); return (angle, Q shifted to min 0, extents)."""
        n, voff, V, vchart = self.n, self.voff, self.V, self.vchart
        cs, sn = np.cos(angle)[vchart], np.sin(angle)[vchart]
        Q = np.stack([cs * V[:, 0] - sn * V[:, 1], sn * V[:, 0] + cs * V[:, 1]], axis=1)
        nonempty = np.flatnonzero(np.diff(voff) > 0)
        lo = np.zeros((n, 2))
        hi = np.zeros((n, 2))
        if len(nonempty):
            lo[nonempty] = np.minimum.reduceat(Q, voff[nonempty], axis=0)
            hi[nonempty] = np.maximum.reduceat(Q, voff[nonempty], axis=0)
        return angle, Q - lo[vchart], hi - lo

    def profiles(self, s, r, v=0):
        """Dilated footprint profiles of every chart at scale `s` (pixels per unit).

        Returns
        -------
        dims : (n, 2) int64
            Footprint width and height ``(W, H)`` in pixels, margins of `r` included.
        cols, rows : lists of (W_c, 2) and (H_c, 2) int64 arrays
            Per column the lowest and highest footprint row; per row the leftmost and
            rightmost footprint column (``+-_BIG`` where empty).
        """
        n = self.n
        _, Q, ext = self.variants[v]
        q = Q * s + (r + 0.5)  # footprint-local pixel coordinates, first pixel r
        dims = (np.floor(ext * s + r + 0.5 + _EPS) + r + 1).astype(np.int64)
        # boundary segments in pieces of at most _PIECE pixels, as zero-area triangles
        A, B = q[self.seg[:, 0]], q[self.seg[:, 1]]
        npc = np.maximum(np.ceil(np.abs(B - A).max(axis=1) / _PIECE), 1).astype(np.int64)
        sid = np.repeat(np.arange(len(A)), npc)
        k = np.arange(len(sid)) - np.repeat(np.cumsum(npc) - npc, npc)
        f0 = (k / npc[sid])[:, None]
        f1 = ((k + 1) / npc[sid])[:, None]
        D = B[sid] - A[sid]
        P0 = A[sid] + D * f0
        P1 = A[sid] + D * f1
        X = np.concatenate([np.stack([P0, P1, P1], axis=1), q[self.tri]])
        owner = np.r_[self.seg_chart[sid], self.tri_chart]
        ncol = np.r_[0, np.cumsum(dims[:, 0])]
        nrow = np.r_[0, np.cumsum(dims[:, 1])]
        cbot = np.full(ncol[-1], _BIG)
        ctop = np.full(ncol[-1], -_BIG)
        rlft = np.full(nrow[-1], _BIG)
        rrgt = np.full(nrow[-1], -_BIG)
        for t, i, j in _sat_pixels(X, None, eps=_EPS):
            c = owner[t]
            np.minimum.at(cbot, ncol[c] + i, j)
            np.maximum.at(ctop, ncol[c] + i, j)
            np.minimum.at(rlft, nrow[c] + j, i)
            np.maximum.at(rrgt, nrow[c] + j, i)
        if r > 0:
            # dilation by r: each footprint has r empty columns/rows on both sides, so the
            # windows never mix two charts
            size = 2 * r + 1
            cbot = ndimage.minimum_filter1d(cbot, size, mode="constant", cval=_BIG) - r
            ctop = ndimage.maximum_filter1d(ctop, size, mode="constant", cval=-_BIG) + r
            rlft = ndimage.minimum_filter1d(rlft, size, mode="constant", cval=_BIG) - r
            rrgt = ndimage.maximum_filter1d(rrgt, size, mode="constant", cval=-_BIG) + r
        CP = np.stack([cbot, ctop], 1)
        RP = np.stack([rlft, rrgt], 1)
        cols = [CP[ncol[c]:ncol[c + 1]] for c in range(n)]  # views
        rows = [RP[nrow[c]:nrow[c + 1]] for c in range(n)]
        return dims, cols, rows


def _rotated_profile(k, W, H, col, row):
    """Column profile (bottom, top), width and height of a footprint turned by k * 90 degrees.

    Rotation k maps pixel (i, j) of a ``W x H`` footprint to: k=1 ``(H-1-j, i)``,
    k=2 ``(W-1-i, H-1-j)``, k=3 ``(j, W-1-i)`` (counter-clockwise turns).
    """
    if k == 0:
        return col[:, 0], col[:, 1], W, H
    if k == 1:
        return row[::-1, 0], row[::-1, 1], H, W
    if k == 2:
        return H - 1 - col[::-1, 1], H - 1 - col[::-1, 0], W, H
    return W - 1 - row[:, 1], W - 1 - row[:, 0], H, W


#: extra footprint orientations (radians, on top of the 4 turns by 90 degrees) tried for
#: charts covering more than _TURN_AREA of the atlas: 8 orientations in all
VARIANTS = (0.0, np.pi / 4)
_TURN_AREA = 1e-3
#: column offsets are first scanned with a stride of w // _STRIDE, then refined around the best
_STRIDE = 8


def _drop(sky, bot, top, xs):
    """Score dropping footprints (all orientations of one chart) at column offsets `xs`.

    Parameters
    ----------
    sky : (R + w,) int64
        First free row of every atlas column, then ``_BIG`` beyond the atlas.
    bot, top : (K, w) int64
        Lowest and highest footprint row per column of each orientation, padded with
        ``+-_BIG`` (empty columns).
    xs : (a,) int64
        Column offsets.

    Returns
    -------
    score : (K, a) int64
        Resulting chart top plus the mean height left empty under the chart (lower is
        better: low placements that follow the skyline).
    y : (K, a) int64
        Lowest row offset (``y + bot >= sky`` over the footprint).
    """
    w = bot.shape[1]
    win = sky[xs[:, None] + np.arange(w)]  # (a, w)
    y = np.maximum((win[None] - bot[:, None, :]).max(axis=2), 0)
    valid = bot < _BIG // 2
    nv = valid.sum(axis=1)
    under = (win[None] * valid[:, None, :]).sum(axis=2)  # skyline under the columns
    waste = nv[:, None] * y + np.where(valid, bot, 0).sum(axis=1)[:, None] - under
    score = y + top.max(axis=1)[:, None] + 1 + waste // np.maximum(nv, 1)[:, None]
    return score, y


def _skyline(order, profs, R):
    """Drop footprints onto a skyline of width R, in `order`, each at its best orientation.

    Parameters
    ----------
    order : (n,) int64
        Charts in placement order.
    profs : list of (dims, cols, rows)
        Footprint profiles (`_Charts.profiles`) of every orientation variant.
    R : int

    Returns
    -------
    height : int or inf
        Highest skyline row used (``> R``: the charts do not fit); ``inf`` when a chart fits
        the square in no orientation.
    place : (n, 4) int64
        Column offset, row offset, turn k (by k * 90 degrees) and variant of each chart.
    """
    sky = np.zeros(R + 2 * R + 2, dtype=np.int64)
    sky[R:] = _BIG  # beyond the atlas: never free
    place = np.zeros((len(order), 4), dtype=np.int64)
    for c in order:
        W0, H0 = profs[0][0][c]
        nvar = len(profs) if W0 * H0 > _TURN_AREA * R * R else 1
        opts = []  # (k, v, bot, top) of each orientation that fits the square
        for v in range(nvar):
            dims, cols, rows = profs[v]
            W, H = int(dims[c, 0]), int(dims[c, 1])
            for k in range(4):
                bot, top, w, h = _rotated_profile(k, W, H, cols[c], rows[c])
                if w <= R and h <= R:
                    opts.append((k, v, bot, top))
        if not opts:
            return math.inf, place
        w = max(len(o[2]) for o in opts)
        bot = np.full((len(opts), w), _BIG)
        top = np.full((len(opts), w), -_BIG)
        for i, o in enumerate(opts):
            bot[i, :len(o[2])] = o[2]
            top[i, :len(o[3])] = o[3]
        # coarse scan of the offsets, then every offset around the coarse winner
        st = max(2, w // _STRIDE) if R > 4 * _STRIDE else 1
        xs = np.arange(0, R, st)
        score, y = _drop(sky, bot, top, xs)
        i, j = np.unravel_index(int(np.argmin(score)), score.shape)
        if st > 1:
            xs = np.arange(max(0, xs[j] - st + 1), min(R - 1, xs[j] + st - 1) + 1)
            score, y = _drop(sky, bot[i:i + 1], top[i:i + 1], xs)
            j = int(np.argmin(score[0]))
        x, yy = int(xs[j]), int(y[0 if st > 1 else i, j])
        k, v, b, t = opts[i]
        sky[x:x + len(t)] = np.maximum(sky[x:x + len(t)], yy + t + 1)
        place[c] = (x, yy, k, v)
    return int(sky[:R].max()), place


def pack_charts(charts, resolution=2048, padding=4, texels_per_unit=None):
    """Pack charts into ``[0, 1]^2`` by rotations, translations and one common scale.

    Parameters
    ----------
    charts : list of (UV_i (k_i, 2) float64, F_i (m_i, 3) int64)
        Charts in 3D length units (equal texel density wanted), each a counter-clockwise disk
        without self-overlap; `F_i` indexes `UV_i`. Single triangles, tiny or zero-size
        charts are fine. Clockwise or zero-area faces are handled by rasterizing them whole.
    resolution : int
        Atlas size ``R`` in pixels; padding is guaranteed on this grid.
    padding : int
        Minimum gap: no pixel conservatively covered by one chart lies within `padding`
        pixels (Chebyshev) of a pixel covered by another; charts keep ``ceil(padding / 2)``
        pixels from the border.
    texels_per_unit : float or None
        Fixed scale (pixels per 3D unit). None: the largest scale found that fits.

    Returns
    -------
    placed : list of (k_i, 2) float64
        The charts' UVs in ``[0, 1]^2``: ``UV_i @ (s/R * Rot_i).T + t_i`` with ``Rot_i`` a
        rotation (determinant +1) and ``s = texels_per_unit`` common to all charts.
    info : dict
        ``texels_per_unit`` (float); ``utilization`` (float): fraction of the atlas area
        covered by the charts' triangles (pixel-centre utilization:
        `uvtool.atlas.raster.atlas_pixel_report`); ``rotations`` (n,) float64 angle of each
        chart's rotation in radians; ``translations`` (n, 2) float64; ``atlas_height_used``
        (int): footprint rows used, at most ``R``; ``trials`` (int): scales tried.

    Raises
    ------
    InputError
        Malformed charts.
    ProcessingError
        With `texels_per_unit`, when the charts do not fit into ``R x R``; without it, when
        no scale fits (more charts than the padded pixels can hold).

    Examples
    --------
    >>> import numpy as np
    >>> tri = (np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 1.0]]), np.array([[0, 1, 2]]))
    >>> placed, info = pack_charts([tri, tri], resolution=64, padding=2)
    >>> bool(all(((p >= 0) & (p <= 1)).all() for p in placed))
    True
    """
    R = int(resolution)
    pad = int(padding)
    if R < 1 or pad < 0:
        raise InputError("pack_charts: resolution must be >= 1 and padding >= 0")
    r = (pad + 1) // 2
    ch = _Charts(charts)
    order = np.argsort(-ch.area, kind="stable")  # largest first

    def attempt(s):
        profs = [ch.profiles(s, r, v) for v in range(len(ch.variants))]
        height, place = _skyline(order, profs, R)
        return height, (s, [p[0] for p in profs], place)

    trials = 0
    if texels_per_unit is not None:
        s = float(texels_per_unit)
        if not (s > 0 and math.isfinite(s)):
            raise InputError("pack_charts: texels_per_unit must be a positive number")
        height, best = attempt(s)
        trials = 1
        if height > R:
            need = "a chart wider than the atlas" if height == math.inf else f"{height} rows"
            raise ProcessingError(
                f"charts do not fit into a {R}x{R} atlas at {s:g} texels per unit "
                f"(padding {pad}): they need {need}; lower texels_per_unit or raise the resolution"
            )
        best_h = height
    else:
        best, best_h, trials = _search_scale(attempt, ch, R, r)
    s, dims, place = best
    return _finish(ch, s, r, R, dims, place, best_h, trials)


def _search_scale(attempt, ch, R, r, max_trials=12):
    """Largest scale found whose packing fits: rescale by sqrt(R / height), then bisect."""
    span = ch.variants[0][2].max() if ch.n else 0.0
    if span <= 0:  # only points: the scale does not matter
        h, best = attempt(1.0)
        if h > R:
            raise ProcessingError(f"{ch.n} charts do not fit into a {R}x{R} atlas with padding {2 * r}")
        return best, h, 1
    s_max = max(R - 2 * r - 2, 1) / span  # the longest chart side must fit the square
    total = ch.area.sum()
    s = min(s_max, math.sqrt(0.8 * R * R / total)) if total > 0 else s_max
    best, best_s, best_h, fail_s = None, 0.0, None, math.inf
    trials = 0
    while trials < max_trials or (best is None and trials < 60):
        h, res = attempt(s)
        trials += 1
        if h <= R:
            if s > best_s:
                best, best_s, best_h = res, s, h
        else:
            fail_s = min(fail_s, s)
        if best is not None and fail_s / best_s < 1.003:
            break
        if best is None:  # shrink; the height ratio gives the step when it is finite
            s *= 0.5 if h == math.inf else min(0.97, 0.995 * math.sqrt(R / h))
            if s < 1e-9 * s_max:
                break
        elif fail_s == math.inf:  # grow up to the bound
            if best_s >= s_max:
                break
            s = min(s_max, best_s * max(1.005, math.sqrt(R / max(best_h, 1))))
        else:  # between a fit and a failure: the height model's guess, kept inside
            guess = best_s * math.sqrt(R / max(best_h, 1))
            lo, hi = best_s * 1.001, fail_s / 1.001
            s = min(max(guess, lo), hi) if trials % 2 else math.sqrt(best_s * fail_s)
    if best is None:
        raise ProcessingError(
            f"{ch.n} charts do not fit into a {R}x{R} atlas with padding {2 * r} at any scale: "
            "raise the resolution or lower the padding"
        )
    return best, best_h, trials


def _finish(ch, s, r, R, dims, place, height, trials):
    """Apply the placements: rotation k * 90 degrees of the footprint, integer offsets."""
    n = ch.n
    vc = ch.vchart
    x, y, k, v = place[vc, 0], place[vc, 1], place[vc, 2], place[vc, 3]

    Q = np.choose(v[:, None], [var[1] for var in ch.variants])
    q = Q * s + (r + 0.5)
    dims = np.stack(dims)  # (variants, n, 2)
    W, H = dims[place[vc, 3], vc, 0], dims[place[vc, 3], vc, 1]
    qx, qy = q[:, 0], q[:, 1]
    # counter-clockwise turns of the footprint (see _rotated_profile), then the offset
    px = np.select([k == 0, k == 1, k == 2], [qx, H - qy, W - qx], qy) + x
    py = np.select([k == 0, k == 1, k == 2], [qy, qx, H - qy], W - qx) + y
    UV = np.stack([px, py], axis=1) / R
    placed = [UV[ch.voff[c]:ch.voff[c + 1]] for c in range(n)]
    angles = np.stack([var[0] for var in ch.variants])  # (variants, n)
    rot = angles[place[:, 3], np.arange(n)] + place[:, 2] * (np.pi / 2)
    rot = np.mod(rot + np.pi, 2 * np.pi) - np.pi
    # translation t_c of UV_c -> (s/R) Rot_c UV_c + t_c, read off each chart's first vertex
    trans = np.zeros((n, 2))
    has = np.flatnonzero(np.diff(ch.voff) > 0)
    v0 = ch.voff[has]
    cs, sn = np.cos(rot[has]), np.sin(rot[has])
    P0 = ch.V[v0]
    trans[has] = UV[v0] - (s / R) * np.stack([cs * P0[:, 0] - sn * P0[:, 1], sn * P0[:, 0] + cs * P0[:, 1]], 1)
    info = {
        "texels_per_unit": float(s),
        "utilization": float(ch.area.sum() * s * s / (R * R)),
        "rotations": rot,
        "translations": trans,
        "atlas_height_used": int(height),
        "trials": int(trials),
    }
    return placed, info
