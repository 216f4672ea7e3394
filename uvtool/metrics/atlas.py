"""Metrics of a UV atlas (many charts): charts, mirrored charts, chart-relative flips, seams.

Works for any atlas, uvtool's or xatlas's. A *chart* is a connected component
of the UV mesh ``FUV``: two faces are in one chart iff they share a UV edge
(two UV indices). Orientation is judged per chart against the surface, so that
a texture showing mirrored on the surface is counted even where the file's face
windings are inconsistent (see :func:`atlas_metrics`).
"""

import numpy as np
from scipy.sparse.csgraph import breadth_first_order, connected_components

from ..geometry.measures import doublearea, signed_doublearea_2d, unit_box
from ..topology.adjacency import face_adjacency, face_graph
from ..topology.edges import boundary_edges, directed_edges, unique_edges
from ..raster.crossings import crossing_pairs
from ..sorting import unique_rows_inverse
from .distortion import distortion_metrics, finite_or_none


def _labels_by_lowest_face(labels):
    """Renumber components so that chart c is the one whose lowest face is the c-th lowest."""
    _, first = np.unique(labels, return_index=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[labels]


def chart_labels(FUV):
    """Chart of each face: connected components of faces sharing a UV edge.

    Parameters
    ----------
    FUV : (m, 3) int64
        Per-corner UV indices.

    Returns
    -------
    (m,) int64
        Chart ids 0..c-1, numbered in the order of each chart's lowest face id
        (so face 0 is in chart 0), hence deterministic.
    """
    FUV = np.asarray(FUV, dtype=np.int64)
    fa, fb, _ = face_adjacency(FUV)
    _, labels = connected_components(face_graph(len(FUV), fa, fb), directed=False)
    return _labels_by_lowest_face(labels)


def _chart_parity(m, labels, fa, fb, consistent):
    """Parity (+1/-1) of each face relative to its chart's lowest face, over UV edges.

    One BFS from a virtual root joined to every chart's lowest face gives a
    spanning forest; the parity to the root (odd number of inconsistent tree
    edges: -1) is then found by pointer jumping, O(m log depth) without a loop
    over charts. Also returns the number of charts with no consistent
    orientation (a pair whose parities contradict its edge).
    """
    nc = int(labels.max()) + 1 if m else 0
    _, roots = np.unique(labels, return_index=True)
    r = np.full(len(roots), m)
    G = face_graph(m + 1, np.concatenate([fa, r]), np.concatenate([fb, roots]))
    _, pred = breadth_first_order(G, m, directed=False, return_predecessors=True)
    # parity of each tree edge (pred[v], v), looked up among the face pairs
    lo, hi = np.minimum(fa, fb), np.maximum(fa, fb)
    key = lo * (m + 1) + hi
    order = np.argsort(key, kind="stable")
    key, flag = key[order], (~consistent[order]).astype(np.int8)
    anc = pred[:m].astype(np.int64)
    par = np.zeros(m + 1, dtype=np.int8)
    tree = anc != m
    v = np.flatnonzero(tree)
    q = np.minimum(anc[v], v) * (m + 1) + np.maximum(anc[v], v)
    par[v] = flag[np.searchsorted(key, q)]
    anc = np.append(anc, m)
    while np.any(anc != m):
        par = par ^ par[anc]
        anc = anc[anc]
    p = 1 - 2 * par[:m].astype(np.int64)
    bad = (p[fa] == p[fb]) != consistent
    nonorientable = len(np.unique(labels[fa[bad]])) if bad.any() else 0
    return p, nc, nonorientable


def _seam_edges(F, FUV):
    """Undirected 3D edges, and which of them are seams.

    A seam is an edge whose incident faces do not all give its two endpoints the
    same UV indices; an edge with one incident face (mesh boundary) is not.
    """
    E, he = unique_edges(F)
    H, T = directed_edges(F), directed_edges(FUV)
    swap = H[:, 0] > H[:, 1]  # UV index at the lower / higher vertex id
    t_lo = np.where(swap, T[:, 1], T[:, 0])
    t_hi = np.where(swap, T[:, 0], T[:, 1])
    order = np.argsort(he, kind="stable")
    e, t_lo, t_hi = he[order], t_lo[order], t_hi[order]
    same = e[1:] == e[:-1]
    differ = same & ((t_lo[1:] != t_lo[:-1]) | (t_hi[1:] != t_hi[:-1]))
    seam = np.zeros(len(E), dtype=bool)
    seam[e[1:][differ]] = True
    return E, seam


def _charts_with_self_overlap(UV, FUV, labels, nc):
    """Number of charts whose own UV boundary has two crossing edges (edges sharing a vertex excluded).

    Vectorized over charts: UV vertices are welded by (chart, coordinates), so
    duplicated coordinates do not count as crossings and charts never share a
    vertex; candidate pairs come from one grid per chart
    (`uvtool.raster.crossings.crossing_pairs`), so only edges of the same chart that
    may meet are tested.
    """
    m = len(FUV)
    lab3 = np.repeat(labels, 3)
    t = FUV.ravel()
    pair, inv = np.unique(lab3 * len(UV) + t, return_inverse=True)
    plab, pt = pair // len(UV), pair % len(UV)
    rows = np.column_stack([plab.astype(np.float64), UV[pt]])
    _, weld = unique_rows_inverse(rows)
    Fw = weld[inv.ravel()].reshape(m, 3)
    wlab = np.zeros(int(Fw.max()) + 1, dtype=np.int64)
    wlab[Fw.ravel()] = lab3
    wuv = np.zeros((len(wlab), 2))
    wuv[Fw.ravel()] = UV[t]
    E = boundary_edges(Fw)
    if len(E) < 2:
        return 0
    c = wlab[E[:, 0]]
    i, _ = crossing_pairs(wuv[E[:, 0]], wuv[E[:, 1]], group=c, E=E)
    return int(len(np.unique(c[i])))


def _orientation(V, F, UV, FUV, degenerate_tol):
    """Charts, chart-relative signed UV areas and flips (see `atlas_metrics`), on a unit-size copy."""
    m = len(F)
    fa, fb, consistent = face_adjacency(FUV)
    _, labels = connected_components(face_graph(m, fa, fb), directed=False)
    labels = _labels_by_lowest_face(labels)
    p, nc, nonorientable = _chart_parity(m, labels, fa, fb, consistent)

    Vu, extent = unit_box(V)
    a3 = doublearea(Vu, F) / 2
    agree = np.bincount(labels, weights=a3 * (p > 0), minlength=nc)
    ref = np.where(agree >= np.bincount(labels, weights=a3, minlength=nc) - agree, 1, -1)
    a = p * ref[labels] * signed_doublearea_2d(UV, FUV) / 2
    total = np.bincount(labels, weights=a, minlength=nc)
    valid = (a3 > degenerate_tol * a3.max(initial=0.0)) & (np.abs(a) > degenerate_tol * np.abs(a).max(initial=0.0))
    flipped = valid & (a * total[labels] < 0)

    return labels, nc, nonorientable, total, flipped, a3, Vu, extent


def flipped_faces(V, F, UV, FUV=None, degenerate_tol=1e-12):
    """Faces whose UV image is flipped relative to their chart (as counted by `atlas_metrics`).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    UV : (k, 2) float64
    FUV : (m, 3) int64, optional

    Returns
    -------
    flipped : (m,) bool
    labels : (m,) int64
        Chart of each face (as `chart_labels`).
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    FUV = F if FUV is None else np.asarray(FUV, dtype=np.int64)
    labels, _, _, _, flipped, _, _, _ = _orientation(V, F, np.asarray(UV, dtype=np.float64), FUV, degenerate_tol)
    return flipped, labels


def atlas_metrics(V, F, UV, FUV=None, degenerate_tol=1e-12):
    """Chart-level metrics of a UV atlas, with all of :func:`distortion_metrics`, as a JSON-ready dict.

    Orientation, per chart: the chart's faces are oriented consistently over
    its UV edges, giving each face a parity ``p_f`` (+1 where it keeps its
    file winding relative to the chart's lowest face, -1 where it is
    reversed). The chart's reference orientation ``ref`` is the one of the two
    that agrees with the file winding on the larger total 3D area. The signed UV
    area of face f in that orientation is ``a_f = p_f * ref * A_uv(FUV[f])``
    (``A_uv`` positive counter-clockwise). A chart is *mirrored* if
    ``sum_chart a_f < 0`` (its texture shows mirrored on the surface); a face
    is *flipped* if ``a_f`` has the sign opposite to its chart's sum. Both hold
    whatever the consistency of the file's windings.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    UV : (k, 2) float64
    FUV : (m, 3) int64, optional
        Per-corner UV indices, same corner order as F (defaults to F).
    degenerate_tol : float
        Faces with 3D area or ``|a_f|`` at most this times the largest are
        neither flipped nor counted against (as in distortion_metrics).

    Returns
    -------
    dict
        ``charts`` (with any face of positive 3D area); ``mirrored_charts``; ``flipped`` (chart-relative, above);
        ``flipped_file_winding`` (distortion_metrics' count: negative UV area
        in the file's winding); ``nonorientable_charts`` (charts whose UV
        edges admit no consistent orientation; their parities are a
        best effort); ``seam_length`` (total 3D length of the edges whose
        incident faces give its endpoints different UV indices, each edge once;
        mesh boundary edges are not seams); ``seam_length_relative`` (over
        sqrt of the total 3D area); ``uv_in_unit_square`` (every used UV within
        1e-9 of [0, 1]^2); ``charts_with_self_overlap`` (charts whose own UV
        boundary self-intersects); and every other key of
        :func:`~uvtool.metrics.distortion.distortion_metrics`.
    """
    return _atlas_metrics(V, F, UV, FUV, degenerate_tol)[0]


def _atlas_metrics(V, F, UV, FUV=None, degenerate_tol=1e-12):
    """`atlas_metrics`, the chart of each face and the 3D face areas of the unit-size copy."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    UV = np.asarray(UV, dtype=np.float64)
    FUV = F if FUV is None else np.asarray(FUV, dtype=np.int64)
    out = distortion_metrics(V, F, UV, FUV, degenerate_tol=degenerate_tol)
    out["flipped_file_winding"] = out.pop("flipped")

    labels, nc, nonorientable, total, flipped, a3, Vu, extent = _orientation(V, F, UV, FUV, degenerate_tol)

    E, seam = _seam_edges(F, FUV)
    seam_unit = float(np.linalg.norm(Vu[E[seam, 0]] - Vu[E[seam, 1]], axis=1).sum())
    area = float(a3.sum())
    with np.errstate(over="ignore"):
        seam_len = finite_or_none(seam_unit * extent)
    used = UV[FUV.ravel()]
    # faces of zero 3D area carry no texture: a chart made only of them is not counted
    real = a3 > degenerate_tol * a3.max(initial=0.0)
    out.update(
        charts=int(len(np.unique(labels[real]))),
        mirrored_charts=int(np.sum(total < 0)),
        flipped=int(flipped.sum()),
        nonorientable_charts=int(nonorientable),
        seam_length=seam_len,
        seam_length_relative=float(seam_unit / np.sqrt(area)) if area > 0 else None,
        uv_in_unit_square=bool(used.size == 0 or (used.min() >= -1e-9 and used.max() <= 1 + 1e-9)),
        # one chart: its own crossings are the atlas's, counted above with the same weld
        charts_with_self_overlap=(int(out["boundary_self_intersections"] > 0) if nc == 1
                                  else _charts_with_self_overlap(UV, FUV, labels, nc)),
    )
    return out, labels, a3


def atlas_measures(V, F, UV, FUV, resolution, padding, groups=None):
    """`atlas_metrics`, the pixel report over faces of positive 3D area, and the chart of each face.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    UV : (k, 2) float64
    FUV : (m, 3) int64
    resolution, padding : int
        Pixel grid of `uvtool.raster.coverage.atlas_pixel_report`.
    groups : (m,) int64, optional
        Faces in separate atlases (ids ``0..g-1``), each with its own ``[0, 1]^2``: the pixel
        report is made per atlas.

    Returns
    -------
    metrics : dict
    pixel : dict
        ``overlapping_pixels``, ``utilization`` (with `groups`: their sum and mean, and
        ``groups``, a list of ``charts``, ``utilization``, ``overlapping_pixels`` per atlas).
    labels : (m,) int64
    """
    from ..raster.coverage import atlas_pixel_report

    metrics, labels, a3 = _atlas_metrics(V, F, UV, FUV)
    # 3D areas of the unit copy (any coordinate range); labels: as `chart_labels`
    good = a3 > 1e-12 * max(a3.max(initial=0.0), 1e-300)
    FUV = np.asarray(FUV, dtype=np.int64)
    if groups is None:
        return metrics, atlas_pixel_report(UV, FUV[good], labels[good], resolution, padding), labels
    per = []
    for g in range(int(groups.max()) + 1):
        sel = good & (groups == g)
        rep = atlas_pixel_report(UV, FUV[sel], labels[sel], resolution, padding)
        per.append({"charts": int(len(np.unique(labels[groups == g]))), "utilization": rep["utilization"],
                    "overlapping_pixels": rep["overlapping_pixels"]})
    pixel = {"overlapping_pixels": int(sum(p["overlapping_pixels"] for p in per)),
             "utilization": float(np.mean([p["utilization"] for p in per])), "groups": per}
    return metrics, pixel, labels
