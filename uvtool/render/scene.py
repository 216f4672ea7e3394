"""3D renders of a mesh: checkerboard through its UVs, or faces coloured by a metric.

One view: frame a camera (`camera.frame`), rasterize (`raster.rasterize`), interpolate UVs
and normals perspective-correctly at every covered pixel centre, shade with a headlight
(Lambert, two-sided: ``ambient + (1 - ambient) |n . l|`` with ``l`` the direction towards the
camera, the same at every pixel). Anti-
aliasing renders ``aa x aa`` samples per pixel and box-filters them. Several views are tiled
into one image; a metric adds a colour bar (or a legend) on the right.
"""

import numpy as np

from ..errors import InputError
from ..geometry.measures import face_normals
from ..metrics.atlas import flipped_faces
from ..metrics.registry import FACE_METRICS
from ..raster.zbuffer import edge_setup, interpolate, rasterize
from .camera import GRID_VIEWS, frame, parse_view
from .colors import (
    CHECKER_DARK,
    CHECKER_LIGHT,
    FLIP_COLOR,
    NAN_COLOR,
    OK_COLOR,
    apply_colormap,
    categorical_colors,
)
from .draw import colorbar, downsample, draw_text, legend, tile


def vertex_normals(V, F):
    """Area-weighted vertex normals (n, 3), unit length (zero for unreferenced vertices).

    Vertices at the same position share their normal: files that split vertices along UV
    seams (glTF, PLY soups) shade smoothly across them.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    N = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])  # length = twice the area
    pos = _position_ids(V)
    out = np.stack([np.bincount(pos[F.ravel()], weights=np.repeat(N[:, d], 3), minlength=len(V))
                    for d in range(3)], axis=1)[pos]
    norm = np.linalg.norm(out, axis=1, keepdims=True)
    return np.divide(out, norm, out=np.zeros_like(out), where=norm > 0)


def _position_ids(V):
    """For each vertex, the lowest index of a vertex at exactly the same position."""
    if not len(V):
        return np.zeros(0, dtype=np.int64)
    order = np.lexsort((V[:, 2], V[:, 1], V[:, 0]))
    Vs = V[order]
    new = np.r_[True, np.any(Vs[1:] != Vs[:-1], axis=1)]
    group = np.cumsum(new) - 1
    rep = np.full(int(group[-1]) + 1, len(V), dtype=np.int64)
    np.minimum.at(rep, group, order)
    out = np.empty(len(V), dtype=np.int64)
    out[order] = rep[group]
    return out


def checker_colors(uv, squares):
    """Checkerboard colour at UV points (k, 2): light where floor(u n) + floor(v n) is even."""
    cell = np.floor(np.asarray(uv, dtype=np.float64) * squares).astype(np.int64)
    odd = ((cell[:, 0] + cell[:, 1]) & 1).astype(bool)
    return np.where(odd[:, None], CHECKER_DARK.astype(np.float32), CHECKER_LIGHT.astype(np.float32))


def sample_image(image, uv):
    """Bilinear samples of an image at UV points, clamped at its edges.

    Parameters
    ----------
    image : (h, w, c) float
        Row 0 at the top (``v = 1``), as image files store it.
    uv : (k, 2) float

    Returns
    -------
    (k, c) float32
    """
    h, w = image.shape[:2]
    x = np.clip(np.asarray(uv[:, 0], dtype=np.float64) * w - 0.5, 0, w - 1)
    y = np.clip((1.0 - np.asarray(uv[:, 1], dtype=np.float64)) * h - 0.5, 0, h - 1)
    x0, y0 = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    img = np.asarray(image, dtype=np.float32)
    top = img[y0, x0] * (1 - fx) + img[y0, x1] * fx
    bottom = img[y1, x0] * (1 - fx) + img[y1, x1] * fx
    return (top * (1 - fy) + bottom * fy).astype(np.float32)


def mapped_normals(values, normal_map):
    """Shading normals of a tangent-space normal map at interpolated frames (MikkTSpace's rule).

    Parameters
    ----------
    values : (k, 9) float
        Per pixel: UV (2), interpolated normal (3), interpolated tangent (3) and sign (1), as
        `render_view` interpolates them.
    normal_map : (h, w, 3) float in [0, 1]

    Returns
    -------
    (k, 3) float32
        ``normalize(x T + y B + z N)`` with ``x = 2 rgb - 1`` and ``B = sign cross(N, T)``.
    """
    uv, N, T, w = values[:, :2], values[:, 2:5], values[:, 5:8], values[:, 8:9]
    x = 2.0 * sample_image(normal_map, uv) - 1.0
    B = np.where(w >= 0, 1.0, -1.0).astype(np.float32) * np.cross(N, T)
    n = x[:, :1] * T + x[:, 1:2] * B + x[:, 2:3] * N
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)


def face_colors(metric, V, F, UV, FUV, value_range=None, orientation=None):
    """Face colours for a metric of `FACE_METRICS`, and what its colour bar or legend shows.

    Flipped faces (relative to their chart) take `FLIP_COLOR` whatever the metric.
    `orientation`: ``flipped_faces(V, F, UV, FUV)`` (flips and chart labels), when the
    caller has it; the flips and chart metrics are read off it.

    Returns
    -------
    colors : (m, 3) float64
    key : dict
        ``kind`` ("bar" or "legend"), and ``lo``, ``hi``, ``colormap``, ``label``,
        ``clipped_low``, ``clipped_high`` (bar) or ``entries`` (legend), ``flipped`` (count).
    """
    spec = FACE_METRICS[metric].load()
    F = np.asarray(F, dtype=np.int64)
    FUV = F if FUV is None else np.asarray(FUV, dtype=np.int64)
    flipped, labels = flipped_faces(V, F, UV, FUV) if orientation is None else orientation
    if metric == "chart":
        values = labels.astype(np.float64)
    elif metric != "flips":
        values = spec.compute(V, F, UV, FUV)
    nflip = int(flipped.sum())
    if metric == "flips":
        colors = np.where(flipped[:, None], FLIP_COLOR, OK_COLOR)
        key = {"kind": "legend", "entries": [(OK_COLOR, f"ok ({len(F) - nflip})"),
                                             (FLIP_COLOR, f"flipped ({nflip})")]}
    elif metric == "chart":
        colors = categorical_colors(labels)
        nch = int(values.max()) + 1 if len(values) else 0
        key = {"kind": "legend", "entries": [(colors[0] if len(colors) else NAN_COLOR, f"{nch} charts")]}
    else:
        lo, hi = spec.range(values) if value_range is None else (float(value_range[0]), float(value_range[1]))
        if not hi > lo:
            raise InputError(f"empty value range [{lo}, {hi}] for {metric}")
        colors = apply_colormap(values, lo, hi, spec.colormap)
        fin = values[np.isfinite(values)]
        key = {"kind": "bar", "lo": lo, "hi": hi, "colormap": spec.colormap, "label": spec.label,
               "clipped_low": bool(len(fin) and fin.min() < lo),
               "clipped_high": bool(len(fin) and fin.max() > hi)}
    if metric != "chart":
        colors[flipped] = FLIP_COLOR
        if nflip and key["kind"] == "bar":
            key["entries"] = [(FLIP_COLOR, f"flipped ({nflip})")]
    key["flipped"] = nflip
    return colors, key


def key_strip(key, height, width, background):
    """The colour bar or legend of `face_colors`' key, as an image (height, width, 3)."""
    if key["kind"] == "legend":
        return legend(height, width, key["entries"], background)
    bar_h = height if not key.get("entries") else int(height * 0.85)
    img = colorbar(bar_h, width, key["lo"], key["hi"], key["colormap"], key["label"],
                   key["clipped_low"], key["clipped_high"], background)
    if bar_h < height:
        img = np.concatenate([img, legend(height - bar_h, width, key["entries"], background)], axis=0)
    return img


def closed_orientation(V, F):
    """+1 or -1 if the mesh is closed and consistently oriented (normals out / in), else None.

    Closed and consistent: every directed edge appears once and its reverse once. The sign is
    that of the enclosed volume.
    """
    F = np.asarray(F, dtype=np.int64)
    if not len(F):
        return None
    n = int(F.max()) + 1
    a = F.ravel()
    b = F[:, [1, 2, 0]].ravel()
    # undirected edge key, doubled, plus 1 where the face runs it from its lower vertex: sorted,
    # a closed consistent surface gives exact pairs (2k, 2k + 1) of distinct edges
    s = np.sort((np.minimum(a, b) * n + np.maximum(a, b)) * 2 + (a < b))
    if len(s) % 2 or np.any(a == b):
        return None
    lo, hi = s[0::2], s[1::2]
    if np.any(lo & 1) or np.any(hi != lo + 1) or np.any(lo[1:] == lo[:-1]):
        return None
    V = np.asarray(V, dtype=np.float64)
    vol = np.einsum("fd,fd->f", V[F[:, 0]] - V.mean(axis=0), np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]))
    total = vol.sum()
    return None if total == 0 else (1 if total > 0 else -1)


