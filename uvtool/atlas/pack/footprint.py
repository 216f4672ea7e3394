"""Chart footprints: the charts prepared once, and their pixel masks dilated by the padding.

Every chart is turned to its minimum-area bounding rectangle (rotating calipers over the
convex hull; a single chart instead to the angle of smallest bounding square) and shifted
to min 0 (`Charts`). At a trial scale ``s`` (pixels per 3D unit) a chart occupies a box of
``W x H`` pixels, margins of ``r = ceil(padding / 2)`` on every side included
(`Charts.dims`); its chart pixels start at ``r``. Two footprint forms, one per placement
strategy, are made from the same pieces: the boundary segments split into pieces at most
`_PIECE` long (zero-area triangles), plus the triangles rasterized in full (zero-area or
clockwise ones, unused vertices as points, charts without boundary), all tested
conservatively (`uvtool.raster.coverage`, grown by `_EPS`).

- `Charts.footprints` (grid strategy, `uvtool.atlas.pack.grid`): on cells of ``g x g``
  pixels, the cells the pieces touch and the cells whose centre has a nonzero winding
  number of the boundary (a cell the boundary does not touch is wholly inside or
  outside), dilated by ``ceil(r / g)`` cells: two disjoint footprints are more than
  ``2r >= padding`` pixels apart. Kept as vertical and horizontal cell runs, ``(a, 3)``
  int64 rows ``(i, j0, j1)`` and ``(b, 3)`` rows ``(j, i0, i1)``.
- `Charts.profiles` (skyline strategy, `uvtool.atlas.pack.skyline`; flat, all charts
  concatenated: `Charts.profile_arrays`, for `uvtool.atlas.pack.rows`): per column the
  lowest / highest and per row the leftmost / rightmost touched pixel, ``(W, 2)`` and
  ``(H, 2)`` int64 (``+-BIG`` where empty), dilated by ``r``: for a chart whose
  triangles are counter-clockwise every covered pixel lies, in its column and row,
  between touched ones.

Charts covering more than `TURN_AREA` of the atlas are also tried turned by the extra
angles of `VARIANTS` (none by default: charts stay aligned with their best rectangle); every
form exists per variant ``v``.

Charts come as a list of ``(UV, F)`` pairs or, for very many, concatenated (`ChartArrays`,
validated as a whole); with ``fast_angles`` the bounding rectangles of small charts are
found all at once (`rect_angles`).
"""

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...geometry.hull import convex_hull_2d
from ...raster.coverage import TRIANGLE_BLOCK, sat_pixels
from ...raster.fill import fill_set
from ...raster.window import window_max, window_min
from .compiled import LOOPS

#: grow of the footprint's pixel test, in pixels: absorbs the rounding of the final transform
_EPS = 1e-6
#: boundary segments are split into pieces at most this long (pixels or cells) before the
#: pixel test
_PIECE = 4.0
#: sentinel for empty skyline profile entries
BIG = 1 << 40
#: footprint orientations (radians from each chart's best rectangle, on top of the 4 turns by
#: 90 degrees) tried for charts covering more than TURN_AREA of the atlas. Only the rectangle's
#: own: a chart turned by 45 degrees puts hard-surface texels and lightmap rows on the
#: diagonal, for +-1.5% utilization either way (building 0.854 -> 0.865, spot 0.714 -> 0.701)
VARIANTS = (0.0,)
TURN_AREA = 1e-3


def entry_blocks(length, size):
    """Consecutive ranges ``[c0, c1)`` of items (entries per item: `length`) of at most `size`
    entries each (one item alone where it has more): big temporaries made a block at a time."""
    off = np.r_[0, np.cumsum(length)]
    n, c0 = len(length), 0
    while c0 < n:
        c1 = max(c0 + 1, int(np.searchsorted(off, off[c0] + size, side="right")) - 1)
        yield c0, min(c1, n)
        c0 = c1


