"""The scale search: `pack_charts`, its placement configurations and the polish.

All charts share one uniform scale ``s`` (texels per 3D unit). `pack_charts` (charts as a
list) and `pack_chart_arrays` (charts concatenated, for very many) prepare the charts
(`uvtool.atlas.pack.footprint.Charts`), pick the placement strategy by the chart count
(`GRID_MAX_CHARTS`: `uvtool.atlas.pack.grid` up to it, `uvtool.atlas.pack.rows` from
`ROWS_MIN_CHARTS` on; `uvtool.atlas.pack.skyline` when asked for) and search the scale; the
placements found become one rotation and translation per chart (`_finish`). More charts
than ``(2r + 1)^2``-pixel footprints can hold are refused before any trial (`_too_many`).

Footprints are placed in a square of side ``R + 2 (r - border)`` shifted by
``r - border``: the margin of ``r = ceil(padding / 2)`` around each chart may stick out of
the atlas.

1. The scale is searched (`_search_scale`): start where the charts cover a fixed share of
   the atlas, rescale by the used height (on failure: the height needed, or the footprint
   area fraction placed), then bisect until a fit and a failure are within a tolerance
   (`_SEARCH`, per strategy).
   The row strategy instead predicts the scale from the summed footprint box area and the
   efficiency the last trial measured (`_search_rows`): close in 2 trials, at most 3.
2. Polish (grid, 2 to 60 charts): packing is not monotone in the scale, and another
   order or key often fits where the first one failed. Other placement configurations
   (`CONFIGS`: order by area, bounding box area, half perimeter or longest side,
   `placement_order`; key from centre of mass to top) are tried at `POLISH_STEP` times the
   best scale found, up to ``min(POLISH_MAX, POLISH_WORK // n)`` placements for n charts
   (about the work of one scale trial at 45 charts). A configuration that failed at some
   scale is not tried again at that scale or above (on the shared meshes such a retry never
   fitted), and configurations whose orders coincide at one scale (few charts) are placed
   once (the trial still counts). A fixed `texels_per_unit` tries the configurations in
   turn until one fits. Every placement is deterministic, so is the result.
"""

import math

import numpy as np

from ...errors import InputError, ProcessingError, TexelDensityError
from . import grid, rows, skyline
from .footprint import TURN_AREA, Charts, chart_arrays

#: the grid strategy packs at most this many charts (all below the row strategy's): with its
#: compiled search it is 2-3x faster than the skyline from 400 to 990 charts and fills 5-7% more
#: of the atlas (docs/benchmarks.md, session 15); the skyline stays for `strategy="skyline"`
GRID_MAX_CHARTS = 999
#: from this many charts on, the row strategy (`uvtool.atlas.pack.rows`): vectorized work per
#: scale trial and a model-driven scale search of few trials (`_search_rows`), for soups and
#: meshes of very many parts
ROWS_MIN_CHARTS = 1000
#: per strategy: (atlas share filled at the first scale, trials, stop ratio fail / fit); rows:
#: (box area over used area assumed at the first scale, trials, stop ratio)
_SEARCH = {"grid": (0.70, 8, 1.01), "skyline": (0.8, 12, 1.003), "rows": (1.1, 3, 1.004)}
#: the grid strategy's coarse scale search places on cells of R // COARSE_CELLS pixels, then
#: REFINE_TRIALS scales on the fine cells, up to REFINE_MAX while they cost about
#: REFINE_WORK chart placements (a fine trial: one per chart, and one per REFINE_CELLS cells
#: of footprint rasterized), until a fit and a failure are within REFINE_TOL (a scale 1%
#: short is 2% of utilization). With the compiled grid search a fine trial of a small asset
#: costs a few milliseconds: up to 10 trials to 0.05% (was 6 to 0.2%) raise 9 of the 30 shared
#: assets' utilization and lower none, for 23 ms more packing on average (session 15)
COARSE_CELLS, REFINE_TRIALS, REFINE_MAX, REFINE_WORK, REFINE_TOL = 256, 2, 10, 200, 1.0005
#: (fewer fine trials for large footprints, REFINE_CELLS 25000: 21 of the 30 shared assets at
#: xatlas's utilization or above and 1.69x its whole-process time; 200000: 25 of 30, 1.82x)
REFINE_CELLS = 200000
#: the fine search starts at this share of the scale the coarse result predicts there
FINE_START = 0.99
#: placement configurations tried: (order `placement_order`, key weight `kw` of
#: `uvtool.atlas.pack.grid.place`); the first one in the scale search, the others after it
#: (`_search_scale`) or, at a fixed scale, on failure
CONFIGS = (("area", 1.0), ("bbox", 1.0), ("perimeter", 0.5), ("side", 0.5), ("perimeter", 0.0), ("area", 0.5))
#: extra placements after the scale search, for n charts (grid only):
#: min(POLISH_MAX, POLISH_WORK // n), at POLISH_STEP times the best scale found
POLISH_MAX, POLISH_WORK, POLISH_STEP = 12, 60, 1.005
#: a row packing that fills this share of the height ends the search (a larger scale would
#: gain less than about 1%)
_ROWS_FULL = 0.985
#: exponent of the shrink ``(R / height) ** _SHRINK`` of the scale while nothing fits
_SHRINK = 0.3


