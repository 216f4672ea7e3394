"""Scalable locally injective mappings for the symmetric Dirichlet energy.

Rabinovich, Poranne, Panozzo and Sorkine-Hornung 2017, with the injectivity
preserving line search of Smith and Schaefer 2015.
"""

import numpy as np
import scipy.sparse as sp

from ..geometry import jacobians, local_gradients, svd_2x2
from ..geometry.jacobian import gram
from ..errors import UvtoolError
from ..geometry.measures import signed_doublearea_2d
from ..raster.crossings import edge_crossings
from ..solvers import SPDSolver, TripletPattern
from ..topology import boundary_edges
from .lscm import lscm
from .tutte import tutte


def symmetric_dirichlet(s1, s2, A):
    """Area-weighted mean of ``s1^2 + s2^2 + s1^-2 + s2^-2`` (4 for an isometry; inf if flipped)."""
    if np.any(s2 <= 0):
        return np.inf
    e = s1 ** 2 + s2 ** 2 + s1 ** -2 + s2 ** -2
    return float(np.sum(A * e) / np.sum(A))


def max_injective_step(UV, D, F):
    """Largest t in (0, inf] such that no face of ``UV + t D`` flips (Smith and Schaefer 2015).

    Each face's signed area is a quadratic in t; the answer is the smallest
    positive root over all faces.
    """
    f0, f1, f2 = F[:, 0], F[:, 1], F[:, 2]
    # edge vectors from corner 0, one coordinate array each (faster than (m, 2) rows)
    u, v = np.ascontiguousarray(UV[:, 0]), np.ascontiguousarray(UV[:, 1])
    du, dv = np.ascontiguousarray(D[:, 0]), np.ascontiguousarray(D[:, 1])
    e1u, e1v, e2u, e2v = u[f1] - u[f0], v[f1] - v[f0], u[f2] - u[f0], v[f2] - v[f0]
    g1u, g1v, g2u, g2v = du[f1] - du[f0], dv[f1] - dv[f0], du[f2] - du[f0], dv[f2] - dv[f0]
    c0 = e1u * e2v - e1v * e2u
    c1 = (e1u * g2v - e1v * g2u) + (g1u * e2v - g1v * e2u)
    c2 = g1u * g2v - g1v * g2u
    t = np.full(len(F), np.inf)
    disc = c1 * c1 - 4 * c2 * c0
    scale = np.abs(c1) + np.abs(c2) + np.abs(c0)
    lin = np.abs(c2) <= 1e-14 * scale
    ok = lin & (c1 < 0)
    t[ok] = -c0[ok] / c1[ok]
    quad = ~lin & (disc >= 0)
    sq = np.sqrt(np.where(quad, disc, 0.0))
    q = -0.5 * (c1 + np.where(c1 >= 0, sq, -sq))
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = np.where(quad, q / c2, np.inf)
        r2 = np.where(quad & (q != 0), c0 / q, np.inf)
    r1 = np.where(r1 > 0, r1, np.inf)
    r2 = np.where(r2 > 0, r2, np.inf)
    t[quad] = np.minimum(r1, r2)[quad]
    return float(t.min()) if len(t) else np.inf


