"""The `unwrap` job: read, repair, lay out (disk, atlas or xatlas), map back to the file's
faces, check, write, report.

A strategy (`disk_layout`, `atlas_layout`, `xatlas_layout`) returns a `Layout` of the
cleaned mesh; `uvtool.topology.repair.restore_faces` maps it back to the file's faces; the
checks and the writes are the same for all three.
"""

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, ProcessingError, TexelDensityError, TopologyError
from ..io import read_mesh, write_lines
from ..io.formats import extension
from ..io.image import check_image_path
from ..metrics.atlas import atlas_measures
from ..param import METHODS
from ..param.fit import fit_unit_square, orient_positive
from ..processes import release_memory
from ..topology import check_disk
from ..topology.repair import CleanMesh, clean_mesh, normalize_positions, restore_faces
from .outputs import write_mesh_output
from .report import Clock, check_outputs, file_header, finish, header, jsonable, transactional


@dataclass
class Layout:
    """UVs of a cleaned mesh, as a strategy returns them.

    Attributes
    ----------
    mode : str
        "disk", "atlas" or "xatlas".
    method : str
        The flattener that ran.
    F : (m, 3) int64
        The clean faces (some with two corners swapped where their winding was repaired).
    UV : (k, 2) float64
        In [0, 1]^2.
    FUV : (m, 3) int64
        Texture-coordinate index of each corner of `F`.
    reoriented : (m,) bool
    per_vertex : bool
        One UV per vertex, no seams (a disk).
    scale : float or None
        UV length per unit of the normalized mesh's length (None: unknown).
    topology, method_info : dict
    repairs : list of dict
        Repairs the strategy made (beyond `clean_mesh`'s).
    """

    mode: str
    method: str
    F: np.ndarray
    UV: np.ndarray
    FUV: np.ndarray
    reoriented: np.ndarray
    per_vertex: bool = False
    scale: float = None
    topology: dict = None
    method_info: dict = field(default_factory=dict)
    repairs: list = field(default_factory=list)


def unwrap_arrays(V, F, method="slim", options=None, path=None, disk=None):
    """Flatten a single-disk mesh with a registered method, fitted into [0, 1]^2.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        A clean mesh (no unreferenced vertices, no degenerate faces).
    method : str
        A name in `uvtool.param.METHODS`.
    options : dict, optional
        The method's options (declared in its registry entry: ``boundary``, ``iterations``).
    disk : tuple, optional
        ``check_disk(F)``'s result when the caller already has it.

    Returns
    -------
    UV : (n, 2) float64
        In [0, 1]^2.
    info : dict
        ``F`` (consistently oriented faces), ``topology``, ``scale``, ``offset``,
        ``mirrored``, ``method_info``.
    """
    entry = METHODS[method]
    opts = dict(options or {})
    METHODS.check_options(method, opts)
    F2, topo = check_disk(F, path) if disk is None else disk
    method_info = {}
    if "info" in entry.options:
        opts["info"] = method_info
    try:
        UV = entry(V, F2, **opts)
    except ProcessingError as exc:
        exc.path = exc.path or (None if path is None else str(path))
        raise
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise ProcessingError(f"{method} failed: {exc}", path) from None
    if not np.all(np.isfinite(UV)):
        raise ProcessingError(f"{method} produced non-finite coordinates (degenerate mesh?)", path)
    UV, mirrored = orient_positive(UV, F2)
    UV, scale, offset = fit_unit_square(UV)
    return UV, {"F": F2, "topology": topo, "scale": scale, "offset": offset,
                "mirrored": mirrored, "method_info": method_info}


def disk_layout(clean, disk, method, options, resolution, padding, texels_per_unit, path=None):
    """One chart for a disk, packed like an atlas; None (and why) if it fails the atlas checks.

    Returns
    -------
    layout : Layout or None
    problem : str or None
    """
    from ..atlas import pack_single_chart, single_chart_problem

    UVd, info = unwrap_arrays(clean.V, clean.F, method, options, path=path, disk=disk)
    # (the fit into the unit square is a similarity: a boundary checked before it stays simple)
    problem = single_chart_problem(UVd, info["F"], simple_boundary=bool(info["method_info"].get("injective")))
    if problem is not None:
        return None, problem
    topo = dict(info["topology"])
    flipped = topo.pop("reoriented_faces")
    Fc = info["F"]
    UV, pk = pack_single_chart(clean.V, Fc, UVd, resolution=resolution, padding=padding,
                               texels_per_unit=texels_per_unit)
    reor = np.zeros(len(Fc), dtype=bool)
    reor[flipped] = True
    return Layout("disk", method, Fc, UV, Fc, reor, per_vertex=True,
                  scale=float(pk["texels_per_unit"]) / resolution, topology=topo,
                  method_info=dict(info["method_info"], pack=jsonable(pk))), None


