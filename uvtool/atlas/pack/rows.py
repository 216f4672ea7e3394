"""The row placement strategy, for very many charts: whole rows of footprints at a time.

Used from `uvtool.atlas.pack.search.ROWS_MIN_CHARTS` charts on (soups of triangles, many
small parts), where placing charts one by one (`uvtool.atlas.pack.skyline`) costs a Python
step per chart and orientation. Here the work per scale trial is a few vectorized passes
over all footprints plus one short step per row.

Each chart comes as its dilated footprint profiles
(`uvtool.atlas.pack.footprint.Charts.profile_arrays`): per column the lowest and highest
footprint row, per row the leftmost and rightmost column, ``+-BIG`` where empty.

1. Orientation: every footprint lies flat (width >= height, a quarter turn where needed),
   and every other chart in placement order is turned by a half turn more, so that
   neighbours interlock (a triangle standing on its longest edge, then one hanging from it).
2. Order: decreasing height (then width, then chart index).
3. Neighbours in that order are pushed together along their rows: the offset between
   consecutive footprints is the least one at which their row spans do not meet, computed
   for all pairs at once (`_gaps`). In a row of charts at one height, sorted by decreasing
   height, every row of a footprint is also a row of the one before it, and footprints have
   no empty row (`turn_profiles` fills any), so consecutive charts apart in every row are
   apart from every earlier chart of the row too.
4. Rows are laid onto a skyline (the first free pixel row of every column): the lowest
   column starts a run of columns whose skyline lies at most half the next chart's height
   above it; as many consecutive charts as fit its width form a row, lifted as one until its
   union bottom profile clears the skyline; the skyline then rises to the row's top
   profile. A run too narrow for the next chart is raised to its lower neighbour.

Every step keeps footprints disjoint, pixel for pixel: the result is exact, and
deterministic (no dependence on anything but the footprints).
"""

import math

import numpy as np

from .footprint import BIG, entry_blocks


#: profile entries (footprint columns or rows) handled per block by `turn_profiles` and
#: `_gaps`: their index temporaries (a few int64 per entry) stay a few MB whatever the
#: footprints' total size (a 20,000-triangle soup packed: 168 -> 122 MB resident at peak, 50,000: 244 -> 178)
BLOCK = 1 << 16


def turn_profiles(k, dims, CP, RP, ncol, nrow, cols=True):
    """Profiles of every footprint turned by ``k_c`` quarter turns (counter-clockwise), flat.

    Rotation k maps pixel (i, j) of a ``W x H`` footprint to: k=1 ``(H-1-j, i)``,
    k=2 ``(W-1-i, H-1-j)``, k=3 ``(j, W-1-i)`` (`uvtool.atlas.pack.skyline._rotated_profile`).
    Empty rows of the turned footprints (only for charts of several parts) are filled whole,
    a superset of the footprint.

    Parameters
    ----------
    k : (n,) int64
        Turn of each chart, 0..3.
    dims : (n, 2) int64
        ``(W, H)`` of each footprint.
    CP, RP : (sum W, 2), (sum H, 2) int64
        Column and row profiles, chart after chart, at offsets `ncol`, `nrow` (n + 1,).
    cols : bool
        Also the column profiles (False: the row profiles only, ``CPt`` None).

    Returns
    -------
    dims, CPt, RPt, nc, nr
        The same for the turned footprints.
    """
    W, H = dims[:, 0], dims[:, 1]
    odd = (k % 2) == 1
    Wt, Ht = np.where(odd, H, W), np.where(odd, W, H)
    nc = np.r_[0, np.cumsum(Wt)]
    nr = np.r_[0, np.cumsum(Ht)]

    def gather(length, off, fn):
        """Entries of every turned chart, `fn(turn, chart, index, W, H)` for each turn, a block
        of charts at a time."""
        out = np.empty((int(off[-1]), 2), dtype=np.int64)
        for c0, c1 in entry_blocks(length, BLOCK):
            c = np.repeat(np.arange(c0, c1), length[c0:c1])
            i = np.arange(off[c0], off[c1]) - off[c]
            kc, Wc, Hc = k[c], W[c], H[c]
            for turn in range(4):
                m = np.flatnonzero(kc == turn)
                if len(m):
                    out[off[c0] + m] = fn(turn, c[m], i[m], Wc[m], Hc[m])
        return out

    def cols_of(turn, c, i, Wc, Hc):
        if turn == 0:
            return CP[ncol[c] + i]
        if turn == 1:
            return RP[nrow[c] + Hc - 1 - i]
        if turn == 2:
            p = CP[ncol[c] + Wc - 1 - i]
            return np.stack([Hc - 1 - p[:, 1], Hc - 1 - p[:, 0]], 1)
        p = RP[nrow[c] + i]
        return np.stack([Wc - 1 - p[:, 1], Wc - 1 - p[:, 0]], 1)

    def rows_of(turn, c, i, Wc, Hc):
        if turn == 0:
            return RP[nrow[c] + i]
        if turn == 1:
            p = CP[ncol[c] + i]
            return np.stack([Hc - 1 - p[:, 1], Hc - 1 - p[:, 0]], 1)
        if turn == 2:
            p = RP[nrow[c] + Hc - 1 - i]
            return np.stack([Wc - 1 - p[:, 1], Wc - 1 - p[:, 0]], 1)
        return CP[ncol[c] + Wc - 1 - i]

    CPt = gather(Wt, nc, cols_of) if cols else None
    RPt = gather(Ht, nr, rows_of)
    empty = np.flatnonzero(RPt[:, 0] > RPt[:, 1])
    if len(empty):  # (a chart of several parts): the whole row
        c = np.searchsorted(nr, empty, side="right") - 1
        RPt[empty] = np.stack([np.zeros(len(c), np.int64), Wt[c] - 1], 1)
    return np.stack([Wt, Ht], 1), CPt, RPt, nc, nr