class _Proxy:
    """SLIM's reweighted quadratic proxy, assembled on a fixed sparsity pattern.

    Proxy: ``sum_f A_f |W_f (J_f - R_f)|^2`` with ``R = U Vt`` and
    ``W = U diag(w) U^T``, ``w_i^2 = (s_i + 1)(s_i^2 + 1) / s_i^3`` for the
    symmetric Dirichlet energy, so that the proxy's gradient at the current map
    equals the energy's. With ``P = W^T W`` every block of its Hessian is a
    face-weighted scalar stiffness (``uu = sum_f A_f P00 G_f G_f^T``, ``vu`` with
    ``P10``, ``vv`` with ``P11``), so the pattern is fixed and only values change.
    """

    def __init__(self, G, A, F, n):
        self.n = n
        m = len(F)
        K = (gram(G) * A[:, None, None]).reshape(m, 9)
        rows = np.repeat(F, 3, axis=1).ravel()
        cols = np.tile(F, (1, 3)).ravel()
        face = np.repeat(np.arange(m), 9)
        up = rows <= cols
        diag = np.arange(n)
        # upper triangle of the u-u (and v-v) block plus its diagonal; the full v-u block
        block = TripletPattern(np.r_[rows[up], diag], np.r_[cols[up], diag], n)
        coupling = TripletPattern(rows, cols, n)
        self.block, self.coupling = block, coupling
        # re-assembly as sparse products: data = M @ (per-face weight), plus the proximal diagonal
        self.M_block = block.gather_matrix(np.r_[K.ravel()[up], np.zeros(n)], np.r_[face[up], np.zeros(n, int)], m)
        self.M_coupling = coupling.gather_matrix(K.ravel(), face, m)
        self.diag_slots = block._slot[-n:]
        self.trace_K = K[:, [0, 4, 8]].sum(axis=1)
        # right-hand side as sparse products: rhs[:, r] = B0 @ T[:, r, 0] + B1 @ T[:, r, 1]
        vert = F.ravel()
        fk = np.repeat(np.arange(m), 3)
        self.B = [sp.csr_matrix(((G[:, :, j] * A[:, None]).ravel(), (vert, fk)), shape=(n, m)) for j in (0, 1)]

    def assemble(self, U, s, Vt):
        """Blocks of the proxy Hessian and its right-hand side.

        Returns ``(Huu, Hvv, Hvu, b)``: upper triangles (csc) of the diagonal
        blocks, the full v-u block (csc), and b (2n,); the proxy minimizer solves
        ``[[Huu, Hvu^T], [Hvu, Hvv]] x = b``.
        """
        w2 = (s + 1) * (s ** 2 + 1) / s ** 3
        w0, w1 = w2[:, 0], w2[:, 1]
        u00, u01, u10, u11 = U[:, 0, 0], U[:, 0, 1], U[:, 1, 0], U[:, 1, 1]
        # P = U diag(w2) U^T and T = P R with R = U Vt, written out (batched 2x2 matmul is slow)
        p00 = u00 * u00 * w0 + u01 * u01 * w1
        p01 = u00 * u10 * w0 + u01 * u11 * w1
        p11 = u10 * u10 * w0 + u11 * u11 * w1
        v00, v01, v10, v11 = Vt[:, 0, 0], Vt[:, 0, 1], Vt[:, 1, 0], Vt[:, 1, 1]
        r00, r01 = u00 * v00 + u01 * v10, u00 * v01 + u01 * v11  # R = U Vt
        r10, r11 = u10 * v00 + u11 * v10, u10 * v01 + u11 * v11
        t00, t01 = p00 * r00 + p01 * r10, p00 * r01 + p01 * r11
        t10, t11 = p01 * r00 + p11 * r10, p01 * r01 + p11 * r11
        # a tiny diagonal (proximal) term pins the translation null space
        self.mu = 1e-10 * float(np.mean(self.trace_K * (p00 + p11))) / 3
        duu = self.M_block @ p00
        dvv = self.M_block @ p11
        duu[self.diag_slots] += self.mu
        dvv[self.diag_slots] += self.mu
        Huu, Hvv = self.block.from_data(duu), self.block.from_data(dvv)
        Hvu = self.coupling.from_data(self.M_coupling @ p01)
        B0, B1 = self.B
        b = np.concatenate([B0 @ t00 + B1 @ t01, B0 @ t10 + B1 @ t11])
        return Huu, Hvv, Hvu, b


def _sym_matvec(H, x):
    """H_full @ x for H the upper triangle (csc) of a symmetric matrix."""
    return H @ x + H.T @ x - H.diagonal() * x


def _proxy_matvec(blocks, x, n):
    Huu, Hvv, Hvu = blocks
    u, v = x[:n], x[n:]
    return np.concatenate([_sym_matvec(Huu, u) + Hvu.T @ v, Hvu @ u + _sym_matvec(Hvv, v)])