def atlas_layout(clean, method, options, max_stretch, max_charts, resolution, padding, texels_per_unit,
                 clock=None, progress=None, hard_angle=None, groups=None):
    """Segment, flatten each chart with `method` and pack (`uvtool.atlas.build_atlas`)."""
    from ..atlas import CHART_OPTIONS, HARD_ANGLE, build_atlas

    METHODS.check_options(method, options)
    opts = dict(CHART_OPTIONS.get(method, {}), **options)
    at = build_atlas(clean.V, clean.F, method=method, max_stretch=max_stretch, max_charts=max_charts,
                     resolution=resolution, padding=padding, texels_per_unit=texels_per_unit,
                     flatten_options=opts, clock=clock, progress=progress, groups=groups,
                     hard_angle=HARD_ANGLE if hard_angle is None else hard_angle)
    pieces = at.segmentation.pieces
    topo = {"pieces": int(pieces.labels.max() + 1) if len(pieces.labels) else 0,
            "nonmanifold_edges_cut": pieces.nonmanifold_edges, "vertices_split": pieces.split_vertices}
    repairs = []
    if pieces.nonmanifold_edges or pieces.split_vertices:
        repairs.append({"repair": "split_nonmanifold", "count": int(pieces.split_vertices), "first_ids": [],
                        "detail": f"cut {pieces.nonmanifold_edges} non-manifold edges and split "
                                  f"{pieces.split_vertices} pinch or non-manifold vertices (topology only; "
                                  "the v list is unchanged)"})
    return Layout("atlas", method, at.F, at.UV, at.FUV, at.reoriented,
                  scale=float(at.pack_info.get("texels_per_unit", 0.0)) / resolution, topology=topo,
                  method_info={"splits": at.segmentation.stats["splits"], "pack": jsonable(at.pack_info)},
                  repairs=repairs)


def xatlas_layout(mesh, resolution, padding, timeout, path=None):
    """The xatlas baseline (in a subprocess) on the file's own faces.

    Returns
    -------
    layout : Layout
        Over the file's mesh as it is (``identity_clean(mesh)``).
    clean : CleanMesh
    """
    from ..baselines.xatlas import run_xatlas

    res = run_xatlas(mesh.V, mesh.F, resolution=resolution, padding=padding, timeout=timeout, path=path)
    F = np.asarray(mesh.F, dtype=np.int64)
    info = {k: v for k, v in res.items() if k not in ("UV", "FUV", "vmapping")}
    ident = CleanMesh(V=mesh.V, F=F, vertex_ids=np.arange(len(mesh.V)), face_ids=np.arange(len(F)),
                      duplicate_face_ids=np.zeros(0, dtype=np.int64))
    return Layout("xatlas", "xatlas", F, res["UV"], res["FUV"], np.zeros(len(F), dtype=bool),
                  method_info=info), ident


