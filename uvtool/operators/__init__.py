"""Discrete differential operators on triangle meshes, as scipy.sparse matrices.

Conventions (the notes' conventions): the cotangent stiffness matrix ``S`` is
*positive* semi-definite (``S = G^T M_F G``), a weak (integrated) operator; the
pointwise Laplace-Beltrami operator is ``-M^-1 S``.
"""

from .cotangent import cotangent_weights, cotangent_stiffness
from .mass import mass_matrix, face_mass_matrix
from .gradient import gradient, divergence
from .uniform import uniform_laplacian

__all__ = [
    "cotangent_weights", "cotangent_stiffness", "mass_matrix", "face_mass_matrix",
    "gradient", "divergence", "uniform_laplacian",
]
