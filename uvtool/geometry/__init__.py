"""Per-face maps between a surface and the plane: local gradients, Jacobians, 2x2 SVDs.

Shared by the metrics, the nonlinear parameterizations (ARAP, SLIM) and later the
heatmaps, so that all of them measure a map the same way.
"""

from .jacobian import (local_gradients, jacobians, svd_2x2, singular_values_2x2,
                       closest_rotations, assemble_scalar_stiffness)

__all__ = ["local_gradients", "jacobians", "svd_2x2", "singular_values_2x2", "closest_rotations",
           "assemble_scalar_stiffness"]
