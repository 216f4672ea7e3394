"""Writing a job's mesh outputs: the file's format from its extension, and for formats that
embed an image (GLB) the checker texture, so that the UVs show in any viewer."""

from ..io import MESH_WRITERS, write_mesh
from ..io.formats import extension

#: checker texture of embedded-image formats: pixels a side, squares per side
TEXTURE_SIZE, TEXTURE_SQUARES = 1024, 16


def write_mesh_output(path, V, F, UV=None, FUV=None, header=None):
    """`uvtool.io.write_mesh`, with a checker texture for formats that embed one."""
    texture = None
    ext = extension(path)
    if UV is not None and ext in MESH_WRITERS and "texture" in MESH_WRITERS[ext].options:
        from ..render.layout import checker_image

        texture = checker_image(TEXTURE_SIZE, TEXTURE_SQUARES)
    write_mesh(path, V, F, UV, FUV, header=header, texture=texture)
