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

from dataclasses import dataclass, field

import numpy as np

from ..geometry.measures import doublearea, signed_doublearea_2d
from ..param import get_method
from ..param.projection import nearly_planar
from ..processes import cpu_share, forked_executor, kill_executor, release_memory
from . import coarse as _coarse
from .charts import chart_stretch, disk_faces, flatten_chart, local_mesh, triangle_charts
from .coarse import COARSE_ABOVE, coarse_parts, interpolate_map, simplify
from .preprocess import manifold_pieces, weld_coincident
from .segment import (HARD_ANGLE, bisect, dual_graph, feature_regions, hard_pairs, noise_creases, pair_cosines,
                      quad_partners)

#: Default bound on each chart's Sander L2 stretch.
MAX_STRETCH = 1.05
#: Default per-chart flattener, and the options each flattener gets per chart (short
#: iterations: a chart that is not good enough is split, not iterated longer).
CHART_METHOD = "arap"
CHART_OPTIONS = {"arap": {"iterations": 10, "tol": 1e-3}}
#: Charts whose faces are all within this angle (radians) of their mean normal are flattened
#: by projection (L2 stretch within 1e-8 of 1)
PLANAR_TILT = 1e-4
#: Charts of small pieces (cut at hard edges) whose area is below this share of their convex
#: hull's are split like stretched ones (bent strips, crescents, stars: the space around them
#: is lost to packing), from `MIN_SHAPE_SPLIT` faces on (0.5 -> 0.65: on the shared assets
#: 63% -> 73% of them at least xatlas's utilization, benchmarks/assets.py)
MIN_COMPACTNESS = 0.65
#: pieces of more faces than this are dense (scans, terrains): there the angle's hard edges count
#: only where they are a real share of the edge length (`uvtool.atlas.segment.noise_creases`;
#: a rough 50k-face terrain's scattered steep edges cut it into 31 charts, against 1 and 17 for
#: xatlas). A 20k-face mechanical part (rocker-arm) keeps its few hard edges on seams below it.
DENSE_PIECE = 25_000
MIN_SHAPE_SPLIT = 4
#: ... and only charts of more than this share of the mesh's area: the space around small ones
#: is small, and thin curved parts (chair legs, cables) would be cut into hundreds of pieces
#: (971 charts on the shared chair without it, 841 of them shape splits)
MIN_SHAPE_SHARE = 0.02
#: Charts of more than this share of the mesh's area whose area is less than `MIN_BOX_FILL` of
#: their least bounding rectangle's are cut in two (`box_candidates`, `cut_chart`) where the
#: atlas then holds more (`build_atlas`): the few large charts of a low-poly model (a cloud's two
#: sides, a block's faces unrolled together, a star) leave the space around them empty, since
#: nothing large enough is left to fill it
BOX_SHARE = 0.08
MIN_BOX_FILL = 0.8
#: ... tried when the packer's utilization is below `BOX_UTIL`, kept when it grows by `BOX_MIN_GAIN`
#: (relative)
BOX_UTIL = 0.72
BOX_MIN_GAIN = 0.01
#: ... when the candidates' empty rectangle area is more than this share of the chart area
BOX_WASTE = 0.1
BOX_TRIES = 2
#: Charts of large pieces (segmented coarse-to-fine) with fewer faces are not split for
#: stretch (only where a guarantee fails): on rough or noisy scans the stretch is in every
#: small patch, and more charts would not lower it. The report counts them (``stretch_kept``).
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


