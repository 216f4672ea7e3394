"""Combinatorial structure of triangle meshes: edges, boundaries, components, genus."""

from .edges import unique_edges, edge_face_counts, boundary_edges
from .boundary import boundary_loops, loops_from_edges
from .components import connected_components, euler_characteristic, genus, describe
from .orientation import orient_faces
from .disk import check_disk

__all__ = [
    "unique_edges", "edge_face_counts", "boundary_edges", "boundary_loops",
    "loops_from_edges",
    "connected_components", "euler_characteristic", "genus", "describe", "orient_faces", "check_disk",
]