def render_view(V, F, width, height, view, UV=None, FUV=None, colors=None, checker=16, up="y",
                ortho=False, fov=30.0, margin=0.05, background=(1.0, 1.0, 1.0), shading="smooth",
                ambient=0.25, cull=None, normals=None, texture=None, normal_map=None, corner_frames=None):
    """One view, no anti-aliasing: an image and the face seen at each pixel.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    width, height : int
    view : (azimuth, elevation) in degrees
    UV : (k, 2) float64, optional
        Texture coordinates, per corner through `FUV` (defaults to F). Needed unless `colors`.
    colors : (m, 3) float64, optional
        Face colours; when given, the checkerboard is not drawn.
    checker : float
        Checker squares per unit of texture coordinate.
    shading : {"smooth", "flat"}
        Interpolated vertex normals, or face normals.
    cull : {None, 1, -1}
        Skip the faces turned away from the camera (for a closed, consistently oriented
        mesh; -1 when its normals point inwards). See `closed_orientation`.
    normals : (n, 3) float, optional
        `vertex_normals(V, F)`, when the caller has them (several views of one mesh).
    texture : (h, w, 3) float, optional
        Base colour image sampled through the UVs instead of the checkerboard.
    normal_map : (h, w, 3) float, optional
        Tangent-space normal map (`uvtool bake`'s encoding) applied in the frames of
        `corner_frames`.
    corner_frames : (m, 3, 7) float, optional
        Per corner: the shading normal (3) and the MikkTSpace tangent and sign (4); needed
        with `normal_map` (and then used as the smooth normals too).

    Returns
    -------
    image : (height, width, 3) float64
    face : (height, width) int32
        Face id per pixel, -1 for background.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    cam = frame(V, width, height, view, up=up, ortho=ortho, fov=fov, margin=margin)
    P, key, q = cam.project(V)
    Fd = F
    if cull is not None:
        # a closed, consistently oriented surface: faces turned away are hidden anyway
        Nf = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
        to_eye = -cam.forward if ortho else cam.eye - V[F[:, 0]]
        Fd = np.where((cull * np.einsum("fd,fd->f", Nf, np.broadcast_to(to_eye, Nf.shape)) > 0)[:, None], F, 0)
    setup = edge_setup(P, Fd)
    face = rasterize(P, key, Fd, width, height, setup)
    parts = []
    if colors is None or normal_map is not None:
        FUV = F if FUV is None else np.asarray(FUV, dtype=np.int64)
        uv = np.asarray(UV, dtype=np.float32)
        parts.append(lambda ids: uv[FUV[ids]])
    if normal_map is not None:
        frames = np.asarray(corner_frames, dtype=np.float32)
        parts.append(lambda ids: frames[ids])
    elif shading != "flat":
        vn = (vertex_normals(V, F) if normals is None else normals).astype(np.float32)
        parts.append(lambda ids: vn[F[ids]])
    if parts:
        pix, vals = interpolate(face, setup, lambda ids: q[F[ids]],
                                lambda ids: np.concatenate([part(ids) for part in parts], axis=2))
    else:
        pix = np.flatnonzero(face.ravel() >= 0)
    f = face.ravel()[pix]
    if colors is not None:
        base = np.take(np.asarray(colors, dtype=np.float32), f, axis=0)
    elif texture is not None:
        base = sample_image(texture, vals[:, :2])[:, :3]
    else:
        base = checker_colors(vals[:, :2], checker)
    if normal_map is not None:
        n = mapped_normals(vals, normal_map)
    elif shading == "flat":
        n = np.take(face_normals(V, F).astype(np.float32), f, axis=0)
    else:
        n = vals[:, -3:]
    n /= np.maximum(np.sqrt(np.sum(n * n, axis=1, keepdims=True)), 1e-30)
    # a directional headlight along the view axis: a face facing the camera is lit fully
    lam = ambient + (1.0 - ambient) * np.abs(n @ (-cam.forward).astype(np.float32))
    img = np.tile(np.asarray(background, dtype=np.float32), (height * width, 1))
    img[pix] = base * lam[:, None]
    return img.reshape(height, width, 3), face


def _views(views):
    out = []
    for v in views or ("three-quarter",):
        if isinstance(v, str) and v.strip().lower() == "grid":
            out.extend((name, parse_view(name)) for name in GRID_VIEWS)
        elif isinstance(v, str):
            out.append((v, parse_view(v)))
        else:
            out.append((f"{v[0]:g},{v[1]:g}", (float(v[0]), float(v[1]))))
    return out


def render_mesh(V, F, UV=None, FUV=None, width=1024, height=1024, views=("three-quarter",),
                color_by=None, value_range=None, checker=16, up="y", ortho=False, fov=30.0,
                margin=0.05, background=(1.0, 1.0, 1.0), aa=2, shading="smooth", labels=None, texture=None,
                normal_map=None, corner_normals=None):
    """A finished render: one view or a grid of views, anti-aliased, with a colour bar for a metric.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    UV : (k, 2) float64, optional
        Needed for the checkerboard and for every metric.
    FUV : (m, 3) int64, optional
    width, height : int
        Size of the whole image in pixels.
    views : sequence of str or (azimuth, elevation)
        View names (`camera.VIEWS`, or "grid" for front, side, top, three-quarter) or angle
        pairs; several are tiled in a near-square grid, each with its name.
    color_by : str, optional
        A key of `FACE_METRICS`: faces coloured by it (flipped faces in `FLIP_COLOR`) and a
        colour bar or legend on the right.
    value_range : (lo, hi), optional
        Colour-bar range (default: the metric's).
    checker : float
        Squares per unit of texture coordinate.
    aa : int
        Samples per pixel along each axis (1: none).
    labels : bool, optional
        Caption each tile with its view (default: when there are several).
    texture : (h, w, 3) float, optional
        A base colour image through the UVs instead of the checkerboard.
    normal_map : (h, w, 3) float, optional
        A tangent-space normal map (`uvtool bake`), applied in the MikkTSpace frames of
        `corner_normals` and the UVs.
    corner_normals : (m, 3, 3) float, optional
        Shading normals per corner (default: `vertex_normals`): give the ones the map was baked
        with.

    Returns
    -------
    image : (height, width, 3) float64
    info : dict
        ``views`` (names), ``covered_pixels`` (pixels showing the mesh, at output resolution,
        over all tiles), and for a metric its key (range, clipping, flipped count).
    """
    if UV is None:
        raise InputError("the mesh has no texture coordinates (run `uvtool unwrap` first)")
    width, height, aa = int(width), int(height), int(aa)
    if width < 8 or height < 8 or width > 16384 or height > 16384:
        raise InputError(f"image size {width}x{height} out of range (8 to 16384 pixels a side)")
    if not 1 <= aa <= 8:
        raise InputError(f"anti-aliasing factor {aa} out of range (1 to 8)")
    if not (np.isfinite(checker) and checker > 0):
        raise InputError(f"checker squares must be positive, got {checker}")
    named = _views(views)
    bg = np.asarray(background, dtype=np.float64)
    colors = key = None
    if color_by is not None:
        colors, key = face_colors(color_by, V, F, UV, FUV, value_range)
    strip = max(64, width // 6) if key is not None else 0
    cols = int(np.ceil(np.sqrt(len(named))))
    rows = -(-len(named) // cols)
    tw, th = (width - strip) // cols, height // rows
    if tw < 8 or th < 8:
        raise InputError(f"image size {width}x{height} too small for {len(named)} views")
    tiles, covered = [], 0
    show = len(named) > 1 if labels is None else labels
    cull = closed_orientation(V, F)
    normals = vertex_normals(V, F) if shading != "flat" else None  # once for every view
    frames = None
    if normal_map is not None:
        from ..geometry.tangents import mikktspace

        FUV_ = F if FUV is None else FUV
        Nc = (vertex_normals(V, F)[F] if corner_normals is None
              else np.asarray(corner_normals, dtype=np.float64))
        frames = np.concatenate([Nc, mikktspace(V[F], Nc, np.asarray(UV)[FUV_])], axis=2)
    for name, view in named:
        img, face = render_view(V, F, tw * aa, th * aa, view, UV=UV, FUV=FUV, colors=colors,
                                checker=checker, up=up, ortho=ortho, fov=fov, margin=margin,
                                background=bg, shading=shading, cull=cull, normals=normals, texture=texture,
                                normal_map=normal_map, corner_frames=frames)
        img = downsample(img, aa)
        hit = (face >= 0)[:th * aa, :tw * aa].reshape(th, aa, tw, aa).any(axis=(1, 3))
        covered += int(np.count_nonzero(hit))
        if show:
            draw_text(img, name, (6, 4), max(10, th // 24), color=1.0 - np.round(bg))
        tiles.append(img)
    out = np.empty((height, width, 3))
    out[:] = bg
    grid = tile(tiles, cols)
    out[:grid.shape[0], :grid.shape[1]] = grid
    if key is not None:
        out[:, width - strip:] = key_strip(key, height, strip, bg)
    info = {"views": [n for n, _ in named], "covered_pixels": covered}
    if key is not None:
        info["color_by"] = color_by
        info.update({k: v for k, v in key.items() if k not in ("entries", "kind")})
    return out, info