def pack_charts(charts, resolution=2048, padding=4, texels_per_unit=None, *, border=0, strategy=None):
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
        pixels (Chebyshev) of a pixel covered by another.
    texels_per_unit : float or None
        Fixed scale (pixels per 3D unit). None: the largest scale found that fits.
    border : int
        Pixels every chart keeps from the atlas border (no covered pixel in the outer
        `border` rows and columns). 0: charts may touch the border (clamp-to-edge sampling,
        see `uvtool.atlas.pack`); ``ceil(padding / 2)`` for textures sampled with wrapping.
    strategy : {"grid", "skyline", "rows"} or None
        Force a placement strategy (tests, benchmarks). None: ``"grid"`` for at
        most `GRID_MAX_CHARTS` charts, ``"rows"`` from `ROWS_MIN_CHARTS` on, else
        ``"skyline"``.

    Returns
    -------
    placed : list of (k_i, 2) float64
        The charts' UVs in ``[0, 1]^2``: ``UV_i @ (s/R * Rot_i).T + t_i`` with ``Rot_i`` a
        rotation (determinant +1) and ``s = texels_per_unit`` common to all charts.
    info : dict
        ``texels_per_unit`` (float); ``utilization`` (float): fraction of the atlas area
        covered by the charts' triangles (pixel-centre utilization:
        `uvtool.raster.coverage.atlas_pixel_report`); ``rotations`` (n,) float64 angle of each
        chart's rotation in radians; ``translations`` (n, 2) float64; ``atlas_height_used``
        (int): footprint rows used (atlas rows, margins may stick out), at most ``R``; ``trials`` (int): scales tried;
        ``strategy`` (str): ``"grid"``, ``"skyline"`` or ``"rows"``, the placement used.

    Raises
    ------
    InputError
        Malformed charts.
    ProcessingError
        With `texels_per_unit`, when the charts do not fit into ``R x R``; without it, when
        no scale fits (more charts than the padded pixels can hold: every chart takes at
        least ``(2 ceil(padding / 2) + 1)^2`` pixels with its margin, which is checked first).

    Examples
    --------
    >>> import numpy as np
    >>> tri = (np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 1.0]]), np.array([[0, 1, 2]]))
    >>> placed, info = pack_charts([tri, tri], resolution=64, padding=2)
    >>> bool(all(((p >= 0) & (p <= 1)).all() for p in placed))
    True
    """
    charts = chart_arrays(charts)
    UV, info = pack_chart_arrays(charts, resolution, padding, texels_per_unit, border=border, strategy=strategy)
    return [UV[charts.voff[c]:charts.voff[c + 1]] for c in range(charts.n)], info


def pack_chart_arrays(charts, resolution=2048, padding=4, texels_per_unit=None, *, border=0, strategy=None,
                      estimate=False):
    """`pack_charts` over concatenated charts: no array per chart in or out (very many charts).

    Parameters
    ----------
    charts : ChartArrays or list of (UV_i, F_i)
        `uvtool.atlas.pack.footprint.ChartArrays`: every chart's vertices and faces,
        concatenated, with offsets.
    resolution, padding, texels_per_unit, border, strategy
        As `pack_charts`.
    estimate : bool
        Only the scale search on coarse cells (grid strategy, at least 1024 pixels, no fixed
        scale): returns ``(None, {"utilization": u})``, u the share a valid packing reaches
        (the fine search reaches at least as much), in a fraction of the time: for comparing
        segmentations. A full packing reports the same as ``info["estimate"]``.

    Returns
    -------
    UV : (N, 2) float64
        The placed vertices, in the order of ``charts.UV`` (chart c: rows
        ``voff[c]:voff[c + 1]``), in ``[0, 1]^2``.
    info : dict
        As `pack_charts`.
    """
    R = int(resolution)
    pad = int(padding)
    if R < 1 or pad < 0:
        raise InputError("pack_charts: resolution must be >= 1 and padding >= 0")
    r = (pad + 1) // 2
    m = int(border)
    if m < 0 or R - 2 * m < 1:
        raise InputError("pack_charts: border must be >= 0 and leave room in the atlas")
    # footprints are placed in a square of side Rp, shifted by -shift: a footprint's margin
    # of r may stick out of the atlas by r - m (its chart's pixels stay m from the border)
    shift = r - m
    Rp = R + 2 * shift
    if strategy is not None and strategy not in _SEARCH:
        raise InputError(f"pack_charts: unknown strategy {strategy!r}")
    charts = chart_arrays(charts)
    n = charts.n
    strategy = strategy or ("grid" if n <= GRID_MAX_CHARTS else "rows" if n >= ROWS_MIN_CHARTS else "skyline")
    ch = Charts(charts, fast_angles=strategy == "rows")
    g = grid.CELL if R >= 1024 else 1
    cell = {"g": g}  # the cell size of the grid placements (a coarse search first: see below)
    R_user, R = R, Rp  # placement in the enlarged square

    orders = {}  # placement orders by name (CONFIGS)
    cache = {}  # footprints of the last scale, shared by the configurations
    memo = {}  # grid placements of the last scale by (order, key weight): configurations whose
    # orders coincide (few charts) place alike, once

    def attempt(s, cfg=0):
        name, kw = CONFIGS[cfg]
        if name not in orders:
            orders[name] = placement_order(ch, name)
        order = orders[name]
        if strategy == "rows":
            prof = ch.profile_arrays(s, r, 0)
            height, place = rows.place(prof, R)
            return height, (s, [prof[0]], place)
        if strategy == "skyline":
            profs = [ch.profiles(s, r, v) for v in range(len(ch.variants))]
            height, place = skyline.place(order, profs, R)
            return height, (s, [p[0] for p in profs], place)
        gc = cell["g"]
        if ch.n == 1:  # (a disk's chart: no footprint, no occupancy tables)
            return _one_chart(ch, s, r, R, gc)
        if cache.get("s") != (s, gc):
            dims0 = ch.dims(s, r, 0, gc)
            big = np.flatnonzero(dims0[:, 0] * dims0[:, 1] > TURN_AREA * R * R)
            cache["s"] = (s, gc)
            cache["fps"] = [ch.footprints(s, r, 0, None, gc)] + [
                ch.footprints(s, r, v, big, gc) for v in range(1, len(ch.variants))]
            cache["turned"] = {}
            memo.clear()
        fps = cache["fps"]
        key = (order.tobytes(), kw)
        if key not in memo:
            memo[key] = grid.place(order, fps, R, gc, kw, cache["turned"], cache.setdefault("grids", {}))
        height, place = memo[key]
        return height, (s, [f[0] for f in fps], place)

    trials, coarse_u = 0, None
    if texels_per_unit is not None:
        s = float(texels_per_unit)
        if not (s > 0 and math.isfinite(s)):
            raise InputError("pack_charts: texels_per_unit must be a positive number")
        span = float(ch.variants[0][2].max()) if ch.n else 0.0
        s_side = max(R - 2 * r - 0.5 - 1e-4, 1) / span if span > 0 else math.inf
        if s > s_side:  # before any footprint: a chart longer than the atlas (no gigabytes)
            _misfit(s, s_side, f"the longest chart would be {span * s:.0f} texels long", R_user, pad)
        height, best = attempt(s)
        trials = 1
        for cfg in range(1, len(CONFIGS) if strategy == "grid" else 1):  # other placements
            if height <= R:
                break
            height, best = attempt(s, cfg)
            trials += 1
        if height > R:
            if height == math.inf:
                _misfit(s, s_side, "a chart is wider than the atlas", R_user, pad)
            # the charts' area grows with the square of the density: about sqrt(R / height) fits
            _misfit(s, min(s_side, s * math.sqrt(R / height)), f"they need {height - 2 * shift:.0f} rows",
                    R_user, pad)
        best_h = height
    elif strategy == "rows":
        best, best_h, trials = _search_rows(attempt, ch, R, r, *_SEARCH[strategy], size=R_user, padding=pad)
    else:
        extra = min(POLISH_MAX, POLISH_WORK // ch.n) if strategy == "grid" and ch.n > 1 else 0
        start, coarse_trials = None, 0
        coarse = max(g, R // COARSE_CELLS)
        if strategy == "grid" and coarse > g and ch.n > 1:
            # the scale searched on cells of `coarse` pixels first (footprints and grid 16 times
            # smaller at 2048): its best placement is valid on the finer cells too (coarse
            # footprints contain the fine ones, coarse offsets are fine ones), so the fine
            # search starts where it fits and only climbs the last percents
            # (the polish over the other configurations too: the fine search keeps the winner's)
            cell["g"] = coarse
            t = _Trials(attempt, R)
            try:
                (start, _, _), _, coarse_trials = _search_scale(attempt, ch, R, r, *_SEARCH[strategy],
                                                                size=R_user, padding=pad, extra=extra, trials=t)
                extra = 0
            except ProcessingError:  # nothing fits on coarse cells: search on the fine ones alone
                start = None
            cell["g"] = g
            if start is not None:
                coarse_u = float(ch.area.sum() * start * start / (R_user * R_user))
                if estimate:
                    return None, {"utilization": coarse_u}
        fill, max_trials, tol = _SEARCH[strategy]
        fine = None
        if start is not None:  # the coarse best stands unless a larger scale fits on fine cells
            fine = _Trials(attempt, R, t.best_cfg)
            fine.best, fine.best_s, fine.best_h = t.best, t.best_s, t.best_h
            # coarse cells round every footprint up to `coarse` pixels a side: on the fine ones
            # the same packing holds about the ratio of the box areas more (a chart of a few
            # cells: 5-15%), less what the coarse search left short of its height
            gain = math.sqrt(_box_area(ch, t.best_s, r, coarse) / _box_area(ch, t.best_s, r, g))
            start = t.best_s * min(1.15, max(1.005, FINE_START * gain * math.sqrt(R / max(t.best_h, 1))))
        refine = REFINE_TRIALS
        if start is not None:  # a fine trial places n charts on footprints rasterized anew
            work = ch.n + _box_area(ch, t.best_s, r, g) / (g * g) / REFINE_CELLS
            refine = max(REFINE_TRIALS, min(REFINE_MAX, int(REFINE_WORK // work)))
        best, best_h, trials = _search_scale(attempt, ch, R, r, fill, max_trials if start is None else refine,
                                              tol if start is None else REFINE_TOL, size=R_user, extra=extra,
                                              padding=pad, start=start, trials=fine)
        trials += coarse_trials
    s, dims, place = best
    UV, info = _finish(ch, s, r, R_user, dims, place, best_h, trials, shift)
    info["strategy"] = strategy
    if coarse_u is not None:
        info["estimate"] = coarse_u  # (what `estimate=True` returns for these charts)
    return UV, info


def _one_chart(ch, s, r, R, g):
    """`attempt` for a single chart: at (0, 0), turned so that its centre of mass is lowest,
    as `uvtool.atlas.pack.grid.place` places the first chart on the empty atlas (the mass
    taken at the mean of the vertices instead of the footprint's cells: no rasterization).

    Returns the height used (``inf`` if no turn fits) and ``(s, dims, place)``."""
    dims = [ch.dims(s, r, v, g) for v in range(len(ch.variants))]
    W, H = (int(x) for x in dims[0][0])
    cx, cy = ch.variants[0][1].mean(axis=0) * s + (r + 0.5) if len(ch.V) else (0.0, 0.0)
    # (row of the centre of mass, height, width) of each quarter turn (`grid.turned_runs`)
    turns = [(cy, H, W), (cx, W, H), (H - cy, H, W), (W - cx, W, H)]
    fit = [k for k, (_, h, w) in enumerate(turns) if h <= R and w <= R]
    place = np.zeros((1, 4), dtype=np.int64)
    if not fit:
        return math.inf, (s, dims, place)
    k = min(fit, key=lambda i: turns[i][0])
    place[0, 2] = k
    return turns[k][1], (s, dims, place)


def _misfit(s, largest, reason, R, pad):
    """Raise `TexelDensityError` for density `s` (the jobs restate it in the file's units)."""
    raise TexelDensityError(
        f"charts do not fit into a {R}x{R} atlas at {s:g} texels per unit (padding {pad}): {reason}; "
        f"at most about {largest:.4g} fit: lower texels_per_unit or raise the resolution", s, largest, reason)


def placement_order(ch, name):
    """Placement order `name` (`CONFIGS`) of the charts: decreasing area, bounding box
    area, half perimeter or longest side of the box (ties: chart index)."""
    ext = ch.variants[0][2]
    key = {"area": ch.area, "bbox": ext.prod(1), "perimeter": ext.sum(1), "side": ext.max(1)}[name]
    return np.argsort(-key, kind="stable")


class _Trials:
    """The placements tried by a scale search: the largest scale that fits, the least that fails."""

    def __init__(self, attempt, R, cfg=0):
        self.attempt, self.R, self.cfg = attempt, R, cfg
        self.best, self.best_s, self.best_h, self.fail_s, self.n = None, 0.0, None, math.inf, 0
        self.best_cfg = cfg

    def run(self, s, cfg=None):
        """Place at scale `s` (and configuration `cfg`, default the search's); returns the height
        used or needed."""
        cfg = self.cfg if cfg is None else cfg
        h, res = self.attempt(s, cfg)
        self.n += 1
        if h <= self.R:
            if s > self.best_s:
                self.best, self.best_s, self.best_h, self.best_cfg = res, s, h, cfg
        else:
            self.fail_s = min(self.fail_s, s)
        return h

    def result(self, ch, size, padding):
        if self.best is None:
            raise ProcessingError(
                f"{ch.n} charts do not fit into a {size}x{size} atlas with padding {padding} at any scale: "
                "raise the resolution or lower the padding"
            )
        return self.best, self.best_h, self.n


def _scale_bound(attempt, ch, R, r, size, padding):
    """The largest scale at which the longest chart side fits the square (a footprint is
    ``floor(span * s + r + 0.5 + eps) + r + 1`` pixels wide, `Charts.dims`), after the checks
    every search starts with; or, for charts that are only points (the scale does not
    matter), their one placement ``(best, height, 1)``."""
    span = ch.variants[0][2].max() if ch.n else 0.0
    if span <= 0:
        h, best = attempt(1.0)
        if h > R:
            raise ProcessingError(f"{ch.n} charts do not fit into a {size}x{size} atlas with padding {padding}")
        return None, (best, h, 1)
    _too_many(ch, R, r, size, padding)
    return max(R - 2 * r - 0.5 - 1e-4, 1) / span, None


def _search_scale(attempt, ch, R, r, fill, max_trials, tol, size=None, extra=0, padding=None, start=None,
                  trials=None):
    """Largest scale found whose packing fits: rescale by the height model, then bisect.

    The first scale fills the share `fill` of the atlas with chart area; a fit grows the
    scale by ``sqrt(R / height)`` (1% to 10%), a failure shrinks it by ``sqrt(R / height)``
    (1% to 20%; `attempt` reports the height needed, or ``R`` over the footprint area
    fraction placed); once a fit and a failure bracket it, geometric bisection until they
    are within `tol`. At most `max_trials` scales once one fits. `size` and `padding` are
    the atlas side and the padding asked for, as the error messages report them (``2 r``
    is the padding rounded up to even). `start`: the first scale instead (a coarse
    search's); `trials`: a `_Trials` to fill, with its configuration and any best fit so far
    (the caller then knows the winning configuration).
    """
    s_max, only_points = _scale_bound(attempt, ch, R, r, size, padding)
    if only_points:
        return only_points
    total = ch.area.sum()
    s = min(s_max, math.sqrt(fill * R * R / total)) if total > 0 else s_max
    if ch.n == 1:
        s = s_max  # one chart fits at the largest scale its longest side allows: one trial
    elif start is not None:
        s = min(s_max, start)
    t = _Trials(attempt, R) if trials is None else trials
    while t.n < max_trials or (t.best is None and t.n < 60):
        h = t.run(s)
        if t.best is not None and t.fail_s / t.best_s < tol:
            break
        if t.best is None:  # shrink
            s *= 0.7 if h == math.inf else min(0.99, max(0.8, 0.995 * (R / h) ** _SHRINK))
            if s < 1e-9 * s_max:
                break
        elif t.fail_s == math.inf:  # grow up to the bound
            if t.best_s >= s_max:
                break
            s = min(s_max, t.best_s * min(1.1, max(1.01, math.sqrt(R / max(t.best_h, 1)))))
        else:
            s = math.sqrt(t.best_s * t.fail_s)
    t.result(ch, size, padding)  # (raises when nothing fits)
    # polish: the other placement configurations, each at a scale POLISH_STEP above the
    # best fit (packing is not monotone in the scale: a slightly larger one may fit); a
    # configuration is not tried again at or above a scale where it failed
    failed = {t.cfg: t.fail_s}  # least failing scale of each configuration
    for i in range(extra):
        if t.best_s >= s_max:
            break
        s, cfg = min(s_max, t.best_s * POLISH_STEP), (1 + i) % len(CONFIGS)
        if failed.get(cfg, math.inf) <= s:
            continue
        if t.run(s, cfg) > R:
            failed[cfg] = min(failed.get(cfg, math.inf), s)
    return t.result(ch, size, padding)


def _too_many(ch, R, r, size, padding):
    """Raise when no scale can fit: every footprint holds at least ``(2r + 1)^2`` pixels of the
    ``R x R`` placement square (a chart's pixel grown by its margin), footprints are disjoint.

    An InputError (exit 2): no packer can do it, the mesh needs other options (xatlas grows
    its atlas past the resolution asked for instead)."""
    if ch.n * (2 * r + 1) ** 2 > R * R:
        side = math.ceil(math.sqrt(ch.n) * (2 * r + 1)) - (R - size)
        raise InputError(
            f"{ch.n} charts do not fit into a {size}x{size} atlas with padding {padding} at any scale: "
            f"each needs at least {2 * r + 1}x{2 * r + 1} pixels with its margin; raise the resolution "
            f"(to at least {side}) or lower the padding"
        )


def _box_area(ch, s, r, g=1):
    """Summed footprint box area (pixels) of all charts at scale `s`, on cells of `g` pixels."""
    d = ch.dims(s, r, 0, g)
    return float((d[:, 0] * d[:, 1]).sum())


def _scale_for_area(ch, r, target, s_max):
    """Largest scale up to `s_max` (to 1e-4) whose footprint boxes sum to at most `target` pixels."""
    if _box_area(ch, s_max, r) <= target:
        return s_max
    lo, hi = 0.0, s_max  # the box area grows with the scale
    while hi - lo > 1e-4 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _box_area(ch, mid, r) <= target else (lo, mid)
    return max(lo, 1e-9 * s_max)


def _search_rows(attempt, ch, R, r, eff, max_trials, tol, size=None, padding=None):
    """Largest scale found whose row packing fits, from a model of the height: few trials.

    The height a row packing needs is about the summed footprint box area over ``R e``, with an
    efficiency ``e`` that depends on the shapes (footprints interlock: ``e > 1`` for
    triangles) far more than on the scale. The first scale is the one whose box area is
    ``eff R^2``; every trial measures ``e`` and the next scale is the one whose box area is
    ``(1 - 0.3%) e R^2``, kept strictly between the best fit and the least failure (else their
    geometric mean), until they are within `tol`, a fit fills `_ROWS_FULL` of the height, or
    after `max_trials` trials (more, up to 30, while nothing fits).
    """
    s_max, only_points = _scale_bound(attempt, ch, R, r, size, padding)
    if only_points:
        return only_points
    s = _scale_for_area(ch, r, eff * R * R, s_max)
    t = _Trials(attempt, R)
    while t.n < max_trials or (t.best is None and t.n < 30):
        h = t.run(s)
        if t.best is not None and (t.fail_s / t.best_s < tol or t.best_s >= s_max or t.best_h >= _ROWS_FULL * R):
            break
        if h == math.inf:
            nxt = 0.7 * s
        else:
            eff = _box_area(ch, s, r) / (R * max(h, 1))
            nxt = _scale_for_area(ch, r, 0.997 * eff * R * R, s_max)
        if t.best is not None and t.fail_s < math.inf and not t.best_s < nxt < t.fail_s:
            nxt = math.sqrt(t.best_s * t.fail_s)
        elif t.best is not None and nxt <= t.best_s:
            nxt = min(s_max, t.best_s * 1.003)
        elif t.best is None and nxt >= t.fail_s:
            nxt = 0.99 * t.fail_s
        s = nxt
    return t.result(ch, size, padding)


def _finish(ch, s, r, R, dims, place, height, trials, shift=0):
    """Apply the placements: rotation k * 90 degrees of the footprint, integer offsets, then
    the shift by ``-shift`` pixels of the placement square into the atlas."""
    n = ch.n
    vc = ch.vchart
    x, y, k, v = place[vc, 0], place[vc, 1], place[vc, 2], place[vc, 3]

    Q = np.choose(v[:, None], [var[1] for var in ch.variants])
    q = Q * s + (r + 0.5)
    dims = np.stack(dims)  # (variants, n, 2)
    W, H = dims[place[vc, 3], vc, 0], dims[place[vc, 3], vc, 1]
    qx, qy = q[:, 0], q[:, 1]
    # counter-clockwise turns of the footprint (see `uvtool.atlas.pack.grid.turned_runs`), then the offset
    px = np.select([k == 0, k == 1, k == 2], [qx, H - qy, W - qx], qy) + (x - shift)
    py = np.select([k == 0, k == 1, k == 2], [qy, qx, H - qy], W - qx) + (y - shift)
    UV = np.stack([px, py], axis=1) / R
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
        "atlas_height_used": int(min(R, max(height - shift, 0))),
        "trials": int(trials),
    }
    return UV, info