@dataclass
class ChartArrays:
    """Many charts as concatenated arrays: the bulk form of `uvtool.atlas.pack.pack_charts`'s input.

    Attributes
    ----------
    UV : (N, 2) float64
        Every chart's vertices, chart after chart (chart ``c`` owns rows ``voff[c]:voff[c + 1]``).
    F : (M, 3) int64
        Every chart's faces, chart after chart (rows ``foff[c]:foff[c + 1]``), indexing `UV`
        (each face the vertices of its own chart).
    voff, foff : (n + 1,) int64
        Offsets of the charts' vertices and faces.
    """

    UV: np.ndarray
    F: np.ndarray
    voff: np.ndarray
    foff: np.ndarray

    @property
    def n(self):
        return len(self.voff) - 1


def chart_arrays(charts):
    """Concatenate a list of charts ``(UV_i (k_i, 2), F_i (m_i, 3))`` (F_i indexing UV_i), validated.

    Returns
    -------
    ChartArrays

    Raises
    ------
    InputError
        Malformed charts.
    """
    if isinstance(charts, ChartArrays):
        return _checked_arrays(charts)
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
    return ChartArrays(V, F, voff, np.r_[0, np.cumsum(nf)])


def _checked_arrays(ca):
    """`ChartArrays` validated as a whole (vectorized: no loop over the charts)."""
    UV = np.asarray(ca.UV, dtype=np.float64).reshape(-1, 2)
    F = np.asarray(ca.F, dtype=np.int64).reshape(-1, 3)
    voff = np.asarray(ca.voff, dtype=np.int64)
    foff = np.asarray(ca.foff, dtype=np.int64)
    n = len(voff) - 1
    if n < 1:
        raise InputError("pack_charts: no charts given")
    if (len(foff) != n + 1 or voff[0] != 0 or foff[0] != 0 or voff[-1] != len(UV) or foff[-1] != len(F)
            or np.any(np.diff(voff) < 0) or np.any(np.diff(foff) < 0)):
        raise InputError("pack_charts: chart offsets do not match the arrays")
    if not np.isfinite(UV).all():
        raise InputError("pack_charts: UV must be finite")
    if len(F):
        fchart = np.repeat(np.arange(n), np.diff(foff))
        if np.any(F < voff[fchart, None]) or np.any(F >= voff[fchart + 1, None]):
            raise InputError("pack_charts: face indices out of range of their chart")
    return ChartArrays(UV, F, voff, foff)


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


