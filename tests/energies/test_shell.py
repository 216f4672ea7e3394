"""The discrete shell energy (`uvtool.energies.shell`)."""

import numpy as np

from uvtool.energies import (
    ShellTargets,
    shell_energy,
    shell_quantities,
    shell_residuals,
    shell_topology,
)
from uvtool.synthetic import bar, bend_bar

V, F, S = bar(40, 4)  # length 1, 658 vertices, 1312 faces


def test_shell_jacobian_matches_finite_differences():
    topo = shell_topology(F, len(V))
    Vb = bend_bar(V, S, 1.0)
    L, th, A = shell_quantities(Vb, topo)
    tg = ShellTargets(L * 1.05, th + 0.1, A * 0.9, lam=2.0)
    rng = np.random.default_rng(1)
    X = Vb + 1e-3 * rng.normal(size=Vb.shape)
    r, J = shell_residuals(X, topo, tg)
    assert abs(0.5 * r @ r - shell_energy(X, topo, tg)) < 1e-9 * (1 + shell_energy(X, topo, tg))
    d = 1e-7 * rng.normal(size=X.shape)
    rp, _ = shell_residuals(X + d, topo, tg, jacobian=False)
    rm, _ = shell_residuals(X - d, topo, tg, jacobian=False)
    assert np.abs((rp - rm) / 2 - J @ d.ravel()).max() < 1e-6 * np.abs(J @ d.ravel()).max()