def _gaps(a, b, Ht, RPa, RPb, nrow):
    """Least column offsets of footprints `b` after footprints `a`, pairwise: (p,) int64.

    Footprint ``b_i`` (row profiles `RPb`) at offset ``d_i`` from ``a_i`` (row profiles `RPa`),
    both on one base row, meets it in no row: ``d_i = max_j (rgt_a[j] - lft_b[j]) + 1`` over
    the rows ``j < H_b`` (``H_b <= H_a``); a block of pairs at a time.
    """
    h = Ht[b]
    out = np.zeros(len(h), dtype=np.int64)
    for p0, p1 in entry_blocks(h, BLOCK):
        hb = h[p0:p1]
        start = np.cumsum(hb) - hb
        pid = np.repeat(np.arange(p1 - p0), hb)
        j = np.arange(len(pid)) - start[pid]
        g = RPa[nrow[a[p0:p1]][pid] + j, 1] - RPb[nrow[b[p0:p1]][pid] + j, 0] + 1
        out[p0:p1] = np.maximum.reduceat(g, start)
    return out


def _minplus(A, B):
    """Min-plus products of stacks of 2 x 2 matrices, each given as its 4 entries (p,) ``(m00,
    m01, m10, m11)``."""
    a00, a01, a10, a11 = A
    b00, b01, b10, b11 = B
    return (np.minimum(a00 + b00, a01 + b10), np.minimum(a00 + b01, a01 + b11),
            np.minimum(a10 + b00, a11 + b10), np.minimum(a10 + b01, a11 + b11))


def chain_states(M):
    """Two-state choice along a chain minimizing the summed pair costs (Viterbi, as scans).

    Parameters
    ----------
    M : (p, 2, 2) int64
        ``M[i, s, t]``: cost of element i in state s followed by element i + 1 in state t.

    Returns
    -------
    (p + 1,) int64
        A state per element: each one's state on a cheapest chain through it (prefix and
        suffix min-plus products by doubling, O(p log p) without a loop over the chain;
        among ties the lower state).
    """
    if len(M) == 0:
        return np.zeros(1, dtype=np.int64)
    P = [M[:, 0, 0].copy(), M[:, 0, 1].copy(), M[:, 1, 0].copy(), M[:, 1, 1].copy()]  # P[i] = M_0 ... M_i
    S = [x.copy() for x in P]  # S[i] = M_i ... M_{p-1}
    step = 1
    while step < len(M):
        for x, y in zip(P, _minplus([x[:-step] for x in P], [x[step:] for x in P])):
            x[step:] = y
        for x, y in zip(S, _minplus([x[:-step] for x in S], [x[step:] for x in S])):
            x[:-step] = y
        step *= 2
    z = np.zeros(1, dtype=M.dtype)
    # cheapest prefix ending in each state, cheapest suffix starting in each state
    f0, f1 = np.r_[z, np.minimum(P[0], P[2])], np.r_[z, np.minimum(P[1], P[3])]
    g0, g1 = np.r_[np.minimum(S[0], S[1]), z], np.r_[np.minimum(S[2], S[3]), z]
    return (f1 + g1 < f0 + g0).astype(np.int64)


