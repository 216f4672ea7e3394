"""Handle-based deformation methods. Each factors once, then solves for any handle targets.

A method is a class with ``__init__(self, V, F, ids, weight=None, **options)`` (rest
positions, faces, constrained vertex ids, soft-constraint weight or None for hard
constraints) and ``solve(self, targets, init=None, fraction=1.0) -> (V, info)`` (targets: (c, 3)
positions of ``ids``; init: a starting shape for the nonlinear methods, e.g. the previous
step). Registered in `uvtool.deform.registry`. Notation of the notes: S the cotangent
stiffness matrix (positive semi-definite, ``S_ij = -(cot a + cot b) / 2``), M the lumped mass
matrix, G the per-face gradient; the displacement is ``u = x - x_rest``.

* `Laplacian`: membrane energy ``u^T S u``: ``S u = 0`` with ``u = a`` on the constraints.
* `BiLaplacian`: the notes' quadratic program, thin-plate energy ``u^T S M^-1 S u``; hard
  constraints by elimination, or soft ``(S M^-1 S + lambda A^T A) u = lambda A^T a``.
* `GradientEditing`: each handle's rotation and stretch, propagated over the surface by a
  harmonic field (1 on the handle, 0 on the fixed region and the other handles), applied
  to the rest gradients face by face, then the Poisson solve ``S x = G^T M g`` with the
  constraints.
* `Arap`: as-rigid-as-possible surface modeling (Sorkine and Alexa 2007), cotangent-
  weighted spokes; local step: per vertex the rotation closest to the covariance of its
  edges; global step: ``S x = b`` with the constraints, one factorization for all iterations.
* `Shells`: the discrete shell energy of the notes (Grinspun et al. 2003), flexural plus
  membrane terms towards the rest shape's lengths, dihedral angles and areas, minimized by
  Gauss-Newton with a line search under the constraints (hard: eliminated), from the ARAP
  solution.
"""

import numpy as np
import scipy.sparse as sp

from ..energies.shell import ShellTargets, minimize_shell, shell_quantities, shell_topology
from ..errors import ProcessingError
from ..geometry.rotations import polar, rotation_exp, rotation_log
from ..operators.cotangent import cotangent_stiffness
from ..operators.geometry import doublearea
from ..operators.gradient import gradient
from ..operators.mass import mass_matrix
from ..solvers import FixedSolver, SPDSolver


def _factor(Q, ids, weight):
    """Minimizer of 1/2 u^T Q u with u[ids] = a (hard) or + weight/2 |u[ids] - a|^2 (soft)."""
    try:
        if weight is None:
            return FixedSolver(Q, ids)
        n = Q.shape[0]
        A = sp.csr_matrix((np.ones(len(ids)), (np.arange(len(ids)), ids)), shape=(len(ids), n))
        return SPDSolver((Q + weight * (A.T @ A)).tocsr())
    except Exception as exc:
        raise ProcessingError(f"the system could not be factored ({exc}); is every part of the mesh "
                              "constrained somewhere?") from None


def _solve(factor, ids, values, weight, n, c=None):
    values = np.asarray(values, dtype=np.float64)
    if weight is None:
        return factor.solve(values, c)
    rhs = np.zeros((n, values.shape[1]))
    rhs[ids] = weight * values
    if c is not None:
        rhs -= c
    return factor.solve(rhs)


class _Quadratic:
    """A quadratic energy of the displacement, factored once."""

    def __init__(self, V, F, ids, weight=None, **options):
        self.V = np.asarray(V, dtype=np.float64)
        self.F = np.asarray(F, dtype=np.int64)
        self.ids, self.weight = np.asarray(ids, dtype=np.int64), weight
        self.factor = _factor(self.matrix(), self.ids, weight)

    def solve(self, targets, init=None, fraction=1.0):
        u = _solve(self.factor, self.ids, np.asarray(targets) - self.V[self.ids], self.weight, len(self.V))
        return self.V + u, {}


