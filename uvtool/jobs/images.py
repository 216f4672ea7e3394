"""The image jobs on files: checker renders, checker textures, UV layouts and heatmaps.

Each reads a mesh with its UVs, calls `uvtool.render`, writes the image atomically through
`uvtool.io.image`, and returns a JSON-ready report.
"""

import numpy as np

from ..errors import InputError
from ..io import read_mesh
from ..io.image import check_image_path, write_image
from .report import Clock, check_outputs, finish, header, transactional


def _mesh_with_uv(path, asset=False):
    mesh = read_mesh(path, with_uv=True, asset=asset)
    if mesh.UV is None or mesh.FUV is None:
        raise InputError("the mesh has no texture coordinates (run `uvtool unwrap` first)", path)
    bad = ~np.isfinite(mesh.UV).all(axis=1)
    if bad.any():
        raise InputError(f"{int(bad.sum())} texture coordinates are not finite", path)
    return mesh


def _report(command, inp, out, info, clock, report, **options):
    rep = header(command, input=None if inp is None else str(inp), output=str(out), options=options, **info)
    return finish(rep, clock, report)


@transactional
def checker_render_file(inp, out, size=(1024, 1024), views=("three-quarter",), checker=16, color_by=None,
                        value_range=None, background=(1.0, 1.0, 1.0), aa=2, up="y", ortho=False, fov=30.0,
                        shading="smooth", texture=None, normal_map=None, report=None):
    """Render a mesh with UVs (checkerboard, a texture or a metric; optionally a tangent-space
    normal map in the mesh's MikkTSpace frames) to an image file; returns the report."""
    from ..render.scene import render_mesh

    clock = Clock()
    check_image_path(out)
    check_outputs(out, report, inputs=tuple(p for p in (inp, texture, normal_map) if p))
    notes = []
    mesh = _mesh_with_uv(inp, asset=normal_map is not None)
    corner_normals = None
    if normal_map is not None:
        from .bake import shading_normals

        corner_normals = shading_normals(mesh, notes, "the mesh")
    img, info = render_mesh(mesh.V, mesh.F, mesh.UV, mesh.FUV, width=size[0], height=size[1], views=views,
                            color_by=color_by, value_range=value_range, checker=checker, up=up, ortho=ortho,
                            fov=fov, background=background, aa=aa, shading=shading,
                            texture=None if texture is None else _image01(texture),
                            normal_map=None if normal_map is None else _image01(normal_map),
                            corner_normals=corner_normals)
    write_image(out, img)
    extra = {"texture": texture, "normal_map": normal_map, "notes": notes} if (texture or normal_map) else {}
    return _report("checker-render", inp, out, dict(info, **extra), clock, report, size=list(size), checker=checker,
                   aa=aa, up=up, ortho=ortho, fov=fov, shading=shading)


def _image01(path):
    """An image file as (h, w, 3) float in [0, 1] (grey images as three equal channels)."""
    from ..io.image import read_image

    img = read_image(path)
    scale = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(img.dtype, 1.0)
    img = img.astype(np.float32) / scale
    if img.shape[2] == 1:
        img = np.repeat(img, 3, axis=2)
    return img[..., :3]


@transactional
def checker_texture_file(out, size=(1024, 1024), checker=16, lines=False, report=None):
    """Write a checkerboard texture image; returns the report."""
    from ..render.layout import checker_texture

    clock = Clock()
    check_image_path(out)
    check_outputs(out, report)
    if not (8 <= size[0] <= 16384 and 8 <= size[1] <= 16384):
        raise InputError(f"image size {size[0]}x{size[1]} out of range (8 to 16384 pixels a side)")
    if not (np.isfinite(checker) and checker > 0):
        raise InputError(f"checker squares must be positive, got {checker}")
    write_image(out, checker_texture(size, checker, lines=lines))
    return _report("checker-texture", None, out, {}, clock, report, size=list(size), checker=checker, lines=lines)


def layout_arrays_to_file(out, V, F, UV, FUV, size=1024, background="checker", color_by="stretch", checker=16,
                          value_range=None, aa=2, wireframe=True):
    """Write the layout image of UV-mapped arrays; returns the layout's info dict."""
    from ..render.layout import layout_image

    img, info = layout_image(V, F, UV, FUV, size=size, background=background, color_by=color_by,
                             checker=checker, value_range=value_range, aa=aa, wireframe=wireframe)
    write_image(out, img)
    return info


@transactional
def layout_file(inp, out, size=1024, background="checker", color_by="stretch", checker=16, value_range=None,
                aa=2, wireframe=True, report=None):
    """Write the UV layout image of a mesh file; returns the report."""
    clock = Clock()
    check_image_path(out)
    check_outputs(out, report, inputs=(inp,))
    mesh = _mesh_with_uv(inp)
    info = layout_arrays_to_file(out, mesh.V, mesh.F, mesh.UV, mesh.FUV, size=size, background=background,
                                 color_by=color_by, checker=checker, value_range=value_range, aa=aa,
                                 wireframe=wireframe)
    return _report("layout", inp, out, info, clock, report, size=size, background=background, color_by=color_by,
                   checker=checker, aa=aa)
