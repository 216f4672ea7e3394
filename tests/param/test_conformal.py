"""The conformal energy (`uvtool.param.conformal`)."""

import numpy as np

from uvtool import synthetic


def test_conformal_energy_matrix_is_the_cauchy_riemann_residual():
    """``1/2 z^H H z`` equals the per-face sum of A_f |(u_x - v_y, u_y + v_x)|^2 / 2, by a loop."""
    from uvtool.param.conformal import conformal_energy_matrix, real_form

    V, F = synthetic.bumpy_disk(rings=5)
    F = np.concatenate([F, [[0, 0, 1]]])  # a degenerate face contributes nothing
    rng = np.random.default_rng(3)
    u, v = rng.standard_normal(len(V)), rng.standard_normal(len(V))
    ref = 0.0
    for f in F:
        P = V[f]
        e1, e2 = P[1] - P[0], P[2] - P[0]
        nrm = np.cross(e1, e2)
        area = np.linalg.norm(nrm) / 2
        if area == 0:
            continue
        x = e1 / np.linalg.norm(e1)
        y = np.cross(nrm / np.linalg.norm(nrm), x)
        # gradients in the face frame from the 2x2 system [e1; e2] g = [du1; du2]
        E = np.array([[e1 @ x, e1 @ y], [e2 @ x, e2 @ y]])
        gu = np.linalg.solve(E, [u[f[1]] - u[f[0]], u[f[2]] - u[f[0]]])
        gv = np.linalg.solve(E, [v[f[1]] - v[f[0]], v[f[2]] - v[f[0]]])
        ref += 0.5 * area * ((gu[0] - gv[1]) ** 2 + (gu[1] + gv[0]) ** 2)
    H = conformal_energy_matrix(V, F)
    z = u + 1j * v
    assert abs(0.5 * np.vdot(z, H @ z).real - ref) < 1e-10 * ref
    assert abs(np.vdot(z, H @ z).imag) < 1e-10 * ref
    x = np.concatenate([u, v])
    assert abs(0.5 * x @ (real_form(H) @ x) - ref) < 1e-10 * ref