class ChartList:
    """Accepted charts stored as concatenated arrays; a sequence of `Chart` views.

    Charts are ordered by their first (lowest) face. Chart ``c`` owns ``faces`` and ``F``
    rows ``foff[c]:foff[c + 1]``, ``verts`` and ``UV`` rows ``voff[c]:voff[c + 1]``; ``F``
    indexes the chart's own vertices (0-based per chart). Very many charts (soups) never
    become one object each unless asked for one.

    Attributes
    ----------
    faces : (M,) int64
    verts : (K,) int64
    F : (M, 3) int64
    UV : (K, 2) float64
    stretch : (n,) float64
    foff, voff : (n + 1,) int64
    """

    def __init__(self, faces, verts, F, UV, stretch, foff, voff):
        self.faces, self.verts, self.F, self.UV = faces, verts, F, UV
        self.stretch, self.foff, self.voff = stretch, foff, voff

    @classmethod
    def concatenate(cls, parts):
        """One list from several (their charts need not be in order), ordered by first face."""
        parts = [p for p in parts if len(p)]
        if not parts:
            z = np.zeros(0, dtype=np.int64)
            return cls(z, z, np.zeros((0, 3), np.int64), np.zeros((0, 2)), np.zeros(0), np.zeros(1, np.int64),
                       np.zeros(1, np.int64))
        nf = np.concatenate([np.diff(p.foff) for p in parts])
        nv = np.concatenate([np.diff(p.voff) for p in parts])
        faces = np.concatenate([p.faces for p in parts])
        verts = np.concatenate([p.verts for p in parts])
        F = np.concatenate([p.F for p in parts])
        UV = np.concatenate([p.UV for p in parts])
        stretch = np.concatenate([p.stretch for p in parts])
        f0, v0 = np.r_[0, np.cumsum(nf)], np.r_[0, np.cumsum(nv)]
        perm = np.argsort(faces[f0[:-1]], kind="stable")  # by first face
        fi, vi = _ranges(f0[:-1][perm], nf[perm]), _ranges(v0[:-1][perm], nv[perm])
        return cls(faces[fi], verts[vi], F[fi], UV[vi], stretch[perm], np.r_[0, np.cumsum(nf[perm])],
                   np.r_[0, np.cumsum(nv[perm])])

    @classmethod
    def of(cls, charts):
        """From a list of `Chart`."""
        if not charts:
            return cls.concatenate([])
        return cls(np.concatenate([c.faces for c in charts]), np.concatenate([c.verts for c in charts]),
                   np.concatenate([c.F for c in charts]), np.concatenate([c.UV for c in charts]),
                   np.array([c.stretch for c in charts], dtype=np.float64),
                   np.r_[0, np.cumsum([len(c.faces) for c in charts])],
                   np.r_[0, np.cumsum([len(c.verts) for c in charts])])

    def __len__(self):
        return len(self.foff) - 1

    def __getitem__(self, c):
        if not -len(self) <= c < len(self):
            raise IndexError(c)
        c %= len(self)
        f, v = slice(self.foff[c], self.foff[c + 1]), slice(self.voff[c], self.voff[c + 1])
        return Chart(self.faces[f], self.verts[v], self.F[f], self.UV[v], float(self.stretch[c]))

    def __iter__(self):
        return (self[c] for c in range(len(self)))


def _ranges(start, length):
    """Concatenated ``arange(start_i, start_i + length_i)``: (sum length,) int64."""
    first = np.cumsum(length) - length
    return np.repeat(start - first, length) + np.arange(int(length.sum()))


def single_triangle_charts(Vp, Fp, faces):
    """Charts of pieces that are one triangle each, in bulk: their exact isometric flattening.

    What the general path (`disk_faces`, then `flatten_chart`) gives such a piece: local
    vertices sorted, the piece's winding, `triangle_chart`'s map, stretch 1.

    Parameters
    ----------
    Vp : (n, 3) float64
    Fp : (m, 3) int64
        Faces over split vertices, wound per piece.
    faces : (t,) int64
        Faces that are a piece alone.

    Returns
    -------
    ChartList
        One chart per face, in the order of `faces`.
    """
    T = Fp[faces]
    order = np.argsort(T, axis=1, kind="stable")  # local ids: the corners' ranks (as `local_mesh`)
    verts = np.take_along_axis(T, order, axis=1)
    Fl = np.argsort(order, axis=1)
    UVc = triangle_charts(Vp[T])  # per corner, in the face's corner order
    UV = np.zeros_like(UVc)
    np.put_along_axis(UV, Fl[:, :, None], UVc, axis=1)
    t = len(faces)
    return ChartList(np.asarray(faces, dtype=np.int64), verts.reshape(-1), Fl, UV.reshape(-1, 2), np.ones(t),
                     np.arange(t + 1), 3 * np.arange(t + 1))


#: pieces of at most this many faces whose dual graph is a tree are unfolded in bulk
#: (`unfolded_tree_charts`); their boundary self-intersection test is quadratic per chart
TREE_MAX_FACES = 16