class Laplacian(_Quadratic):
    """Membrane (harmonic) deformation: minimizes u^T S u."""

    def matrix(self):
        return cotangent_stiffness(self.V, self.F, len(self.V))


class BiLaplacian(_Quadratic):
    """Thin-plate deformation: minimizes u^T S M^-1 S u."""

    def matrix(self):
        S = cotangent_stiffness(self.V, self.F, len(self.V))
        m = mass_matrix(self.V, self.F, "lumped", len(self.V)).diagonal()
        # unreferenced vertices have no mass: they take no part (held by a unit diagonal)
        inv = np.divide(1.0, m, out=np.zeros_like(m), where=m > 0)
        K = (S @ sp.diags(inv) @ S).tocsr()
        return K + sp.diags((m <= 0).astype(np.float64))


class GradientEditing:
    """Handle transforms propagated by harmonic fields, then Poisson reconstruction."""

    def __init__(self, V, F, ids, weight=None, handles=None, factor=None, **options):
        self.V = np.asarray(V, dtype=np.float64)
        self.F = np.asarray(F, dtype=np.int64)
        self.ids, self.weight = np.asarray(ids, dtype=np.int64), weight
        n = len(self.V)
        # `factor`: the same constrained S already factored (ARAP shares its own)
        self.factor = _factor(cotangent_stiffness(self.V, self.F, n), self.ids, weight) if factor is None else factor
        self.G = gradient(self.V, self.F, n)
        area = 0.5 * doublearea(self.V, self.F)
        self.GtM = (self.G.T @ sp.diags(np.tile(area, 3))).tocsr()
        # one harmonic field per handle group: 1 on it, 0 on every other constrained vertex
        self.groups = handles.groups if handles is not None else []
        pos = {int(v): k for k, v in enumerate(self.ids)}
        self.fields = []
        for g, _ in self.groups:
            val = np.zeros((len(self.ids), 1))
            val[[pos[int(v)] for v in g]] = 1.0
            h = _solve(self.factor, self.ids, val, weight, n)[:, 0]
            self.fields.append(np.clip(h[self.F].mean(axis=1), 0.0, 1.0))

    def solve(self, targets, init=None, fraction=1.0):
        from .handles import transform_at

        m = len(self.F)
        logR = np.zeros((m, 3))
        Sd = np.zeros((m, 3, 3))
        for (g, ops), h in zip(self.groups, self.fields):
            M = transform_at(ops, fraction)
            R, S = polar(M[None, :3, :3])
            w = rotation_log(R)[0]
            if any(op[0] == "rotate" for op in ops) and len(ops) == 1:
                w = ops[0][1] * ops[0][2] * fraction  # keep turns past 180 degrees
            logR += h[:, None] * w
            Sd += h[:, None, None] * (S[0] - np.eye(3))
        H = rotation_exp(logR) @ (np.eye(3) + Sd)
        g = H.transpose(2, 0, 1).reshape(3 * m, 3)
        x = _solve(self.factor, self.ids, targets, self.weight, len(self.V), c=-(self.GtM @ g))
        return x, {}