@transactional
def unwrap_file(inp, out, method=None, options=None, report=None, atlas=False, max_stretch=None,
                hard_angle=None, max_charts=None, resolution=2048, padding=4, texels_per_unit=None, uv_channel=0,
                checker=False, chart_ids=None,
                progress=None, xatlas_timeout=600, layout=None, heatmap=None, image_size=1024):
    """Run the whole unwrap job on files; returns the report dict.

    A single disk is flattened as one chart (`disk_layout`) unless ``atlas``; anything else
    (closed, several components, holes, non-manifold), and a disk whose single chart fails
    the checks, goes through the atlas pipeline (`atlas_layout`). ``method="xatlas"`` runs the
    xatlas baseline instead. The output mesh keeps the input's vertex list exactly (order,
    count, values); UVs go to ``vt`` and ``f v/vt`` (an OBJ from an OBJ keeps the rest of the
    file: normals as ``f v/vt/vn``, materials, groups, polygons, comments:
    `uvtool.io.obj_asset`). Nothing is written unless everything
    succeeded; each file is written atomically.

    Parameters
    ----------
    inp, out : path
    method : str, optional
        A name in `uvtool.param.METHODS` (default: ``METHODS.default`` for a disk,
        `uvtool.atlas.CHART_METHOD` per atlas chart) or "xatlas".
    options : dict, optional
        The method's options (``boundary``, ``iterations``); one it does not take is an error.
    uv_channel, checker
        A glTF input written as GLB: the texture coordinate set of the atlas, and whether the
        unwrapped primitives get a checker material (`write_mesh_output`).
    report, chart_ids, layout, heatmap : path, optional
        Also write the JSON report, the chart id of every output face, and images of the UV
        layout over the checker and over the per-face L2 stretch (``image_size`` pixels a side).
    atlas, max_stretch, hard_angle, max_charts, resolution, padding, texels_per_unit
        Atlas settings (`uvtool.atlas.build_atlas`); ``texels_per_unit`` is per unit of the
        file's length.
    """
    from ..atlas import CHART_METHOD, HARD_ANGLE, MAX_STRETCH
    from ..atlas.coarse import COARSE_ABOVE
    from ..atlas.pipeline import MIN_STRETCH_SPLIT

    options = dict(options or {})
    for target in (layout, heatmap):
        if target is not None:
            check_image_path(target)
    check_outputs(out, report, chart_ids, layout, heatmap, inputs=(inp,))
    if uv_channel and (extension(inp) not in (".glb", ".gltf") or extension(out) != ".glb"):
        raise InputError(f"--uv-channel {uv_channel} needs a glTF input and a .glb output", out)
    max_stretch = MAX_STRETCH if max_stretch is None else float(max_stretch)
    hard_angle = HARD_ANGLE if hard_angle is None else float(hard_angle)
    clock = Clock()
    # (an OBJ's asset also for other outputs: its materials are chart borders)
    mesh = read_mesh(inp, asset=True)
    clock.lap("read")
    # compute on a centred, unit-size copy: robust for any coordinate range
    Vn, _, extent = normalize_positions(mesh.V, inp)
    clean = clean_mesh(Vn, mesh.F)
    if len(clean.F) == 0:
        raise InputError("no usable faces (all are degenerate or duplicates)", inp)
    clock.lap("repair")
    repairs = list(mesh.notes) + list(clean.repairs)
    notes = []
    tpu = None if texels_per_unit is None else float(texels_per_unit) * extent
    lay, laid_out = None, clean
    try:
        if method == "xatlas":
            if options:
                raise InputError(f"xatlas does not take {', '.join(sorted(options))}")
            lay, laid_out = xatlas_layout(mesh, resolution, padding, xatlas_timeout, path=str(inp))
        elif not atlas:
            try:
                disk = check_disk(clean.F, inp)
            except TopologyError as exc:
                notes.append(f"atlas mode: {exc.message}")
            else:
                dm = method or METHODS.default
                lay, problem = disk_layout(clean, disk, dm, options, resolution, padding, tpu, path=inp)
                if problem is not None:
                    notes.append(f"single-chart {dm} flattening failed its checks ({problem}); atlas mode")
        if lay is None and method is not None and METHODS[method].kind == "fixed-boundary":
            # each chart's boundary pinned to a circle misses the stretch bound on every chart
            # but tiny ones (thousands of charts): the atlas flattens with its own method
            notes.append(f"atlas charts flattened by {CHART_METHOD}, not {method}: a fixed convex boundary per "
                         "chart cannot meet the stretch bound")
            method = CHART_METHOD
            options = {k: v for k, v in options.items() if k in METHODS[CHART_METHOD].options}
        if lay is None:
            lay = atlas_layout(clean, method or CHART_METHOD, options, max_stretch, max_charts, resolution, padding,
                               tpu, clock=clock, progress=progress, hard_angle=hard_angle,
                               groups=_material_groups(mesh, clean))
            kept = lay.method_info["splits"].get("stretch_kept", 0)
            if kept:
                notes.append(f"{kept} charts of fewer than {MIN_STRETCH_SPLIT} faces on pieces of more than "
                             f"{COARSE_ABOVE} faces kept above --max-stretch {max_stretch:g} (rough or noisy "
                             "patches: splitting them further adds seams, not accuracy)")
    except TexelDensityError as exc:  # restated in the file's units (the packer's are the unit-size copy's)
        more = "" if exc.largest is None else f"; at most about {exc.largest / extent:.4g} fit"
        raise ProcessingError(f"charts do not fit into a {resolution}x{resolution} atlas at {texels_per_unit:g} "
                              f"texels per unit (padding {padding}): {exc.reason}{more}: lower --texels-per-unit "
                              "or raise --resolution", inp) from None
    clock.lap("parameterize")
    repairs += lay.repairs
    if lay.reoriented.any():
        ids = laid_out.face_ids[np.flatnonzero(lay.reoriented)]
        repairs.append({"repair": "reoriented_faces", "count": int(len(ids)), "first_ids": ids[:10].tolist(),
                        "detail": "faces whose winding disagreed with their neighbours"})
    F_all, UV, FUV = restore_faces(len(mesh.V), mesh.F, laid_out, lay.F, lay.UV, lay.FUV, per_vertex=lay.per_vertex)
    release_memory()  # the layout's freed temporaries, before the metrics' and the writer's peaks
    metrics, pixel, labels = atlas_measures(mesh.V, F_all, UV, FUV, resolution, padding)
    clock.lap("metrics")
    guarantees = {"flipped": metrics["flipped"], "mirrored_charts": metrics["mirrored_charts"],
                  "overlapping_pixels": pixel["overlapping_pixels"],
                  "charts_with_self_overlap": metrics["charts_with_self_overlap"],
                  "uv_in_unit_square": metrics["uv_in_unit_square"]}
    if lay.mode != "xatlas":
        broken = [k for k, v in guarantees.items() if v is False or (v is not True and v != 0)]
        if broken:
            raise ProcessingError("internal check failed: " + ", ".join(f"{k}={guarantees[k]}" for k in broken), inp)
    notes += write_mesh_output(out, mesh.V, F_all, UV, FUV, header=file_header(f"unwrap --method {lay.method}", source=inp),
                               asset=mesh.asset, dropped_faces=laid_out.duplicate_face_ids, uv_channel=uv_channel,
                               checker=checker)
    if chart_ids is not None:
        write_lines(chart_ids, (np.zeros(len(F_all), dtype=np.int64) if lay.mode == "disk" else labels).tolist())
    clock.lap("write")
    images = {}
    for target, background in ((layout, "checker"), (heatmap, "heatmap")):
        if target is not None:
            from .images import layout_arrays_to_file

            info = layout_arrays_to_file(target, mesh.V, F_all, UV, FUV, size=image_size, background=background)
            images["layout" if background == "checker" else "heatmap"] = dict(info, path=str(target))
    if images:
        clock.lap("images")
    scale = None if lay.scale is None else lay.scale / extent
    rep = header(
        "unwrap", input=str(inp), output=str(out), mode=lay.mode, method=lay.method,
        options={"boundary": options.get("boundary", "circle"), "iterations": options.get("iterations"),
                 "atlas": bool(atlas), "max_stretch": max_stretch, "hard_angle": hard_angle,
                 "max_charts": max_charts,
                 "resolution": resolution, "padding": padding, "texels_per_unit": texels_per_unit,
                 "uv_channel": uv_channel},
        mesh={"vertices": int(len(mesh.V)), "faces": int(len(mesh.F)),
              "used_vertices": int(len(clean.V)), "used_faces": int(len(clean.F))},
        repairs=repairs, notes=notes, topology=jsonable(lay.topology),
        # UV length per unit of the file's length (xatlas: unknown), and in pixels
        uv={"scale": scale, "texels_per_unit": None if scale is None else scale * resolution},
        charts=metrics["charts"], utilization=pixel["utilization"], guarantees=guarantees,
        metrics=dict(metrics, overlapping_pixels=pixel["overlapping_pixels"], utilization=pixel["utilization"]),
        method_info=jsonable(lay.method_info), images=jsonable(images))
    return finish(rep, clock, report)


def _material_groups(mesh, clean):
    """The material of each face of `clean` when the file names two or more (OBJ ``usemtl``,
    read with the asset), else None: an atlas puts material borders on seams."""
    if mesh.asset is None:
        return None
    ids, names = mesh.asset.face_materials()
    return ids[clean.face_ids] if len(names) > 1 else None