def unfolded_tree_charts(Vp, Fp, glued, labels, faces):
    """Charts of small pieces whose dual graph is a tree, unfolded isometrically in bulk.

    A piece whose glued face pairs form a tree has no interior vertex (its fans are paths of
    that tree), so laying each triangle rigidly against its parent across their shared edge,
    from the piece's first face on, places every vertex once: an exact isometry (stretch 1),
    wound as the piece (counter-clockwise, no flip). Only a self-overlapping boundary can
    fail the chart checks: those pieces are returned for the general path.

    Parameters
    ----------
    Vp : (n, 3) float64
    Fp : (m, 3) int64
        Faces over split vertices, wound consistently per piece.
    glued : (g, 2) int64
        Glued face pairs (`Pieces.glued`).
    labels : (m,) int64
        Piece of each face.
    faces : (t,) int64
        Faces of the pieces to unfold (whole pieces, each a tree of 2 or more faces).

    Returns
    -------
    charts : ChartList
        One chart per piece whose unfolding passed, faces sorted, vertices sorted (as
        `local_mesh`), the piece's winding.
    rejected : (r,) int64
        Faces of the pieces left to the general path (self-overlapping unfoldings).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order

    from ..raster.crossings import segments_intersect

    faces = faces[np.argsort(labels[faces], kind="stable")]  # grouped by piece, sorted in each
    t = len(faces)
    m = len(Fp)
    loc = np.full(m, -1, dtype=np.int64)
    loc[faces] = np.arange(t)
    ga, gb = loc[glued[:, 0]], loc[glued[:, 1]]
    keep = (ga >= 0) & (gb >= 0)
    ga, gb = ga[keep], gb[keep]
    lab = labels[faces]
    first = np.r_[True, lab[1:] != lab[:-1]]  # the first face of each piece: its root
    roots = np.flatnonzero(first)
    # one breadth-first forest from a virtual root joined to every piece's first face
    G = coo_matrix((np.ones(len(ga) + len(roots)), (np.r_[ga, np.full(len(roots), t)], np.r_[gb, roots])),
                   shape=(t + 1, t + 1)).tocsr()
    _, pred = breadth_first_order(G, t, directed=False, return_predecessors=True)
    pred = pred[:t].astype(np.int64)
    depth = np.zeros(t, dtype=np.int64)
    up = pred.copy()
    while np.any(up != t):
        depth += up != t
        up = np.where(up != t, pred[np.minimum(up, t - 1)], t)
    T = Fp[faces]
    piece = np.cumsum(first) - 1
    npc = len(roots)
    nv = len(Vp)
    # each piece's own copy of its vertices (regions cut from one piece share some: `region_charts`)
    ukey, Ti = np.unique(np.repeat(piece, 3) * nv + T.reshape(-1), return_inverse=True)
    Ti = Ti.reshape(-1, 3)
    U = np.zeros((len(ukey), 2))
    UVr = triangle_charts(Vp[T[roots]])
    U[Ti[roots]] = UVr
    for d in range(1, int(depth.max(initial=0)) + 1):
        f = np.flatnonzero(depth == d)
        p = pred[f]
        shared = (Ti[f][:, :, None] == Ti[p][:, None, :]).any(axis=2)
        jc = np.argmin(shared, axis=1)  # the corner off the shared edge
        r = np.arange(len(f))
        corners = np.stack([(jc + 1) % 3, (jc + 2) % 3, jc], 1)
        a, b, c = Ti[f[:, None], corners].T
        loc2 = triangle_charts(Vp[T[f[:, None], corners]])  # a at 0, b on +u, c above
        A, B = U[a], U[b]
        ang = np.arctan2(B[:, 1] - A[:, 1], B[:, 0] - A[:, 0])
        cs, sn = np.cos(ang), np.sin(ang)
        q = loc2[r, 2]
        U[c] = A + np.stack([cs * q[:, 0] - sn * q[:, 1], sn * q[:, 0] + cs * q[:, 1]], 1)
    # pieces whose boundary crosses itself go to the general path (it splits them)
    H = np.stack([Ti, np.roll(Ti, -1, axis=1)], 2).reshape(-1, 2)
    hp = np.repeat(piece, 3)
    nk = len(ukey)
    key = np.minimum(H[:, 0], H[:, 1]) * nk + np.maximum(H[:, 0], H[:, 1])
    o = np.argsort(key, kind="stable")
    ks = key[o]
    once = np.ones(len(ks), dtype=bool)
    dup = ks[1:] == ks[:-1]
    once[1:] &= ~dup
    once[:-1] &= ~dup
    E, ep = H[o[once]], hp[o[once]]
    order = np.argsort(ep, kind="stable")
    E, ep = E[order], ep[order]
    nb = np.bincount(ep, minlength=npc)
    start = np.r_[0, np.cumsum(nb)][:-1]
    li = np.arange(len(ep)) - start[ep]
    cnt = nb[ep] - 1 - li  # pairs (i, j > i) within the piece
    i = np.repeat(np.arange(len(ep)), cnt)
    j = i + 1 + (np.arange(len(i)) - np.repeat(np.cumsum(cnt) - cnt, cnt))
    touch = (E[i, 0] == E[j, 0]) | (E[i, 0] == E[j, 1]) | (E[i, 1] == E[j, 0]) | (E[i, 1] == E[j, 1])
    i, j = i[~touch], j[~touch]
    bad = np.zeros(npc, dtype=bool)
    if len(i):
        hit = segments_intersect(U[E[i, 0]], U[E[i, 1]], U[E[j, 0]], U[E[j, 1]])
        bad[ep[i[hit]]] = True
    ok = ~bad[piece]
    rejected = faces[~ok]
    # the accepted charts: faces sorted per piece, vertices sorted per piece
    fo, po, To = faces[ok], piece[ok], Ti[ok]
    vi = np.unique(To)  # (ukey is sorted by piece, then vertex)
    vpiece, verts = ukey[vi] // nv, ukey[vi] % nv
    Fl = np.searchsorted(vi, To)
    kept = np.unique(po)
    foff = np.r_[0, np.cumsum(np.bincount(po, minlength=npc)[kept])]
    voff = np.r_[0, np.cumsum(np.bincount(vpiece, minlength=npc)[kept])]
    Fl = Fl - np.repeat(voff[:-1], np.diff(foff))[:, None]
    charts = ChartList(fo, verts, Fl, U[vi], np.ones(len(kept)), foff, voff)
    return charts, rejected


def region_charts(Vp, Fp, glued, regions, bent=None):
    """Charts of small regions (a piece cut at hard edges), flattened exactly in bulk.

    A region of one triangle is laid out as a piece of one (`single_triangle_charts`), a
    region of at most `TREE_MAX_FACES` faces whose glued pairs form a tree is unfolded
    (`unfolded_tree_charts`): what the general path gives them up to a rigid motion (its
    projection of a planar chart, ARAP's map of a bent strip at stretch 1 instead of about
    1). Regions whose unfolding overlaps itself, or that `bent` says are split for their
    shape, are left to the general path.

    Parameters
    ----------
    Vp : (n, 3) float64
    Fp : (m, 3) int64
        Faces over split vertices, wound consistently per piece.
    glued : (g, 2) int64
        Glued face pairs (`Pieces.glued`).
    regions : list of (k,) int64
        Sorted, disjoint face sets, each connected through `glued` and holding no hard pair.
    bent : callable, optional
        ``bent(faces, UV, F)``: whether a chart is split for its shape.

    Returns
    -------
    charts : ChartList
    back : list of int
        Indices of the regions left to the general path.
    """
    if not regions:
        return ChartList.concatenate([]), []
    sizes = np.array([len(f) for f in regions])
    lab = np.full(len(Fp), -1, dtype=np.int64)
    lab[np.concatenate(regions)] = np.repeat(np.arange(len(regions)), sizes)
    a, b = lab[glued[:, 0]], lab[glued[:, 1]]
    inner = (a == b) & (a >= 0)
    pairs = np.bincount(a[inner], minlength=len(regions))
    one = np.flatnonzero(sizes == 1)
    tree = np.flatnonzero((sizes > 1) & (sizes <= TREE_MAX_FACES) & (pairs == sizes - 1))
    parts = [single_triangle_charts(Vp, Fp, np.concatenate([regions[i] for i in one]) if len(one) else one)]
    back = set(range(len(regions))) - set(one.tolist()) - set(tree.tolist())
    if len(tree):
        tc, rejected = unfolded_tree_charts(Vp, Fp, glued[inner], lab, np.concatenate([regions[i] for i in tree]))
        back |= set(np.unique(lab[rejected]).tolist())
        if bent is not None:
            split = [c for c in range(len(tc)) if bent(tc[c].faces, tc[c].UV, tc[c].F)]
            if split:
                back |= {int(lab[tc[c].faces[0]]) for c in split}
                tc = ChartList.of([ch for c, ch in enumerate(tc) if c not in set(split)])
        parts.append(tc)
    return ChartList.concatenate(parts), sorted(back)


@dataclass
class Segmentation:
    charts: ChartList
    pieces: object
    stats: dict = field(default_factory=dict)
    cutter: object = None


def segment(V, F, method="arap", max_stretch=MAX_STRETCH, max_charts=None, flatten_options=None,
            progress=None, coarse=True, workers=None, hard_angle=HARD_ANGLE, groups=None, strict=True,
            corner_keys=None, _pool=None):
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
    hard_angle : float
        Degrees: glued faces whose normals differ by more are always on two charts
        (`uvtool.atlas.segment.hard_pairs`; 180: none). Not applied to the pieces segmented
        coarse-to-fine (scans, whose sharp edges are noise).
    groups : (m,) int, optional
        A group per face (material): faces of different groups are on different charts.
    corner_keys : (m, 3) int, optional
        The input's normal of each face corner as an id (-1: none): where a file splits its
        normals (a hard edge an artist set, whatever its angle) the faces are on two charts
        (`uvtool.atlas.segment.split_normal_pairs`).
    strict : bool
        With ``coarse=False``: split every chart over the bound down to single triangles
        (else charts under `MIN_STRETCH_SPLIT` faces are kept, as on large pieces).
    _pool : _Pool, optional
        Worker processes to share (the coarse pass of a large piece runs in
        those of its fine pass, even on small levels); the caller closes it.

    Returns
    -------
    Segmentation
        ``charts`` (`ChartList`) ordered by their first face; ``pieces`` from
        `manifold_pieces`; ``stats`` counts of splits by reason.
    """
    takes_init = "init" in get_method(method).options  # (an unknown name fails here, before any work)
    opts = dict(flatten_options or {})
    if len(F) == 0:
        return Segmentation(charts=ChartList.concatenate([]),
                            pieces=manifold_pieces(V, np.zeros((0, 3), dtype=np.int64)), stats={"splits": {}})

    weld = weld_coincident(V)
    pieces = manifold_pieces(V, weld[F])
    Fp = pieces.F
    Vp = V[pieces.vertex]
    sizes = np.bincount(pieces.labels)
    # a piece of one triangle is one chart, flattened exactly without a solver: in bulk
    alone = sizes[pieces.labels] == 1
    bulk = [single_triangle_charts(Vp, Fp, np.flatnonzero(alone))]
    # so are small pieces whose glued pairs form a tree (strips, quads): unfolded in bulk
    pairs = np.bincount(pieces.labels[pieces.glued[:, 0]], minlength=len(sizes)) if len(pieces.glued) else 0
    cos = pair_cosines(Vp, Fp, pieces.glued) if len(pieces.glued) else np.zeros(0)  # (one normal pass for all)
    hard = hard_pairs(Vp, Fp, pieces.glued, hard_angle, cos=cos)
    # in a dense piece (a scan, a terrain) steep edges that are a tiny share of its edge length
    # are noise, not the creases of a model: there the angle makes no seam
    dense = sizes > DENSE_PIECE
    if len(hard) and dense.any():
        hard &= ~noise_creases(Vp, pieces.glued_edge, hard, pieces.labels[pieces.glued[:, 0]], dense)
    # material borders and split normals: what the file says, kept everywhere
    hard |= hard_pairs(Vp, Fp, pieces.glued, 180.0, groups, corner_keys=corner_keys)
    # pieces cut at hard edges, whose charts all meet the stretch bound: all but the large ones
    # (scans: their sharp edges and small stretched patches are noise, `MIN_STRETCH_SPLIT`)
    fine = sizes <= COARSE_ABOVE if coarse else np.full(len(sizes), strict)
    hard &= fine[pieces.labels[pieces.glued[:, 0]]] if len(hard) else hard
    # pieces with a hard edge are cut into regions first, not unfolded whole
    with_hard = np.bincount(pieces.labels[pieces.glued[hard, 0]], minlength=len(sizes)) > 0
    tree = (sizes > 1) & (sizes <= TREE_MAX_FACES) & (pairs == sizes - 1) & ~with_hard
    rest = np.flatnonzero(~alone & ~tree[pieces.labels])
    if tree.any():
        tc, rejected = unfolded_tree_charts(Vp, Fp, pieces.glued, pieces.labels, np.flatnonzero(tree[pieces.labels]))
        bulk.append(tc)
        rest = np.sort(np.r_[rest, rejected])
    bulk = ChartList.concatenate(bulk)
    order = rest[np.argsort(pieces.labels[rest], kind="stable")]  # (stable: faces sorted per piece)
    bounds = np.flatnonzero(np.r_[True, np.diff(pieces.labels[order]) != 0, True])
    piece_faces = [order[bounds[i]:bounds[i + 1]] for i in range(len(bounds) - 1)] if len(order) else []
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
        W = dual_graph(Vp, Fp, pieces.glued, cos=cos)
        partner = quad_partners(Vp, Fp, pieces.glued, pieces.glued_edge, cos=cos)
        if hard.any():
            # pieces with hard edges become their regions (none of them is large: `simplified`
            # is re-keyed to the new positions of the large pieces)
            cut = [with_hard[pieces.labels[faces[0]]] for faces in piece_faces]
            regions = iter(feature_regions(W, pieces.glued, hard, [f for f, c in zip(piece_faces, cut) if c], partner))
            new, moved = [], {}
            for i, (faces, c) in enumerate(zip(piece_faces, cut)):
                if c:
                    new.extend(next(regions))
                else:
                    moved[i] = len(new)
                    new.append(faces)
            piece_faces = new
            simplified = {moved[i]: v for i, v in simplified.items()}
        face_area = doublearea(Vp, Fp)
        total_area = face_area.sum()

        def bent(faces, UV, Fd):
            """A chart split for its shape: a bent strip, a crescent, a star (it packs badly)."""
            return (len(faces) >= MIN_SHAPE_SPLIT and fine[pieces.labels[faces[0]]]
                    and face_area[faces].sum() > MIN_SHAPE_SHARE * total_area and compactness(UV, Fd) < MIN_COMPACTNESS)

        if hard.any() and max_charts is None:
            # the small regions the hard edges cut (a low-poly model's quads and triangles) are
            # flattened exactly in bulk, as such pieces are
            small = [i for i, faces in enumerate(piece_faces) if i not in simplified and len(faces) <= TREE_MAX_FACES]
            exact, back = region_charts(Vp, Fp, pieces.glued, [piece_faces[i] for i in small], bent)
            gone = set(small) - {small[j] for j in back}
            kept = [i for i in range(len(piece_faces)) if i not in gone]
            simplified = {kept.index(i): v for i, v in simplified.items()}
            piece_faces = [piece_faces[i] for i in kept]
            bulk = ChartList.concatenate([bulk, exact])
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
        reasons = {"not_disk": 0, "solver": 0, "flipped": 0, "overlap": 0, "stretch": 0, "stretch_kept": 0,
                   "shape": 0}
        done_faces = len(bulk.faces)
        if progress is not None and done_faces:
            progress(done_faces)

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
            if status == "stretch" and len(faces) < MIN_STRETCH_SPLIT and not fine[pieces.labels[faces[0]]]:
                status = "ok"
                reasons["stretch_kept"] += 1
            if status == "ok" and bound < np.inf and bent(faces, UV, Fd):
                status = "shape"
            if status == "ok":
                charts.append(Chart(faces, verts, Fd, UV, stretch))
                done_faces += len(faces)
                if progress is not None:
                    progress(done_faces)
                return []
            reasons[status] += 1
            # a locally injective map of the whole is a good start for its halves
            child = None if UV is None else (verts, UV)
            return [(half, child) for half in bisect(W, faces, partner=partner)]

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
    except BaseException:  # an error, Ctrl-C or SIGTERM: no worker may outlive it
        if own_pool:
            pool.close(abort=True)
        raise
    if own_pool:
        pool.close()
    charts = ChartList.concatenate([ChartList.of(charts), bulk])
    cutter = None
    if len(charts):  # (kept only where a chart could be cut for packing: the dual graph is large)
        fine_face = fine[pieces.labels]
        if _large(charts, face_area, total_area, fine_face).any():
            cutter = _Cutter(Vp, W, partner, face_area, total_area, fine_face, max_stretch)
    return Segmentation(charts=charts, pieces=pieces, stats={"splits": reasons}, cutter=cutter)