def place(prof, R):
    """Lay footprints in rows onto a skyline of width R (see the module docstring).

    Parameters
    ----------
    prof : (dims, CP, RP, ncol, nrow)
        Footprint profiles of orientation variant 0
        (`uvtool.atlas.pack.footprint.Charts.profile_arrays`).
    R : int

    Returns
    -------
    height : int or inf
        Highest skyline row used (``> R``: the charts do not fit); ``inf`` when a footprint
        fits the square in no orientation.
    place : (n, 4) int64
        Column offset, row offset, turn k (by k * 90 degrees) and variant (0) of each chart.
    """
    dims, CP, RP, ncol, nrow = prof
    n = len(dims)
    place = np.zeros((n, 4), dtype=np.int64)
    W, H = dims[:, 0], dims[:, 1]
    if np.minimum(W, H).max() > R or np.maximum(W, H).max() > R:  # (flat: the longer side across)
        return math.inf, place
    k = np.where(H > W, 1, 0)
    Wt, Ht = np.where(k == 1, H, W), np.where(k == 1, W, H)
    order = np.lexsort((np.arange(n), -Wt, -Ht))
    # upright or upside down (the same box), whichever chain of neighbours is shortest
    # (row profiles only: the gaps need no columns)
    T = [turn_profiles(k + 2 * t, dims, CP, RP, ncol, nrow, cols=False)[2] for t in (0, 1)]
    nr = np.r_[0, np.cumsum(Ht)]
    a, b = order[:-1], order[1:]
    M = np.stack([np.stack([_gaps(a, b, Ht, T[s], T[t], nr) for t in (0, 1)], 1) for s in (0, 1)], 1)
    del T
    up = np.zeros(n, dtype=np.int64)
    up[order] = chain_states(M)
    k += 2 * up
    # each chart's profiles depend on its own turn only: those of the turns chosen
    _, CPt, RPt, nc, nr = turn_profiles(k, dims, CP, RP, ncol, nrow)
    Wo, Ho = Wt[order], Ht[order]
    D = np.r_[0, np.cumsum(_gaps(a, b, Ht, RPt, RPt, nr))]  # column of each footprint in one long row
    E = D + Wo  # and its right end
    sky = np.zeros(R, dtype=np.int64)
    xs = np.zeros(n, dtype=np.int64)
    ys = np.zeros(n, dtype=np.int64)
    p = 0
    while p < n:
        x0 = int(np.argmin(sky))
        low = int(sky[x0])
        high = sky > low + Ho[p]
        # the run of columns around x0 that lie low enough
        left = x0 - int(np.argmax(high[x0::-1])) + 1 if high[:x0].any() else 0
        right = x0 + int(np.argmax(high[x0:])) if high[x0:].any() else R
        width = right - left
        q = min(n, p + width + 1)  # (each footprint adds at least one column to its row)
        lo = np.minimum.accumulate(D[p:q])
        ext = np.maximum.accumulate(E[p:q]) - lo
        cnt = int(np.searchsorted(ext, width, side="right"))
        if cnt == 0:  # too narrow for the next footprint: fill the run up to a neighbour
            nb = min(int(sky[left - 1]) if left > 0 else BIG, int(sky[right]) if right < R else BIG)
            if nb >= BIG:  # (cannot happen: the footprint fits the width)
                return math.inf, place
            sky[left:right] = np.maximum(sky[left:right], nb)
            continue
        rows = order[p:p + cnt]
        x = left + D[p:p + cnt] - lo[cnt - 1]
        # the row's columns: every column profile entry of its footprints
        c = np.repeat(np.arange(cnt), Wo[p:p + cnt])
        i = np.arange(len(c)) - (np.cumsum(Wo[p:p + cnt]) - Wo[p:p + cnt])[c]
        col = x[c] + i
        bot, top = CPt[nc[rows[c]] + i, 0], CPt[nc[rows[c]] + i, 1]
        full = bot < BIG // 2
        y = max(int((sky[col[full]] - bot[full]).max(initial=0)), 0)
        np.maximum.at(sky, col[full], y + top[full] + 1)
        xs[p:p + cnt] = x
        ys[p:p + cnt] = y
        p += cnt
    place[order, 0] = xs
    place[order, 1] = ys
    place[:, 2] = k
    return int(sky.max()), place
