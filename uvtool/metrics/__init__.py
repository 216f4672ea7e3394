"""Distortion metrics of a UV map, from the per-face singular values of its Jacobian."""

from .distortion import face_singular_values, distortion_metrics, boundary_self_intersections

__all__ = ["face_singular_values", "distortion_metrics", "boundary_self_intersections"]