class _Cutter:
    """What `cut_chart` and `box_candidates` need of a segmentation to cut its charts further: the split-vertex
    positions, the dual graph and quad partners (`bisect`), face areas, and which charts are of
    pieces cut at hard edges (`fine`, per face: the others are scans), and the stretch bound
    every half must meet."""

    def __init__(self, Vp, W, partner, face_area, total_area, fine, max_stretch):
        self.Vp, self.W, self.partner, self.face_area, self.total_area = Vp, W, partner, face_area, total_area
        self.fine = np.asarray(fine, dtype=bool)
        self.max_stretch = max_stretch


def _cut_for_packing(cs, seg, pack, base):
    """`cs` and its packing with the large charts that fill their rectangles badly cut where the
    atlas then holds more; else `cs` and `base`, its packing.

    Only where those charts leave more than `BOX_WASTE` of the chart area empty in their
    rectangles: the emptiest chart cut in two (`box_candidates`, `cut_chart`), kept if a coarse
    packing (``pack(charts, estimate=True)``) holds `BOX_MIN_GAIN` more, at most `BOX_TRIES`
    cuts tried; the result packed in full and kept only if it holds more than `base`. The cuts
    are counted in ``seg.stats``."""
    if seg.cutter is None:  # (no chart large enough to be a candidate)
        return cs, base
    start, cuts, tried, est = cs, 0, set(), None
    for _ in range(BOX_TRIES):
        cand, waste = box_candidates(cs, seg.cutter)
        if waste.sum() <= BOX_WASTE * seg.cutter.total_area / 2:
            break
        new = None
        for c in cand.tolist():
            first = int(cs.faces[cs.foff[c]])
            if first not in tried:
                tried.add(first)
                new = cut_chart(cs, c, seg.cutter)
                if new is not None:
                    break
        if new is None:
            break
        if est is None:
            est = base[3].get("estimate")
            est = pack(cs, estimate=True)[3]["utilization"] if est is None else est
        u = pack(new, estimate=True)[3]["utilization"]
        if u > est * (1 + BOX_MIN_GAIN):
            cs, est, cuts = new, u, cuts + 1
    full = pack(cs) if cuts else None
    kept = full is not None and full[3]["utilization"] > base[3]["utilization"]
    seg.stats.setdefault("splits", {})["box"] = cuts if kept else 0
    return (cs, full) if kept else (start, base)


