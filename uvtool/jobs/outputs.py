"""Writing a job's mesh outputs: the file's format from its extension, and for formats that
embed an image (GLB) the checker texture, so that the UVs show in any viewer. An OBJ read with
its asset (`read_mesh(..., asset=True)`) is written back as that asset when the output is an
OBJ too (`uvtool.io.obj_asset`: normals, materials, groups, polygons and comments kept)."""

import numpy as np

from ..io import MESH_WRITERS, write_mesh
from ..io.formats import extension

#: checker texture of embedded-image formats: pixels a side, squares per side
TEXTURE_SIZE, TEXTURE_SQUARES = 1024, 16


def keeps_asset(path):
    """Whether an output at `path` is written through the asset of an OBJ input (an OBJ is)."""
    return extension(path) == ".obj"


def write_mesh_output(path, V, F, UV=None, FUV=None, header=None, asset=None, dropped_faces=None):
    """`uvtool.io.write_mesh`, with a checker texture for formats that embed one.

    Parameters
    ----------
    asset : uvtool.io.obj_asset.ObjAsset, optional
        The input's OBJ asset: an OBJ output keeps it (`uvtool.io.obj_asset.write_obj_asset`);
        `F` must then be the asset's triangles, in order, but for `dropped_faces`.
    dropped_faces : (d,) int64, optional
        Asset triangles not in `F` (duplicates the repair left out).

    Returns
    -------
    notes : list of str
        What the asset writer could not keep as it was (empty for other writers).
    """
    if asset is not None and keeps_asset(path):
        from ..io.obj_asset import write_obj_asset

        ids = None
        if dropped_faces is not None and len(dropped_faces):
            ids = np.delete(np.arange(len(asset.face_polygon)), np.asarray(dropped_faces, dtype=np.int64))
        return write_obj_asset(path, V, F, UV, FUV, asset, face_ids=ids, header=header)
    texture = None
    ext = extension(path)
    if UV is not None and ext in MESH_WRITERS and "texture" in MESH_WRITERS[ext].options:
        from ..render.layout import checker_image

        texture = checker_image(TEXTURE_SIZE, TEXTURE_SQUARES)
    write_mesh(path, V, F, UV, FUV, header=header, texture=texture)
    return []
