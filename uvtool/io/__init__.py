"""All file input and output: meshes (OBJ by uvtool's own parser, the rest through trimesh),
images (OpenImageIO), reports and handle files; every write atomic. Imports nothing of uvtool
but `errors` and `registry`."""

from .atomic import atomic_path, atomic_write, check_output_path
from .formats import IMAGE_FORMATS, MESH_READERS, MESH_WRITERS
from .read import MeshData, read_mesh
from .write import write_json, write_lines, write_mesh, write_obj, write_ply, write_text

__all__ = [
    "IMAGE_FORMATS", "MESH_READERS", "MESH_WRITERS", "MeshData", "atomic_path", "atomic_write",
    "check_output_path", "read_mesh", "write_json", "write_lines", "write_mesh", "write_obj", "write_ply",
    "write_text",
]