def _large(charts, face_area, total_area, fine):
    """The charts (n,) bool over `BOX_SHARE` of the area, of 4 faces or more, on `fine` faces."""
    area = np.add.reduceat(face_area[charts.faces], charts.foff[:-1])
    return (area > BOX_SHARE * total_area) & (np.diff(charts.foff) >= 4) & fine[charts.faces[charts.foff[:-1]]]


def box_candidates(charts, cutter):
    """Charts worth cutting for packing: more than `BOX_SHARE` of the area, at most `MIN_BOX_FILL`
    of their least bounding rectangle filled; (chart indices, their empty rectangle area),
    emptiest first."""
    from .pack.footprint import rect_area

    if cutter is None or cutter.total_area <= 0 or not len(charts):
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    big = np.flatnonzero(_large(charts, cutter.face_area, cutter.total_area, cutter.fine))
    out, waste = [], []
    for c in big.tolist():
        ch = charts[c]
        rect, a = rect_area(ch.UV), _uv_area(ch.UV, ch.F)
        if rect > 0 and a < MIN_BOX_FILL * rect:
            out.append(c)
            waste.append(rect - a)
    order = np.argsort(-np.asarray(waste), kind="stable")
    return np.asarray(out, dtype=np.int64)[order], np.asarray(waste)[order]


