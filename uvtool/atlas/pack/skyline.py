"""The skyline ("tetris") placement strategy.

Used for more than `uvtool.atlas.pack.search.GRID_MAX_CHARTS` charts: the cost grows
about linearly with the chart count (thousands of charts). Each chart comes as its dilated
footprint profile (`uvtool.atlas.pack.footprint.Charts.profiles`): per column the lowest
and highest footprint row, ``(W, 2)`` int64, and per row the leftmost and rightmost
column, ``(H, 2)`` int64 (``+-BIG`` where empty), dilated by ``r = ceil(padding / 2)``.

Charts, in the order given (largest first), are dropped onto a skyline (the first free
row of every atlas column, ``(R,)`` int64) over the orientations (4 turns by 90 degrees,
`_rotated_profile`; 8 for charts above `TURN_AREA` of the atlas, also turned by 45
degrees) and column offsets (a coarse stride of ``w // _STRIDE``, then refined): the
lowest ``y`` with ``y + bottom[c] >= skyline[x + c]``; the lowest resulting top plus mean
empty height under the chart wins, and the skyline is raised to the chart's top profile.
"""

import math

import numpy as np

from .footprint import BIG, TURN_AREA

#: column offsets are first scanned with a stride of w // _STRIDE, then refined around the best
_STRIDE = 8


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


def _drop(sky, bot, top, xs):
    """Score dropping footprints (all orientations of one chart) at column offsets `xs`.

    Parameters
    ----------
    sky : (R + w,) int64
        First free row of every atlas column, then ``BIG`` beyond the atlas.
    bot, top : (K, w) int64
        Lowest and highest footprint row per column of each orientation, padded with
        ``+-BIG`` (empty columns).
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
    valid = bot < BIG // 2
    nv = valid.sum(axis=1)
    under = (win[None] * valid[:, None, :]).sum(axis=2)  # skyline under the columns
    waste = nv[:, None] * y + np.where(valid, bot, 0).sum(axis=1)[:, None] - under
    score = y + top.max(axis=1)[:, None] + 1 + waste // np.maximum(nv, 1)[:, None]
    return score, y


def place(order, profs, R):
    """Drop footprints onto a skyline of width R, in `order`, each at its best orientation.

    Parameters
    ----------
    order : (n,) int64
        Charts in placement order.
    profs : list of (dims, cols, rows)
        Footprint profiles (`uvtool.atlas.pack.footprint.Charts.profiles`) of every orientation variant.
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
    sky[R:] = BIG  # beyond the atlas: never free
    place = np.zeros((len(order), 4), dtype=np.int64)
    for c in order:
        W0, H0 = profs[0][0][c]
        nvar = len(profs) if W0 * H0 > TURN_AREA * R * R else 1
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
        bot = np.full((len(opts), w), BIG)
        top = np.full((len(opts), w), -BIG)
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
        k, v, _, t = opts[i]
        sky[x:x + len(t)] = np.maximum(sky[x:x + len(t)], yy + t + 1)
        place[c] = (x, yy, k, v)
    return int(sky[:R].max()), place
