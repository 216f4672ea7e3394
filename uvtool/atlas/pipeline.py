"""The atlas pipeline over arrays: pieces -> charts -> checked flattenings -> packing.

Segmentation is top-down: every manifold piece starts as one chart; a chart
that is not a disk, whose flattening fails a guarantee (a flipped triangle, a
self-overlapping boundary, a solver failure) or whose L2 stretch exceeds the
bound is bisected along a seam-aware dual-graph bisector, and its halves are
tried again. Single triangles always pass, so this terminates; only the charts
that need it are split, which keeps chart counts low.

Large pieces are segmented on a simplified copy first (`uvtool.atlas.coarse`):
its charts, carried to the full mesh, are the first charts tried, each
flattening started from its coarse chart's map (skipping the LSCM start); one
whose start cannot be repaired is flattened afresh before it is split.
"""

import os
from dataclasses import dataclass, field

import numpy as np

from ..geometry.measures import signed_doublearea_2d
from ..param import get_method
from .charts import disk_faces, flatten_chart, local_mesh
from . import coarse as _coarse
from .coarse import COARSE_ABOVE, coarse_parts, interpolate_map, simplify
from .preprocess import manifold_pieces, weld_coincident
from .segment import dual_graph, bisect

#: Default bound on each chart's Sander L2 stretch.
MAX_STRETCH = 1.05
#: Default per-chart flattener, and the options each flattener gets per chart (short
#: iterations: a chart that is not good enough is split, not iterated longer).
CHART_METHOD = "arap"
CHART_OPTIONS = {"arap": {"iterations": 10, "tol": 1e-3}}
#: Charts with fewer faces are not split for stretch (only where a guarantee fails):
#: on rough or noisy surfaces the stretch is in every small patch, and more charts
#: would not lower it.
MIN_STRETCH_SPLIT = 16


@dataclass
class Chart:
    """One accepted chart.

    Attributes
    ----------
    faces : (m,) int64
        Face ids (into the pre-processed mesh).
    verts : (k,) int64
        Split-vertex ids of the chart's local vertices.
    F : (m, 3) int64
        Local faces, counter-clockwise in `UV`.
    UV : (k, 2) float64
        Flattening with UV area equal to 3D area.
    stretch : float
    """

    faces: np.ndarray
    verts: np.ndarray
    F: np.ndarray
    UV: np.ndarray
    stretch: float


@dataclass
class Segmentation:
    charts: list
    pieces: object
    stats: dict = field(default_factory=dict)