def cut_chart(charts, c, cutter):
    """`charts` with chart c cut in two by `bisect` (each half keeping its part of the map: the
    same texel density, no overlap, its stretch recomputed), or None where a half is not a disk
    or, on its own, over the stretch bound."""
    ch = charts[int(c)]
    order = np.argsort(ch.faces, kind="stable")
    faces = ch.faces[order]
    parts = [_sub_chart(ch, order, faces, h, cutter.Vp)
             for h in bisect(cutter.W, faces, partner=cutter.partner)]
    # (a half's stretch, on its own area, can pass the bound its chart met as a whole)
    if any(p is None or (len(p.faces) > 1 and not p.stretch <= cutter.max_stretch) for p in parts):
        return None
    keep = np.ones(len(charts), dtype=bool)
    keep[int(c)] = False
    rest = ChartList.of([charts[int(k)] for k in np.flatnonzero(keep)])
    return ChartList.concatenate([rest, ChartList.of(parts)])


def _uv_area(UV, F):
    """Area of a chart's map (either winding)."""
    return 0.5 * abs(signed_doublearea_2d(UV, F).sum())


def _sub_chart(ch, order, faces, part, Vp):
    """The chart of the faces `part` (sorted, a subset of the sorted `faces` of `ch`, whose rows
    in `ch` are `order`), with its part of the map; None when it is not a disk."""
    rows = order[np.searchsorted(faces, part)]
    Fl = ch.F[rows]
    used = np.unique(Fl)
    local = np.full(len(ch.verts), -1, dtype=np.int64)
    local[used] = np.arange(len(used))
    Fs = local[Fl]
    if disk_faces(Fs) is None:
        return None
    UV = ch.UV[used]
    V = Vp[ch.verts[used]]
    return Chart(ch.faces[rows], ch.verts[used], Fs, UV, chart_stretch(V, Fs, UV))