class _BlockPCG:
    """Approximate solves of the proxy system by conjugate gradients.

    Preconditioned by the mean of the proxy's u-u and v-v blocks, factored
    exactly once per iteration and applied to u and v alike: one n x n
    factorization instead of a coupled 2n x 2n one (which fills in several times
    more) or two n x n ones (slower to the same energy: docs/benchmarks.md). Started from zero,
    every CG iterate is a descent direction of the energy (the quadratic model
    decreases monotonically).
    """

    def __init__(self, n, inner):
        self.n, self.inner = n, inner
        self.f = None

    def factor(self, blocks):
        Huu, Hvv, _ = blocks
        M = (Huu + Hvv) * 0.5
        if self.f is None:
            self.f = SPDSolver.from_upper(M)
        else:
            # SPD by construction (positive weights plus a proximal term): skip the check
            self.f.refactor(M, check=False)

    def _precondition(self, r):
        X = self.f.solve(np.stack([r[: self.n], r[self.n:]], axis=1))
        return np.concatenate([X[:, 0], X[:, 1]])

    def solve(self, blocks, r):
        d = np.zeros_like(r)
        res = r.copy()
        z = self._precondition(res)
        p = z.copy()
        rz = res @ z
        for _ in range(self.inner):
            Hp = _proxy_matvec(blocks, p, self.n)
            alpha = rz / (p @ Hp)
            d += alpha * p
            res -= alpha * Hp
            z = self._precondition(res)
            rz, rz_old = res @ z, rz
            p = z + (rz / rz_old) * p
        return d


class _Exact:
    """Exact solves of the coupled 2n x 2n proxy system (plain SLIM)."""

    def __init__(self):
        self.f = None

    def factor(self, blocks):
        Huu, Hvv, Hvu = blocks
        H = sp.bmat([[Huu, Hvu.T], [None, Hvv]], format="csc")
        if self.f is None:
            self.f = SPDSolver.from_upper(H)
        else:
            self.f.refactor(H, check=False)

    def solve(self, blocks, r):
        return self.f.solve(r)


#: a conformal start (BFF, else LSCM) is taken when flip-free, with a simple boundary, and
#: with a symmetric Dirichlet energy at most this factor above an isometry's (4): there SLIM
#: has (almost) nothing left to do, while from Tutte's circle it needs several iterations (a
#: 200k-face grid: 7 iterations from Tutte, 1 from LSCM, the same final energy)
LSCM_START = 1.01


def start_map(V, F, G=None, A=None, tol=None):
    """SLIM's starting map: a conformal map if it is nearly isometric and bijective, else the
    Tutte embedding on a circle; scaled to the surface area.

    With `tol`, a nearly planar disk (`uvtool.param.projection.nearly_planar`) first tries
    its orthogonal projection, kept only when flip-free, with a simple boundary and with an
    energy E within ``tol * E`` of an isometry's (where SLIM stops at once): no linear solve.
    The conformal candidates, in order: boundary first flattening with the boundary lengths
    kept (`uvtool.param.bff`: one real factorization, the cheaper one), then the least squares
    conformal map (a complex factorization about 1.5 times its cost, tried only when BFF's map
    flips or its boundary crosses itself).

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
        A disk.
    G, A : optional
        `uvtool.geometry.local_gradients` of the mesh, if already computed.
    tol : float, optional
        SLIM's tolerance (enables the projection).

    Returns
    -------
    UV : (n, 2) float64
        Flip-free.
    """
    return _start(V, F, G, A, tol)[0]


def _start(V, F, G=None, A=None, tol=None):
    """`start_map`, with the name of the start taken and the SVD of its Jacobians (or None)."""
    from .bff import bff
    from .projection import nearly_planar

    if G is None or A is None:
        G, A = local_gradients(V, F)
    boundary = None
    candidates = [bff, lscm]
    if tol is not None:
        candidates.insert(0, nearly_planar)
    for method in candidates:
        try:
            L = method(V, F)
        except (ValueError, np.linalg.LinAlgError, UvtoolError):
            continue
        if L is None or not np.isfinite(L).all():
            continue
        a = signed_doublearea_2d(L, F)
        if a.sum() < 0:  # LSCM's orientation is arbitrary
            L[:, 0] = -L[:, 0]
            a = -a
        if not (a > 0).all():
            continue
        L *= np.sqrt(A.sum() / (0.5 * a.sum()))
        svd = svd_2x2(jacobians(G, L, F))
        energy = symmetric_dirichlet(svd[1][:, 0], svd[1][:, 1], A)
        if method is nearly_planar:
            if energy - 4.0 > tol * energy:
                continue  # tilted enough that SLIM would iterate: a conformal start is closer
        elif energy > 4 * LSCM_START:
            # LSCM's map is as conformal and not less area distorting than BFF's (whose
            # boundary scale factors 0 give the least area distortion): no better start
            break
        boundary = boundary_edges(F) if boundary is None else boundary
        if edge_crossings(L, boundary) == 0:
            return L, {nearly_planar: "projection", bff: "bff", lscm: "lscm"}[method], svd
    UV = tutte(V, F)
    return UV * np.sqrt(A.sum() / (0.5 * signed_doublearea_2d(UV, F).sum())), "tutte", None