class Arap:
    """As-rigid-as-possible surface modeling (Sorkine and Alexa 2007).

    Without a starting shape, the iterations start from the gradient-editing solution for
    the same handle transforms (which spreads each handle's rotation, past 180 degrees too,
    over the free region); local/global iterations from there converge to the ARAP shape
    near it, where starting from the rest shape would leave a large twist bunched up at the
    handle (ARAP's global step spreads a rotation only a few rings per iteration).
    """

    def __init__(self, V, F, ids, weight=None, iterations=100, tol=1e-7, handles=None, **options):
        self.V = np.asarray(V, dtype=np.float64)
        self.F = np.asarray(F, dtype=np.int64)
        self.ids, self.weight = np.asarray(ids, dtype=np.int64), weight
        self.iterations, self.tol = int(iterations), float(tol)
        n = len(self.V)
        L = cotangent_stiffness(self.V, self.F, n).tocoo()
        off = L.row != L.col
        self.i, self.j, self.w = L.row[off], L.col[off], -L.data[off]  # both directions, w_ij = w_ji
        self.E = self.V[self.i] - self.V[self.j]  # rest spokes p_i - p_j
        self.factor = _factor(L.tocsr(), self.ids, weight)
        self.start = None
        if handles is not None and handles.groups:
            self.start = GradientEditing(V, F, ids, weight=weight, handles=handles, factor=self.factor)

    def rotations(self, X):
        """Per vertex the rotation best taking its rest spokes to those of X (local step)."""
        n = len(self.V)
        Ed = X[self.i] - X[self.j]
        C = self.w[:, None, None] * self.E[:, :, None] * Ed[:, None, :]  # (e, 3, 3)
        Sv = np.stack([np.bincount(self.i, weights=C[:, a, b], minlength=n)
                       for a in range(3) for b in range(3)], axis=1).reshape(n, 3, 3)
        U, _, Vt = np.linalg.svd(Sv)
        R = np.einsum("nji,nkj->nik", Vt, U)  # V U^T
        neg = np.linalg.det(R) < 0
        if neg.any():
            U[neg, :, 2] *= -1
            R[neg] = np.einsum("nji,nkj->nik", Vt[neg], U[neg])
        return R

    def rhs(self, R):
        n = len(self.V)
        Rs = 0.5 * (R[self.i] + R[self.j])
        b = self.w[:, None] * np.einsum("eab,eb->ea", Rs, self.E)
        return np.stack([np.bincount(self.i, weights=b[:, d], minlength=n) for d in range(3)], axis=1)

    def energy(self, X, R):
        Ed = X[self.i] - X[self.j]
        r = Ed - np.einsum("eab,eb->ea", R[self.i], self.E)
        return 0.5 * float(np.sum(self.w * np.einsum("ea,ea->e", r, r)))

    def solve(self, targets, init=None, fraction=1.0):
        if init is None and self.start is not None:
            init = self.start.solve(targets, fraction=fraction)[0]
        X = np.array(self.V if init is None else init, dtype=np.float64)
        if self.weight is None:
            X[self.ids] = targets
        prev = None
        it = 0
        for it in range(1, self.iterations + 1):
            R = self.rotations(X)
            X = _solve(self.factor, self.ids, targets, self.weight, len(self.V), c=-self.rhs(R))
            e = self.energy(X, R)
            # negative cotangent weights (obtuse triangles) can make E negative: compare magnitudes
            if prev is not None and abs(prev - e) <= self.tol * max(abs(prev), 1e-300):
                break
            prev = e
        return X, {"arap": {"iterations": it, "energy": e}}


class Shells:
    """Discrete shell energy towards the rest shape, Gauss-Newton under the constraints."""

    def __init__(self, V, F, ids, weight=None, lam=1.0, iterations=50, handles=None, **options):
        self.V = np.asarray(V, dtype=np.float64)
        self.F = np.asarray(F, dtype=np.int64)
        self.ids = np.asarray(ids, dtype=np.int64)
        self.arap = Arap(V, F, ids, weight=None, handles=handles)
        self.topo = shell_topology(self.F, len(self.V))
        L, T, A = shell_quantities(self.V, self.topo)
        self.unit = float(L.mean()) if len(L) else 1.0
        u = self.unit
        self.tg = ShellTargets(L / u, T, A / u ** 2, float(lam))
        self.fixed = np.zeros(len(self.V), dtype=bool)
        self.fixed[self.ids] = True
        self.iterations = int(iterations)

    def solve(self, targets, init=None, fraction=1.0):
        start, ainfo = self.arap.solve(targets, init=init, fraction=fraction)
        start[self.ids] = targets
        X, info = minimize_shell(start / self.unit, self.topo, self.tg, fixed=self.fixed,
                                 iterations=self.iterations)
        return X * self.unit, {"shell": info, **ainfo}
