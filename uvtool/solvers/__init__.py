"""Sparse linear solvers: factor once, solve many; constraints by elimination, penalty or KKT."""

from .cholesky import SPDSolver, LUSolver, TripletPattern
from .constrained import FixedSolver, solve_fixed, soft_constraint_system, KKTSolver

__all__ = ["SPDSolver", "LUSolver", "TripletPattern", "FixedSolver", "solve_fixed", "soft_constraint_system", "KKTSolver"]
