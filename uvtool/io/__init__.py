"""All file input and output: meshes (OBJ and glTF by uvtool's own parsers, the rest through trimesh),
images (OpenImageIO), reports and handle files; every write atomic. Imports nothing of uvtool
but `errors` and `registry`.

The names below are loaded on first use, so that reading the format table (the CLI's
``--help``) does not import numpy.
"""

import importlib

_EXPORTS = {
    "IMAGE_FORMATS": "formats", "MESH_READERS": "formats", "MESH_WRITERS": "formats",
    "atomic_path": "atomic", "atomic_write": "atomic", "check_output_path": "atomic",
    "output_transaction": "atomic",
    "MeshData": "read", "read_mesh": "read",
    "ObjAsset": "obj_asset", "read_obj_asset": "obj", "write_obj_asset": "obj_asset",
    "GltfAsset": "gltf", "read_gltf_asset": "gltf", "write_gltf_asset": "gltf",
    "write_json": "write", "write_lines": "write", "write_mesh": "write", "write_obj": "write",
    "write_ply": "write", "write_text": "write",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