def compactness(UV, F):
    """A chart's UV area over its convex hull's: 1 for convex charts, small for bent ones."""
    from ..geometry.hull import convex_hull_2d
    from ..geometry.hull import polygon_area

    area = _uv_area(UV, F)
    try:
        hull = polygon_area(UV[convex_hull_2d(UV)])
    except ValueError:  # no area
        return 1.0
    return float(area / hull) if hull > 0 else 1.0


def _coarse_charts(Vc, Fc, method, max_stretch, flatten_options, pool, with_maps):
    """Charts of a simplified copy for `coarse_parts`: (faces, None or (positions, faces, map)) each."""
    seg = segment(Vc, Fc, method, max_stretch, None, flatten_options, coarse=False, hard_angle=180.0, strict=False,
                  _pool=pool)
    if not with_maps:
        return [(c.faces, None) for c in seg.charts]
    Vs = Vc[seg.pieces.vertex]
    return [(c.faces, (Vs[c.verts], c.F, c.UV)) for c in seg.charts]


def default_workers():
    """``$UVTOOL_WORKERS`` if set, else the number of CPUs (at most 4), 1 under ``make -j``
    (`uvtool.processes.cpu_share`)."""
    return cpu_share()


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
        # a planar chart (a CAD face, a wall, a box side): its projection is the isometry every
        # free-boundary method converges to, without a solve
        flat = nearly_planar(Vc, Fc, PLANAR_TILT)
        if flat is not None:
            return flat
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
            # workers die with this process (even by SIGKILL) and leave Ctrl-C to it
            self.ex = forked_executor(self.workers)
            if self.ex is None:  # no fork on this platform: stay serial
                self.workers = 1
        return self.ex

    def map(self, fn, items, sizes, shared=False):
        ex = self.executor(sum(sizes), shared) if len(items) >= 2 else None
        if ex is None:
            return [fn(a) for a in items]
        # biggest first, so the last task to finish is a small one
        order = np.argsort(-np.asarray(sizes), kind="stable")
        futures = {int(i): ex.submit(fn, items[i]) for i in order}
        return [futures[i].result() for i in range(len(items))]

    def close(self, abort=False):
        """Stop the workers: after their tasks, or (`abort`: an error or a signal unwinds) at once."""
        if self.ex is None:
            return
        if abort:
            kill_executor(self.ex)
        else:
            self.ex.shutdown()
        self.ex = None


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
        The packer's scalars (`uvtool.atlas.pack.pack_charts`'s info without its per-chart
        arrays: a report of 200k charts need not list 600k numbers).
    rotations : (n,) float64
        Rotation of each chart (radians).
    translations : (n, 2) float64
        Translation of each chart.
    """

    UV: np.ndarray
    FUV: np.ndarray
    F: np.ndarray
    chart: np.ndarray
    reoriented: np.ndarray
    segmentation: object
    pack_info: dict
    rotations: np.ndarray = None
    translations: np.ndarray = None


def build_atlas(V, F, method="arap", max_stretch=MAX_STRETCH, max_charts=None, resolution=2048, padding=4,
                texels_per_unit=None, flatten_options=None, clock=None, progress=None, hard_angle=HARD_ANGLE,
                groups=None, corner_keys=None):
    """Segment, flatten and pack a mesh into one atlas.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        Faces with positive area and distinct vertices.
    method, max_stretch, max_charts, flatten_options, hard_angle, groups, corner_keys
        See `segment`.
    resolution, padding, texels_per_unit
        See `uvtool.atlas.pack.pack_charts` (texels per unit of V's length).
    clock : object with ``lap(name)``, optional
        Timed after each stage.

    Returns
    -------
    Atlas
    """
    from .pack import ChartArrays, pack_chart_arrays

    seg = segment(V, F, method, max_stretch, max_charts, flatten_options, progress, hard_angle=hard_angle,
                  groups=groups, corner_keys=corner_keys)
    release_memory()  # the segmentation's temporaries: not resident through packing and metrics
    if clock is not None:
        clock.lap("segment")
    def pack(cs, estimate=False):
        fchart = np.repeat(np.arange(len(cs)), np.diff(cs.foff))  # chart of each chart face
        FUVc = cs.F + cs.voff[fchart, None]  # UV index of each chart-face corner
        if not len(cs):
            return fchart, FUVc, np.zeros((0, 2)), {}
        return (fchart, FUVc) + pack_chart_arrays(ChartArrays(cs.UV, FUVc, cs.voff, cs.foff), resolution=resolution,
                                                  padding=padding, texels_per_unit=texels_per_unit, estimate=estimate)

    cs = seg.charts
    fchart, FUVc, UV, info = pack(cs)
    if texels_per_unit is None and max_charts is None and len(cs) and info["utilization"] < BOX_UTIL:
        cs, (fchart, FUVc, UV, info) = _cut_for_packing(cs, seg, pack, (fchart, FUVc, UV, info))
        seg.charts = cs
    seg.cutter = None  # (the dual graph: not resident through the metrics)
    n = len(cs)
    if clock is not None:
        clock.lap("pack")
    m = len(F)
    Fin = np.asarray(F, dtype=np.int64)
    FUV = np.zeros((m, 3), dtype=np.int64)
    Fout = Fin.copy()
    chart = np.zeros(m, dtype=np.int64)
    pieces = seg.pieces
    faces = cs.faces
    # the UV index of each piece corner: its split vertex, found in its chart's sorted vertices
    nsplit = max(len(pieces.vertex), 1)
    vchart = np.repeat(np.arange(n), np.diff(cs.voff))
    Lp = np.searchsorted(vchart * nsplit + cs.verts, fchart[:, None] * nsplit + pieces.F[faces])
    # the file corner under each piece corner (the piece swapped corners 1, 2 of reoriented faces)
    Fc = Fin[faces]
    r = pieces.reoriented[faces]
    Fc[r] = Fc[r][:, [0, 2, 1]]
    # corner j of the chart face is corner k of the piece face
    k = np.argmax(Lp[:, :, None] == FUVc[:, None, :], axis=1)
    Fout[faces] = np.take_along_axis(Fc, k, axis=1)
    FUV[faces] = FUVc
    chart[faces] = fchart
    # a face is reoriented when its output winding differs from the input's (cyclic order)
    same = np.zeros(m, dtype=bool)
    for s in range(3):
        same |= np.all(np.roll(Fin, s, axis=1) == Fout, axis=1)
    reoriented = ~same
    rotations, translations = info.pop("rotations", np.zeros(0)), info.pop("translations", np.zeros((0, 2)))
    return Atlas(UV=UV, FUV=FUV, F=Fout, chart=chart, reoriented=reoriented, segmentation=seg, pack_info=info,
                 rotations=rotations, translations=translations)


def single_chart_problem(UV, F, simple_boundary=False):
    """Why a one-chart flattening of a disk fails the atlas guarantees (a str), or None.

    Parameters
    ----------
    UV : (n, 2) float64
    F : (m, 3) int64
        Counter-clockwise where not flipped.
    simple_boundary : bool
        The boundary is already known not to cross itself (the flattener checked this map or
        a similar copy of it): only the faces are tested.
    """
    from ..metrics.distortion import boundary_self_intersections
    from .charts import bad_faces

    bad = int(bad_faces(UV, F).sum())
    if bad:
        return f"{bad} flipped or degenerate triangles"
    if simple_boundary:
        return None
    crossings = boundary_self_intersections(UV, F, weld=False)  # one UV per vertex: no copies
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