def slim(V, F, iterations=30, tol=1e-5, init=None, info=None, solve="block", inner=3):
    """Minimize the symmetric Dirichlet energy without ever flipping a triangle.

    Starts from a conformal map (boundary first flattening, else LSCM: `start_map`) when it
    is already close to an isometry and bijective (developable and nearly developable
    disks: a grid, a cylinder patch, a CAD face; `LSCM_START`), else from the Tutte
    embedding on a circle (always bijective); either scaled to the surface area. Each iteration builds SLIM's reweighted least-squares proxy, whose
    gradient at the current map is the energy's, and steps towards its
    minimizer: the step never exceeds 0.8 of the first flip (Smith and
    Schaefer's bound) and halves until the energy decreases. So every iterate is
    flip-free and the energy never increases.

    Parameters
    ----------
    iterations : int
        Maximum iterations.
    tol : float
        Stop when the energy drops by less than this fraction (at once when the start is
        within it of an isometry's energy, 4: no step could do better).
    init : (n, 2) float64, optional
        A flip-free starting map (default: `start_map`).
    info : dict, optional
        Filled with ``energy`` per iteration (the first is the start), ``iterations``,
        ``start`` (``projection``, ``bff``, ``lscm``, ``tutte`` or ``init``: `start_map`) and
        ``injective`` (True when the result is a start that `start_map` checked: flip-free
        with a simple boundary).
    solve : {"block", "exact"}
        ``exact`` factors the coupled 2n x 2n proxy (plain SLIM). ``block`` (default)
        runs `inner` conjugate-gradient steps preconditioned by the exactly
        factored mean of the proxy's u-u and v-v blocks: about the same progress
        per iteration at a fraction of the cost (benchmarks/unwrap_disk.py).
    inner : int
        CG steps per iteration for ``solve="block"``.

    Returns
    -------
    UV : (n, 2) float64
    """
    n = len(V)
    G, A = local_gradients(V, F)
    if init is None:
        UV, start, svd = _start(V, F, G, A, tol)
    else:
        UV, start, svd = np.array(init, dtype=np.float64), "init", None
    U, s, Vt = svd_2x2(jacobians(G, UV, F)) if svd is None else svd
    energy = symmetric_dirichlet(s[:, 0], s[:, 1], A)
    if not np.isfinite(energy):
        raise ValueError("SLIM needs a flip-free starting map")
    energies = [energy]
    if energy - 4.0 <= tol * energy:
        # the energy is at least 4 (an isometry): no step could lower it by the fraction `tol`
        # that continues the iterations (a developable disk from its LSCM start)
        iterations = 0
    proxy = _Proxy(G, A, F, n) if iterations else None
    linear = _Exact() if solve == "exact" else _BlockPCG(n, inner)
    for _ in range(iterations):
        *blocks, b = proxy.assemble(U, s, Vt)
        linear.factor(blocks)
        x0 = np.concatenate([UV[:, 0], UV[:, 1]])
        # the step towards the proxy's minimizer: H d = b - H x
        d = linear.solve(blocks, b - _proxy_matvec(blocks, x0, n))
        D = np.stack([d[:n], d[n:]], axis=1)
        t = min(1.0, 0.8 * max_injective_step(UV, D, F))
        new_energy = np.inf
        for _ in range(40):  # backtracking: halve until the energy decreases
            cand = UV + t * D
            U2, s2, Vt2 = svd_2x2(jacobians(G, cand, F))
            new_energy = symmetric_dirichlet(s2[:, 0], s2[:, 1], A)
            if new_energy < energy:
                break
            t *= 0.5
        if not new_energy < energy:
            break
        UV, U, s, Vt = cand, U2, s2, Vt2
        done = energy - new_energy <= tol * energy
        energy = new_energy
        energies.append(energy)
        if done:
            break
    if info is not None:
        info["energy"] = energies
        info["iterations"] = len(energies) - 1
        info["start"] = start
        # a conformal or projected start was checked flip-free with a simple boundary: if no
        # step moved it, the map is injective (locally injective, injective on the boundary)
        info["injective"] = start in ("projection", "bff", "lscm") and len(energies) == 1
    return UV