def segment(V, F, method="arap", max_stretch=MAX_STRETCH, max_charts=None, flatten_options=None,
            progress=None, coarse=True, workers=None, _pool=None):
    """Cut a triangle mesh into checked, flattened disk charts.

    Parameters
    ----------
    V : (n, 3) float64
        Positions (unit-size copy recommended).
    F : (m, 3) int64
        Faces with positive area and distinct vertices (any topology,
        orientation, number of components).
    method : str
        Per-chart flattener from `uvtool.param.METHODS`.
    max_stretch : float
        Charts split until their L2 stretch is at most this.
    max_charts : int, optional
        Stop splitting for stretch once this many charts exist (charts are
        still split where a guarantee fails).
    flatten_options : dict, optional
        Passed to the method.
    progress : callable, optional
        Called with the number of faces accepted so far.
    workers : int, optional
        Processes flattening the charts of one level side by side (default:
        `default_workers`). Results do not depend on it.
    coarse : bool
        Segment pieces of more than `COARSE_ABOVE` faces on a simplified copy
        first (`uvtool.atlas.coarse`); the result is checked at full resolution
        all the same.
    _pool : _Pool, optional
        Worker processes to share (the coarse pass of a large piece runs in
        those of its fine pass, even on small levels); the caller closes it.

    Returns
    -------
    Segmentation
        ``charts`` ordered by their first face; ``pieces`` from
        `manifold_pieces`; ``stats`` counts of splits by reason.
    """
    takes_init = "init" in get_method(method).options  # (an unknown name fails here, before any work)
    opts = dict(flatten_options or {})
    if len(F) == 0:
        return Segmentation(charts=[], pieces=manifold_pieces(V, np.zeros((0, 3), dtype=np.int64)),
                            stats={"splits": {}})

    weld = weld_coincident(V)
    pieces = manifold_pieces(V, weld[F])
    Fp = pieces.F
    Vp = V[pieces.vertex]
    order = np.argsort(pieces.labels, kind="stable")
    bounds = np.flatnonzero(np.r_[True, np.diff(pieces.labels[order]) != 0, True])
    piece_faces = [np.sort(order[bounds[i]:bounds[i + 1]]) for i in range(len(bounds) - 1)]
    pool = _Pool(workers) if _pool is None else _pool
    own_pool = _pool is None
    try:
        # simplified copies of the large pieces: made in a worker (when there are workers) while the
        # dual graph is built here
        simplified = {}
        for i, faces in enumerate(piece_faces):
            if coarse and len(faces) > COARSE_ABOVE:
                verts, Fl = local_mesh(Fp[faces], len(Vp))
                ex = pool.executor(len(faces), shared=not own_pool)
                args = (Vp[verts], Fl, _coarse.COARSE_FACES)
                simplified[i] = (verts, Fl, simplify(*args) if ex is None else ex.submit(simplify, *args))
        W = dual_graph(Vp, Fp, pieces.glued)
        # work items: (faces, None or a map that can start the flattening: the (vertices, map) of a
        # parent, or a coarse chart (positions, faces, map))
        todo = []
        for i, faces in enumerate(piece_faces):
            parts = None
            if i in simplified:
                Wp = W if len(faces) == len(Fp) else W[faces][:, faces].tocsr()  # (faces are sorted)
                parts = coarse_parts(Vp, Fp[faces], Wp,
                                     lambda Vc, Fc: _coarse_charts(Vc, Fc, method, max_stretch, flatten_options,
                                                                   pool, takes_init), simplified.pop(i))
            if parts is None:
                todo.append((faces, None))
            else:
                todo.extend((faces[p], None if chart is None else ("coarse",) + chart) for p, chart in parts)
        charts = []
        reasons = {"not_disk": 0, "solver": 0, "flipped": 0, "overlap": 0, "stretch": 0, "stretch_kept": 0}
        done_faces = 0

        def prepare(faces, init, bound):
            """A work item as ((faces, verts), arguments of `_flatten_task`)."""
            verts, Fl = local_mesh(Fp[faces], len(Vp))
            start = None
            if init is not None and takes_init:
                if len(init) == 4:  # a coarse chart: interpolated in the worker
                    start = init
                else:
                    pv, puv = init  # the parent's vertices (sorted) contain this chart's
                    start = puv[np.searchsorted(pv, verts)]
            return (faces, verts), (method, opts, Vp[verts], Fl, bound, start)

        def settle(faces, verts, result):
            """Keep a chart or split it: the work items of its halves."""
            nonlocal done_faces
            UV, status, stretch, Fd = result
            if status == "stretch" and len(faces) < MIN_STRETCH_SPLIT:
                status = "ok"
                reasons["stretch_kept"] += 1
            if status == "ok":
                charts.append(Chart(faces, verts, Fd, UV, stretch))
                done_faces += len(faces)
                if progress is not None:
                    progress(done_faces)
                return []
            reasons[status] += 1
            # a locally injective map of the whole is a good start for its halves
            child = None if UV is None else (verts, UV)
            return [(half, child) for half in bisect(W, faces)]

        while todo:
            bound = max_stretch
            # (the disk test runs with the flattening, so a chart that is not a disk counts once here)
            if max_charts is not None and len(charts) + len(todo) >= max_charts:
                bound = np.inf
            items = [prepare(faces, init, bound) for faces, init in todo]
            # charts of one level are independent: tested and flattened side by side
            results = pool.map(_flatten_task, [args for _, args in items], sizes=[len(k[0]) for k, _ in items],
                               shared=not own_pool)
            todo = [half for ((faces, verts), _), res in zip(items, results) for half in settle(faces, verts, res)]
    finally:
        if own_pool:
            pool.close()
    charts.sort(key=lambda c: int(c.faces[0]))
    return Segmentation(charts=charts, pieces=pieces, stats={"splits": reasons})


