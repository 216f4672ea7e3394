"""All file input and output: meshes through trimesh, atomic writes, validation and repair."""

from .read import MeshData, read_mesh, MESH_FORMATS
from .repair import clean_mesh, CleanMesh, normalize_positions
from .write import write_obj, write_ply, write_mesh, write_json, write_lines, atomic_write, check_output_path

__all__ = [
    "MeshData", "read_mesh", "MESH_FORMATS", "clean_mesh", "CleanMesh", "normalize_positions",
    "write_obj", "write_ply", "write_mesh", "write_json", "write_lines", "atomic_write", "check_output_path",
]
