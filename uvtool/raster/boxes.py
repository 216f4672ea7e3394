"""Enumeration of the integer pixels of many small boxes, vectorized: the core of the rasterizers.

Used by the UV-space coverage of atlases (`uvtool.raster.coverage`) and by the screen-space
z-buffer of the renderer (`uvtool.raster.zbuffer`).
"""

import numpy as np

#: candidate pixels tested at once (memory stays at a few hundred MB)
CHUNK = 1 << 21


def _bucket(n):
    """Candidate-grid size for a box side of `n` pixels: exact up to 8, else the next power of 2."""
    return np.where(n <= 8, n, 1 << np.ceil(np.log2(np.maximum(n, 1))).astype(np.int64))


def grouped_boxes(i0, i1, j0, j1, flag=None, chunk=CHUNK):
    """Enumerate the pixels of many integer boxes as broadcast grids, one group per box size.

    Boxes are grouped by their (bucketed) size so that each group is one dense
    ``(n, bh, bw)`` grid of candidates: no per-candidate gathers, a loop over a few sizes.

    Parameters
    ----------
    i0, i1, j0, j1 : (m,) int64
        Inclusive column and row ranges of each box (empty when ``i1 < i0`` or ``j1 < j0``).
    flag : (m,) bool or None
        A per-box flag; groups are also split by it.

    Yields
    ------
    t : (n,) int64
        Box ids of the group.
    ci : (n, 1, bw) int64 and cj : (n, bh, 1) int64
        Candidate columns and rows.
    valid : (n, bh, bw) bool or None
        Which candidates lie in their box (None: all of them).
    flag : bool
        The group's flag.
    """
    w = i1 - i0 + 1
    h = j1 - j0 + 1
    keep = np.flatnonzero((w > 0) & (h > 0))
    if not len(keep):
        return
    bw = _bucket(w[keep])
    bh = _bucket(h[keep])
    fl = np.zeros(len(keep), dtype=np.int64) if flag is None else flag[keep].astype(np.int64)
    key = (bw * (1 << 30) + bh) * 2 + fl
    order = np.argsort(key, kind="stable")
    key = key[order]
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    for g0, g1 in zip(starts, np.r_[starts[1:], len(key)]):
        gw = int(bw[order[g0]])
        gh = int(bh[order[g0]])
        step = max(1, chunk // (gw * gh))
        for c0 in range(g0, g1, step):
            t = keep[order[c0:min(c0 + step, g1)]]
            ci = (i0[t, None] + np.arange(gw))[:, None, :]
            cj = (j0[t, None] + np.arange(gh))[:, :, None]
            valid = None
            if gw > 8 or gh > 8:
                valid = (ci <= i1[t, None, None]) & (cj <= j1[t, None, None])
            yield t, ci, cj, valid, bool(fl[order[g0]])


def emit(t, ci, cj, ok):
    """The (box id, column, row) of the true entries of a ``(n, bh, bw)`` test grid."""
    a, y, x = np.nonzero(ok)
    return t[a], ci[a, 0, x], cj[a, y, 0]