def _coarse_charts(Vc, Fc, method, max_stretch, flatten_options, pool, with_maps):
    """Charts of a simplified copy for `coarse_parts`: (faces, None or (positions, faces, map)) each."""
    seg = segment(Vc, Fc, method, max_stretch, None, flatten_options, coarse=False, _pool=pool)
    if not with_maps:
        return [(c.faces, None) for c in seg.charts]
    Vs = Vc[seg.pieces.vertex]
    return [(c.faces, (Vs[c.verts], c.F, c.UV)) for c in seg.charts]


def default_workers():
    """``$UVTOOL_WORKERS`` if set, else the number of CPUs (at most 4)."""
    env = os.environ.get("UVTOOL_WORKERS")
    if env and env.isdigit() and int(env) > 0:
        return int(env)
    return max(1, min(4, os.cpu_count() or 1))


def _flatten_task(args):
    """Test one chart for being a disk and flatten it (module level, so that worker processes can run it).

    Returns ``(UV, status, stretch, Fd)`` as `flatten_chart`, with the disk's
    oriented faces `Fd` (`disk_faces`); status "not_disk" (and Fd None) when
    it is not one.
    """
    method, opts, V, Fl, bound, init = args
    Fd = disk_faces(Fl, V)
    if Fd is None:
        return None, "not_disk", np.inf, None
    func = get_method(method).load()

    def flatten(Vc, Fc, init=None):
        return func(Vc, Fc, **opts) if init is None else func(Vc, Fc, init=init, **opts)

    if isinstance(init, tuple):  # a coarse chart's map, carried to this chart's vertices
        start = interpolate_map(*init[1:], V)
        if signed_doublearea_2d(start, Fd).sum() < 0:  # wound the other way than the coarse chart
            start[:, 0] = -start[:, 0]
        res = flatten_chart(V, Fd, flatten, bound, init=start)
        if res[1] not in ("flipped", "solver"):
            return res + (Fd,)
        init = None  # the carried map could not be repaired: start afresh
    return flatten_chart(V, Fd, flatten, bound, init=init) + (Fd,)


class _Pool:
    """Runs `_flatten_task` over a level's charts, in worker processes when that pays.

    Small levels run in this process (forking costs more than they take); the
    pool starts on first use and uses fork, so workers share the parent's
    imports. Output order is input order, so results never depend on workers.
    """

    #: Faces in a level below which it runs in this process.
    MIN_FACES = 40_000
    #: The same for the levels of a coarse pass (`shared`), whose pool the fine pass needs anyway.
    MIN_FACES_SHARED = 4_000

    def __init__(self, workers):
        self.workers = default_workers() if workers is None else int(workers)
        self.ex = None

    def executor(self, faces, shared=False):
        """The worker pool (started on first use) if `faces` faces are worth it, else None.

        Once started, the pool costs nothing more to use: levels from `MIN_FACES_SHARED` faces go to it.
        """
        if self.workers < 2 or faces < (self.MIN_FACES_SHARED if shared or self.ex is not None else self.MIN_FACES):
            return None
        if self.ex is None:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            try:
                ctx = mp.get_context("fork")
            except ValueError:  # no fork on this platform: stay serial
                self.workers = 1
                return None
            self.ex = ProcessPoolExecutor(self.workers, mp_context=ctx)
        return self.ex

    def map(self, fn, items, sizes, shared=False):
        ex = self.executor(sum(sizes), shared) if len(items) >= 2 else None
        if ex is None:
            return [fn(a) for a in items]
        # biggest first, so the last task to finish is a small one
        order = np.argsort(-np.asarray(sizes), kind="stable")
        futures = {int(i): ex.submit(fn, items[i]) for i in order}
        return [futures[i].result() for i in range(len(items))]

    def close(self):
        if self.ex is not None:
            self.ex.shutdown()


@dataclass
class Atlas:
    """A packed atlas over a mesh's faces.

    Attributes
    ----------
    UV : (k, 2) float64
        In [0, 1]^2.
    FUV : (m, 3) int64
        UV index of each corner of `F`.
    F : (m, 3) int64
        The input faces, with the corner order of the charts' winding (a face
        is listed with two corners swapped where its winding disagreed with its
        neighbours').
    chart : (m,) int64
        Chart id of each face, numbered by first face.
    reoriented : (m,) bool
    segmentation : Segmentation
    pack_info : dict
    """

    UV: np.ndarray
    FUV: np.ndarray
    F: np.ndarray
    chart: np.ndarray
    reoriented: np.ndarray
    segmentation: object
    pack_info: dict


