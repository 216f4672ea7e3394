"""The table of file formats: which extensions uvtool reads and writes, and with what.

Readers: OBJ, OFF and glTF by uvtool's own parsers (`uvtool.io.obj`, `uvtool.io.off`, `uvtool.io.gltf`), the rest
through trimesh (its file type name). Mesh writers are a registry keyed by extension
(`uvtool.registry`); images go through OpenImageIO, 8-bit or float by extension.
"""

from ..registry import Entry, Registry

#: extension -> trimesh file type of every mesh format uvtool reads
MESH_READERS = {".obj": "obj", ".ply": "ply", ".off": "off", ".stl": "stl", ".glb": "glb", ".gltf": "gltf"}

#: extension -> writer ``f(path, V, F, UV=None, FUV=None, **options)``
MESH_WRITERS = Registry("mesh output format", [
    Entry(".obj", "uvtool.io.write:write_obj", "Wavefront OBJ: v as read, vt, f v/vt (from an OBJ: the rest of the file kept)", ("header",)),
    Entry(".ply", "uvtool.io.write:write_ply", "binary PLY: s, t per vertex (split at seams)"),
    Entry(".glb", "uvtool.io.glb:write_glb", "binary glTF 2.0 (from a glTF: its whole scene; else with an embedded "
                                             "texture)", ("texture",)),
])

#: extension -> 8-bit (True) or float (False) image
IMAGE_FORMATS = {".png": True, ".jpg": True, ".jpeg": True, ".tif": True, ".tiff": True, ".exr": False}


def extension(path):
    """The lower-case extension of `path` ("" if none)."""
    import os

    return os.path.splitext(os.fspath(path))[1].lower()
