"""Sparse linear solvers: factor once, solve many; constraints by elimination or penalty."""

from .backends import CholeskyBackend, Cholespy, CvxoptCholmod, QDLDL, RealEmbedding, SuperLU, choose_backend
from .cholesky import LUSolver, SPDSolver
from .pattern import TripletPattern
from .constrained import FixedSolver, soft_constraint_system

__all__ = ["SPDSolver", "LUSolver", "TripletPattern", "FixedSolver", "soft_constraint_system",
           "CholeskyBackend", "CvxoptCholmod", "Cholespy", "QDLDL", "SuperLU", "RealEmbedding", "choose_backend"]