#: near-ties of `_rect_angle` are rescored by projecting every hull vertex up to this many
#: (vertex, angle) pairs
_EXACT_TIES = 1 << 20
#: hulls with at most this many (vertex, angle) pairs get every angle scored by projection
_PROJECT_ALL = 1 << 13
#: projections of the near-ties made this many at a time (a round 1000-vertex chart: 24 MB of
#: temporaries at once before, 2 MB now; the same scores)
_TIES_BLOCK = 1 << 17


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
        H = P[convex_hull_2d(P)]
    except ValueError:  # fewer than 3 points, or collinear / coincident ones
        d = P - P[0]
        far = d[np.argmax((d * d).sum(1))] if len(P) else np.zeros(2)
        return -math.atan2(far[1], far[0]) if far.any() else 0.0
    e = np.roll(H, -1, axis=0) - H
    t = -np.arctan2(e[:, 1], e[:, 0])  # rotating calipers: one side along a hull edge
    if square:  # the smallest square is not always at an edge angle: add a fine grid
        t = np.r_[t, np.linspace(0, np.pi / 2, 361)]
    if len(t) * len(H) <= _PROJECT_ALL:
        # few hull vertices: every angle scored by projecting them all (the near-ties below
        # get exactly these scores, the others cannot win: the same angle, less work)
        near = np.arange(len(t))
        score = np.empty(len(t))
    else:
        w, h = _rotated_extents(H, t)
        score = np.maximum(w, h) if square else w * h
        # the near-best ones again by projecting every hull vertex, so that ties fall as they
        # did when every angle was scored that way (only these can win the rule below); not
        # where that is the quadratic work avoided (a round chart: every angle is a near-tie)
        near = np.flatnonzero(score <= score.min() * (1 + 1e-9))
    if len(near) * len(H) <= _EXACT_TIES:
        step = max(1, _TIES_BLOCK // len(H))  # (hull x angles) projections of a few MB at a time
        for b in range(0, len(near), step):
            nb = near[b:b + step]
            cs, sn = np.cos(t[nb]), np.sin(t[nb])
            x = H[:, :1] * cs - H[:, 1:] * sn
            y = H[:, :1] * sn + H[:, 1:] * cs
            w, h = x.max(0) - x.min(0), y.max(0) - y.min(0)
            score[nb] = np.maximum(w, h) if square else w * h
    best, best_t = np.inf, 0.0
    for c0 in range(0, len(t), 512):  # blocks of 512 as the projections were once made: the same ties
        k = c0 + int(np.argmin(score[c0:c0 + 512]))
        if score[k] < best * (1 - 1e-12):  # the first of near-ties (deterministic)
            best, best_t = score[k], float(t[k])
    return best_t


def rect_area(P):
    """Area of the least bounding rectangle of the points P (k, 2), at any rotation (as the
    packer turns a chart: `_rect_angle`); 0 for fewer than three points or collinear ones."""
    if len(P) < 3:
        return 0.0
    t = _rect_angle(P)
    c, s = math.cos(t), math.sin(t)
    x, y = P[:, 0] * c - P[:, 1] * s, P[:, 0] * s + P[:, 1] * c
    return float(np.ptp(x) * np.ptp(y))


def _rotated_extents(H, t):
    """Widths and heights of the convex polygon H turned by each angle t.

    H (h, 2) counter-clockwise (`uvtool.geometry.hull.convex_hull_2d`); t (T,) radians. Each extent is two
    support values, found by bisection over the hull's outward normal angles (increasing
    along a counter-clockwise hull): O((h + T) log h) instead of all h x T projections (a
    10,000-vertex disk chart: 0.02 s instead of 1.3 s). The bisected vertex and its two
    neighbours are projected, which absorbs the rounding of angles at ties.
    """
    h = len(H)
    e = np.roll(H, -1, axis=0) - H
    a = np.unwrap(np.arctan2(e[:, 1], e[:, 0])) - np.pi / 2  # outward normal of edge i
    near = np.arange(-1, 2)

    def support(d):
        k = np.searchsorted(a, a[0] + np.mod(d - a[0], 2 * np.pi)) % h
        P = H[(k[:, None] + near) % h]  # (T, 3, 2)
        return np.max(P[..., 0] * np.cos(d)[:, None] + P[..., 1] * np.sin(d)[:, None], axis=1)

    return support(-t) + support(np.pi - t), support(np.pi / 2 - t) + support(1.5 * np.pi - t)


#: charts with at most this many vertices get their bounding rectangle from all vertex pairs at
#: once (`_small_rect_angles`, with ``fast_angles``) instead of a convex hull each
SMALL_CHART = 8


def _small_rect_angles(V, start, k):
    """Angles turning charts of `k` vertices each to a min-area bounding rectangle, vectorized.

    The directions of all vertex pairs contain those of the hull edges (rotating calipers), so
    the least area is the exact minimum; of near-ties (within 1e-9) the one along the longest
    pair wins (for a triangle: its longest edge, a box of twice its area).

    Parameters
    ----------
    V : (N, 2) float64
    start : (c,) int64
        First vertex of each chart (its vertices are ``start + 0 .. k - 1``).
    k : int

    Returns
    -------
    (c,) float64
    """
    P = V[start[:, None] + np.arange(k)]  # (c, k, 2)
    a, b = np.triu_indices(k, 1)
    E = P[:, b] - P[:, a]  # (c, p, 2)
    t = -np.arctan2(E[..., 1], E[..., 0])
    L2 = (E * E).sum(-1)
    cs, sn = np.cos(t)[..., None], np.sin(t)[..., None]
    px, py = P[:, None, :, 0], P[:, None, :, 1]  # (c, 1, k)
    x = px * cs - py * sn  # (c, p, k)
    y = px * sn + py * cs
    area = (x.max(-1) - x.min(-1)) * (y.max(-1) - y.min(-1))
    area[L2 == 0] = np.inf
    best = area.min(1, keepdims=True)
    near = area <= best * (1 + 1e-9)
    pick = np.argmax(np.where(near, L2, -1.0), axis=1)
    return np.where(np.isfinite(best[:, 0]), t[np.arange(len(t)), pick], 0.0)


def rect_angles(V, voff, fast=False):
    """Rotation of each chart into its min-area bounding rectangle (one chart: smallest square).

    Parameters
    ----------
    V : (N, 2) float64
    voff : (n + 1,) int64
        Chart offsets into `V`.
    fast : bool
        Charts of at most `SMALL_CHART` vertices vectorized (`_small_rect_angles`; the same least
        area, near-ties may turn the other way), the others by `_rect_angle` one by one.

    Returns
    -------
    (n,) float64
    """
    n = len(voff) - 1
    angle = np.zeros(n)
    nv = np.diff(voff)
    todo = np.flatnonzero(nv >= 2)
    if fast and n > 1:
        for k in range(2, SMALL_CHART + 1):
            idx = np.flatnonzero(nv == k)
            step = max(1, (1 << 22) // (k * k * k))  # (c, p, k) temporaries of a few MB
            for c0 in range(0, len(idx), step):
                sel = idx[c0:c0 + step]
                angle[sel] = _small_rect_angles(V, voff[sel], k)
        todo = todo[nv[todo] > SMALL_CHART]
    for c in todo:
        angle[c] = _rect_angle(V[voff[c]:voff[c + 1]], square=(n == 1))
    return angle


def _piece_blocks(A, B, piece=_PIECE):
    """Segments ``A -> B`` (s, 2) cut into ``max(ceil(max|B - A| / piece), 1)`` equal pieces,
    about `TRIANGLE_BLOCK` pieces at a time: ``(sid, P0, P1)``, the segment of each piece and
    its ends ``A + (B - A) k / npc`` (the order of operations `_packc.segment_cells` repeats)."""
    npc = np.maximum(np.ceil(np.abs(B - A).max(axis=1, initial=0) / piece), 1).astype(np.int64)
    for s0, s1 in entry_blocks(npc, TRIANGLE_BLOCK):
        n = npc[s0:s1]
        sid = np.repeat(np.arange(s0, s1), n)
        k = np.arange(len(sid)) - np.repeat(np.cumsum(n) - n, n)
        D = B[sid] - A[sid]
        yield sid, A[sid] + D * (k / npc[sid])[:, None], A[sid] + D * ((k + 1) / npc[sid])[:, None]


def segment_cells(canvas, A, B, seg_chart, base, st, W, H, eps=_EPS, piece=_PIECE):
    """Mark the cells whose closed square, grown by `eps`, meets a boundary segment.

    Each segment ``A -> B`` is cut into ``npc = max(ceil(max|B - A| / piece), 1)`` equal
    pieces (ends ``A + (B - A) k / npc``); a piece meets the cell ``(i, j)`` (the square
    ``[i, i + 1] x [j, j + 1]``) when their boxes overlap and the cell centre is within
    ``(1/2 + eps)(|n_x| + |n_y|)`` of the piece's line along its normal ``n`` (the separating
    axes of a segment and a square). The same float64 operations in the compiled loop
    (``_packc.segment_cells``) and here: the same cells.

    Parameters
    ----------
    canvas : (N,) bool, C-contiguous
        Blocks of ``(H[c] + 2) x st[c]`` cells from ``base[c]``: cell ``(i, j)`` of chart ``c``
        at ``base[c] + (j + 1) st[c] + i``; written in place.
    A, B : (s, 2) float64
        Segment ends in cell units (footprint-local).
    seg_chart : (s,) int64
    base : (n + 1,) int64; st, W, H : (n,) int64
        Cells outside ``0 <= i < W[c]``, ``0 <= j < H[c]`` are left out (the footprints'
        margins keep them from occurring; a guard, not a clip of real cells).
    """
    A = np.ascontiguousarray(A, dtype=np.float64).reshape(-1, 2)
    B = np.ascontiguousarray(B, dtype=np.float64).reshape(-1, 2)
    seg_chart = np.ascontiguousarray(seg_chart, dtype=np.int64)
    if LOOPS.enabled:
        LOOPS.native.segment_cells(canvas.view(np.uint8), A, B, seg_chart, *(np.ascontiguousarray(x, dtype=np.int64)
                                                                            for x in (base, st, W, H)),
                                   float(eps), float(piece))
        return
    for sid, P0, P1 in _piece_blocks(A, B, piece):
        lo, hi = np.minimum(P0, P1), np.maximum(P0, P1)
        i0 = np.ceil(lo[:, 0] - eps).astype(np.int64) - 1
        j0 = np.ceil(lo[:, 1] - eps).astype(np.int64) - 1
        ni = np.floor(hi[:, 0] + eps).astype(np.int64) - i0 + 1
        nj = np.floor(hi[:, 1] + eps).astype(np.int64) - j0 + 1
        cnt = ni * nj  # candidate cells of each piece's box
        pc = np.repeat(np.arange(len(sid)), cnt)
        q = np.arange(len(pc)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        i = i0[pc] + q % ni[pc]
        j = j0[pc] + q // ni[pc]
        fi, fj = i.astype(np.float64), j.astype(np.float64)
        a, b = P0[pc], P1[pc]
        nx, ny = a[:, 1] - b[:, 1], b[:, 0] - a[:, 0]
        dist = nx * (fi + 0.5 - a[:, 0]) + ny * (fj + 0.5 - a[:, 1])
        ok = ((fi - eps <= hi[pc, 0]) & (fi + 1.0 + eps >= lo[pc, 0]) & (fj - eps <= hi[pc, 1])
              & (fj + 1.0 + eps >= lo[pc, 1]) & (np.abs(dist) <= (0.5 + eps) * (np.abs(nx) + np.abs(ny))))
        c = seg_chart[sid[pc]]
        ok &= (i >= 0) & (i < W[c]) & (j >= 0) & (j < H[c])
        canvas[base[c[ok]] + (j[ok] + 1) * st[c[ok]] + i[ok]] = True


class Charts:
    """Charts prepared once: rotated coordinates, boundary segments, extra triangles.

    Parameters
    ----------
    charts : list of (UV_i (k_i, 2) float64, F_i (m_i, 3) int64), or ChartArrays
        As `uvtool.atlas.pack.pack_charts` takes them.
    fast_angles : bool
        Bounding rectangles of small charts vectorized (`rect_angles`): for very many charts.

    Attributes
    ----------
    n : int -- number of charts
    V : (N, 2) float64 -- every vertex, charts concatenated; voff (n + 1,) int64 offsets,
        vchart (N,) int64 chart of each vertex
    seg : (s, 2) int64 -- boundary segments (vertex ids), seg_chart (s,)
    tri : (t, 3) int64 -- triangles rasterized in full (zero-area or clockwise, unused
        vertices as points, charts without boundary), tri_chart (t,)
    area : (n,) float64 -- chart areas
    angle : (n,) float64 -- rotation of each chart into its box
    variants : list of (angle (n,), Q (N, 2), ext (n, 2)) -- per orientation variant
        (`VARIANTS`): rotation of each chart, every vertex rotated and shifted to min 0,
        extents of each rotated chart
    """

    def __init__(self, charts, fast_angles=False):
        ca = chart_arrays(charts)
        V, F, voff = ca.UV, ca.F, ca.voff
        n = ca.n
        vchart = np.repeat(np.arange(n), np.diff(voff))
        fchart = np.repeat(np.arange(n), np.diff(ca.foff))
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
        # rotate each chart to its bounding rectangle (of all its vertices)
        self.angle = rect_angles(V, voff, fast_angles)
        self.vchart = vchart
        self.V = V
        # (with VARIANTS beyond the first, large footprints are also tried turned by those angles)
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

    def dims(self, s, r, v=0, g=1):
        """Footprint width and height ``(W, H)`` in pixels, margins of `r` included, rounded
        up to multiples of the cell size `g`."""
        W = np.floor(self.variants[v][2] * s + r + 0.5 + _EPS) + r + 1
        return (g * np.ceil(W / g)).astype(np.int64)

    def _pieces(self, q):
        """Boundary pieces (`_piece_blocks`, as zero-area triangles) and full triangles of every
        chart at coordinates `q` (N, 2): ``(X (t, 3, 2) float64, owner (t,) int64)`` blocks of
        about `TRIANGLE_BLOCK` triangles to rasterize conservatively (a soup's millions of
        pieces are never held at once)."""
        for sid, P0, P1 in _piece_blocks(q[self.seg[:, 0]], q[self.seg[:, 1]]):
            yield np.stack([P0, P1, P1], axis=1), self.seg_chart[sid]
        for t0 in range(0, len(self.tri), TRIANGLE_BLOCK):
            yield q[self.tri[t0:t0 + TRIANGLE_BLOCK]], self.tri_chart[t0:t0 + TRIANGLE_BLOCK]

    def profiles(self, s, r, v=0):
        """Dilated footprint profiles of every chart at scale `s` (pixels per unit).

        Returns
        -------
        dims : (n, 2) int64
            Footprint width and height ``(W, H)`` in pixels, margins of `r` included.
        cols, rows : lists of (W_c, 2) and (H_c, 2) int64 arrays
            Per column the lowest and highest footprint row; per row the leftmost and
            rightmost footprint column (``+-BIG`` where empty).
        """
        dims, CP, RP, ncol, nrow = self.profile_arrays(s, r, v)
        cols = [CP[ncol[c]:ncol[c + 1]] for c in range(self.n)]  # views
        rows = [RP[nrow[c]:nrow[c + 1]] for c in range(self.n)]
        return dims, cols, rows

    def profile_arrays(self, s, r, v=0):
        """`profiles` of every chart concatenated, as flat arrays.

        Returns
        -------
        dims : (n, 2) int64
        CP : (sum W, 2) int64
            Column profiles, chart after chart (chart ``c``: rows ``ncol[c]:ncol[c + 1]``).
        RP : (sum H, 2) int64
            Row profiles (chart ``c``: rows ``nrow[c]:nrow[c + 1]``).
        ncol, nrow : (n + 1,) int64
        """
        q = self.variants[v][1] * s + (r + 0.5)  # footprint-local pixel coordinates, first pixel r
        dims = self.dims(s, r, v)
        blocks = self._pieces(q)
        ncol = np.r_[0, np.cumsum(dims[:, 0])]
        nrow = np.r_[0, np.cumsum(dims[:, 1])]
        cbot = np.full(ncol[-1], BIG)
        ctop = np.full(ncol[-1], -BIG)
        rlft = np.full(nrow[-1], BIG)
        rrgt = np.full(nrow[-1], -BIG)
        for X, owner in blocks:
            for t, i, j in sat_pixels(X, None, eps=_EPS, chunk=_CHUNK):
                c = owner[t]
                np.minimum.at(cbot, ncol[c] + i, j)
                np.maximum.at(ctop, ncol[c] + i, j)
                np.minimum.at(rlft, nrow[c] + j, i)
                np.maximum.at(rrgt, nrow[c] + j, i)
        if r > 0:
            # dilation by r: each footprint has r empty columns/rows on both sides, so the
            # windows never mix two charts
            size = 2 * r + 1
            cbot = window_min(cbot, size, cval=BIG) - r
            ctop = window_max(ctop, size, cval=-BIG) + r
            rlft = window_min(rlft, size, cval=BIG) - r
            rrgt = window_max(rrgt, size, cval=-BIG) + r
        return dims, np.stack([cbot, ctop], 1), np.stack([rlft, rrgt], 1), ncol, nrow

    def footprints(self, s, r, v=0, which=None, g=1):
        """Dilated footprints of charts `which` at scale `s` (pixels per unit), as cell runs.

        On cells of ``g x g`` pixels (the footprint's corner at a cell corner), the
        footprint of a chart is: the cells its boundary pieces touch (conservative test),
        the cells of its zero-area or clockwise triangles, and the cells whose centre has a
        nonzero winding number of the boundary; then dilated by ``ceil(r / g)`` cells and
        clipped to the box. It contains every cell holding a pixel within Chebyshev distance
        `r` of a pixel the chart covers conservatively (chart pixels start at ``r``).

        Parameters
        ----------
        s : float
        r : int
        v : int
            Orientation variant (`VARIANTS`).
        which : (k,) int64 or None
            Charts to rasterize (None: all).
        g : int
            Cell size in pixels.

        Returns
        -------
        dims : (n, 2) int64
            ``(W, H)`` in pixels of every chart (`dims`).
        runs : dict
            ``c -> (cols, rows)``: ``cols`` (a, 3) int64 rows ``(i, j0, j1)``, the vertical
            cell runs of cell column ``i`` (sorted by column); ``rows`` (b, 3) int64 rows
            ``(j, i0, i1)``, the horizontal runs of cell row ``j``.
        """
        n = self.n
        q = (self.variants[v][1] * s + (r + 0.5)) / g  # footprint-local cell coordinates
        dims = self.dims(s, r, v, g)
        sel = np.ones(n, bool) if which is None else np.zeros(n, bool)
        if which is not None:
            sel[which] = True
        W, H = dims[:, 0] // g, dims[:, 1] // g
        st = W + 1  # one empty column closes every row, one empty row above and below
        base = np.r_[0, np.cumsum(np.where(sel, (H + 2) * st, 0))]
        canvas = np.zeros(int(base[-1]), dtype=bool)
        ks = sel[self.seg_chart]
        A, B, seg_chart = q[self.seg[ks, 0]], q[self.seg[ks, 1]], self.seg_chart[ks]
        segment_cells(canvas, A, B, seg_chart, base, st, W, H)
        kt = sel[self.tri_chart]
        tri, tri_chart = self.tri[kt], self.tri_chart[kt]
        for t0 in range(0, len(tri), TRIANGLE_BLOCK):
            owner = tri_chart[t0:t0 + TRIANGLE_BLOCK]
            for t, j, a, b in sat_pixels(q[tri[t0:t0 + TRIANGLE_BLOCK]], None, eps=_EPS, chunk=_CHUNK, as_runs=True):
                c = owner[t]
                fill_set(canvas, base[c] + (j + 1) * st[c] + a, np.maximum(b - a + 1, 0))
        # winding number at cell centres, by the signed crossings of the centre rows: each
        # row of a block sums to zero (closed chains), so one cumulative sum serves all blocks
        lo, hi = np.minimum(A[:, 1], B[:, 1]), np.maximum(A[:, 1], B[:, 1])
        j0 = np.ceil(lo - 0.5).astype(np.int64)  # rows with lo <= j + 0.5 < hi
        cnt = np.maximum(np.ceil(hi - 0.5).astype(np.int64) - j0, 0)
        if cnt.sum():
            delta = np.zeros(len(canvas), dtype=np.int32)  # (numpy's int32 running sums: twice int16's speed)
            # segments in blocks of about _CROSSINGS row crossings (long edges cross many rows)
            ends = np.searchsorted(np.cumsum(cnt), np.arange(_CROSSINGS, int(cnt.sum()) + _CROSSINGS, _CROSSINGS))
            s0 = 0
            for s1 in np.unique(np.minimum(np.maximum(ends + 1, 1), len(A))):
                blk = slice(s0, int(s1))
                cb = cnt[blk]
                sid = s0 + np.repeat(np.arange(len(cb)), cb)
                s0 = int(s1)
                if not len(sid):
                    continue
                jj = j0[sid] + np.arange(len(sid)) - np.repeat(np.cumsum(cb) - cb, cb)
                a, bb = A[sid], B[sid]
                xc = a[:, 0] + (jj + 0.5 - a[:, 1]) * (bb[:, 0] - a[:, 0]) / (bb[:, 1] - a[:, 1])
                c = seg_chart[sid]
                i0 = np.clip(np.floor(xc + 0.5), 0, W[c]).astype(np.int64)  # first centre right of it
                np.add.at(delta, base[c] + (jj + 1) * st[c] + i0,
                          np.where(bb[:, 1] > a[:, 1], -1, 1).astype(np.int32))
            if LOOPS.enabled:
                LOOPS.native.winding_fill(canvas.view(np.uint8), delta)
            else:
                canvas |= np.cumsum(delta, out=delta) != 0
        d = -(-r // g)
        runs = {}
        if LOOPS.enabled:  # (the same runs as the loop below)
            cs = np.flatnonzero(sel).astype(np.int64)
            out = LOOPS.native.footprint_runs(canvas.view(np.uint8), base[:-1].astype(np.int64),
                                              H.astype(np.int64), W.astype(np.int64), cs, d)
            cols, co, rws, ro = (np.frombuffer(b or b"", dtype=np.int64) for b in out)
            cols, rws = cols.reshape(-1, 3), rws.reshape(-1, 3)
            for q, c in enumerate(cs.tolist()):
                runs[c] = (cols[co[q]:co[q + 1]], rws[ro[q]:ro[q + 1]])
            return dims, runs
        for c in np.flatnonzero(sel):
            Bm = canvas[base[c]:base[c + 1]].reshape(H[c] + 2, st[c])
            if d > 0:
                Bm = _dilate(Bm, d)
                Bm[0] = Bm[-1] = False  # clip to the box
                Bm[:, -1] = False
            runs[c] = _runs(Bm)
        return dims, runs


#: (triangle, pixel) triples rasterized at once: a sixteenth of `uvtool.raster.spans.CHUNK`
#: (temporaries of about 5 MB instead of 70 at every scale trial, for no measurable time)
_CHUNK = 1 << 15
#: row crossings of boundary segments handled at once by the winding count of `footprints`
_CROSSINGS = 1 << 18


def _dilate(Bm, d):
    """Boolean image `Bm` dilated by ``d`` in both axes (a ``(2d + 1)^2`` square), by shifted ors."""
    out = Bm.copy()
    for k in range(1, d + 1):
        out[k:] |= Bm[:-k]
        out[:-k] |= Bm[k:]
    mid = out.copy()
    for k in range(1, d + 1):
        out[:, k:] |= mid[:, :-k]
        out[:, :-k] |= mid[:, k:]
    return out


def _sparse_nonzero(x):
    """`np.flatnonzero` of a contiguous boolean array with few True entries: words of 8
    entries first, then the entries of the nonzero words."""
    x = x.reshape(-1)
    m = len(x) // 8 * 8
    nz = np.flatnonzero(x[:m].view(np.uint64))
    r, c = np.nonzero(x[:m].reshape(-1, 8)[nz])
    return np.r_[nz[r] * 8 + c, np.flatnonzero(x[m:]) + m]


def _runs(Bm, p=1):
    """Vertical and horizontal runs of a block image ``(H + 2p, W + 1)`` (rows, columns).

    The first and last rows and the last column of `Bm` are empty, so along a column (and
    along the image read row after row) the changes of value alternate start, end, start,
    end: the changes between rows j and j + 1, ordered by column then row, and the changes
    between consecutive entries of the flat image, give the runs.
    """
    Wp = Bm.shape[1]
    t = _sparse_nonzero(Bm[1:] != Bm[:-1])  # between rows j and j + 1 at t = j * Wp + i
    j, i = np.divmod(t, Wp)
    t = t[np.lexsort((j, i))]
    j, i = np.divmod(t, Wp)
    cols = np.stack([i[0::2], j[0::2] + 1 - p, j[1::2] - p], axis=1)
    f = Bm.reshape(-1)
    t = _sparse_nonzero(f[1:] != f[:-1])
    s, e = t[0::2] + 1, t[1::2]
    rows = np.stack([s // Wp - p, s % Wp, e % Wp], axis=1)
    return cols.astype(np.int64), rows.astype(np.int64)