def build_atlas(V, F, method="arap", max_stretch=MAX_STRETCH, max_charts=None, resolution=2048, padding=4,
                texels_per_unit=None, flatten_options=None, clock=None, progress=None):
    """Segment, flatten and pack a mesh into one atlas.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        Faces with positive area and distinct vertices.
    method, max_stretch, max_charts, flatten_options
        See `segment`.
    resolution, padding, texels_per_unit
        See `uvtool.atlas.pack.pack_charts` (texels per unit of V's length).
    clock : object with ``lap(name)``, optional
        Timed after each stage.

    Returns
    -------
    Atlas
    """
    from .pack import pack_charts

    seg = segment(V, F, method, max_stretch, max_charts, flatten_options, progress)
    if clock is not None:
        clock.lap("segment")
    placed, info = pack_charts([(c.UV, c.F) for c in seg.charts], resolution=resolution, padding=padding,
                               texels_per_unit=texels_per_unit)
    if clock is not None:
        clock.lap("pack")
    m = len(F)
    FUV = np.zeros((m, 3), dtype=np.int64)
    Fout = np.asarray(F, dtype=np.int64).copy()
    chart = np.zeros(m, dtype=np.int64)
    pieces = seg.pieces
    offset = 0
    for cid, (c, P) in enumerate(zip(seg.charts, placed)):
        Fp = pieces.F[c.faces]  # split ids, piece winding
        Lp = np.searchsorted(c.verts, Fp)
        # the file corner under each piece corner (the piece swapped corners 1, 2 of reoriented faces)
        Fc = np.asarray(F, dtype=np.int64)[c.faces]
        r = pieces.reoriented[c.faces]
        Fc[r] = Fc[r][:, [0, 2, 1]]
        # corner j of the chart face is corner k of the piece face
        k = np.argmax(Lp[:, :, None] == c.F[:, None, :], axis=1)
        Fout[c.faces] = np.take_along_axis(Fc, k, axis=1)
        FUV[c.faces] = c.F + offset
        chart[c.faces] = cid
        offset += len(P)
    UV = np.concatenate(placed, axis=0) if placed else np.zeros((0, 2))
    # a face is reoriented when its output winding differs from the input's (cyclic order)
    same = np.zeros(m, dtype=bool)
    Fin = np.asarray(F, dtype=np.int64)
    for s in range(3):
        same |= np.all(np.roll(Fin, s, axis=1) == Fout, axis=1)
    reoriented = ~same
    return Atlas(UV=UV, FUV=FUV, F=Fout, chart=chart, reoriented=reoriented, segmentation=seg, pack_info=info)


def single_chart_problem(UV, F):
    """Why a one-chart flattening of a disk fails the atlas guarantees (a str), or None.

    Parameters
    ----------
    UV : (n, 2) float64
    F : (m, 3) int64
        Counter-clockwise where not flipped.
    """
    from ..metrics.distortion import boundary_self_intersections
    from .charts import bad_faces

    bad = int(bad_faces(UV, F).sum())
    if bad:
        return f"{bad} flipped or degenerate triangles"
    crossings = boundary_self_intersections(UV, F)
    if crossings:
        return f"the boundary crosses itself {crossings} times"
    return None


def pack_single_chart(V, F, UV, resolution=2048, padding=4, texels_per_unit=None):
    """Place one chart in the atlas square as `build_atlas` places many: at one texel density,
    turned to fill the square, with the padding.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        Counter-clockwise in `UV`.
    UV : (n, 2) float64
        The chart's flattening, at any scale.
    resolution, padding, texels_per_unit
        See `uvtool.atlas.pack.pack_charts`.

    Returns
    -------
    UV : (n, 2) float64
        In [0, 1]^2.
    info : dict
        The packer's report (``texels_per_unit``, utilization, ...).
    """
    from ..geometry.measures import doublearea
    from .pack import pack_charts

    # at UV area equal to 3D area, so that texels per unit are per unit of V's length
    UVs = UV * np.sqrt(doublearea(V, F).sum() / signed_doublearea_2d(UV, F).sum())
    placed, info = pack_charts([(UVs, F)], resolution=resolution, padding=padding, texels_per_unit=texels_per_unit)
    return placed[0], info
