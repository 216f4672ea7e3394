"""SLIM (`uvtool.param.slim`)."""

from uvtool import synthetic
from uvtool.metrics.distortion import distortion_metrics


def test_slim_decreases_energy_and_never_flips():
    from uvtool.param.slim import slim

    V, F = synthetic.bumpy_disk(rings=15, height=0.5)
    info = {}
    UV = slim(V, F, iterations=15, info=info)
    E = info["energy"]
    assert all(b <= a for a, b in zip(E, E[1:])) and E[-1] < E[0]
    assert distortion_metrics(V, F, UV)["flipped"] == 0


def test_slim_exact_and_block_solves_reach_the_same_energy():
    from uvtool.param.slim import slim

    V, F = synthetic.bumpy_disk(rings=10, height=0.4)
    ia, ib = {}, {}
    slim(V, F, iterations=200, tol=1e-10, info=ia, solve="exact")
    slim(V, F, iterations=200, tol=1e-10, info=ib, solve="block")
    assert abs(ia["energy"][-1] - ib["energy"][-1]) < 1e-4 * ia["energy"][-1]


def test_start_map_is_conformal_on_developable_disks_and_tutte_elsewhere():
    """A cylinder patch unrolls isometrically (BFF: edge lengths kept); a bumpy disk is far from
    developable, so the start is Tutte's (boundary on a circle)."""
    import numpy as np

    from uvtool.param.slim import start_map
    from uvtool.topology import boundary_loops

    V, F = synthetic.cylinder_patch(30, 20)
    UV = start_map(V, F)
    E = np.r_[F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]
    ratio = np.linalg.norm(UV[E[:, 0]] - UV[E[:, 1]], axis=1) / np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    assert np.allclose(ratio, 1.0, atol=1e-3)

    V, F = synthetic.bumpy_disk(rings=12, height=0.6)
    UV = start_map(V, F)
    b = boundary_loops(F)[0]
    r = np.linalg.norm(UV[b], axis=1)  # the circle is centred at the origin
    assert np.ptp(r) < 1e-6 * r.mean()


def test_slim_starts_from_the_projection_only_where_it_would_stop_at_once():
    """A gentle height field: the orthogonal projection is within SLIM's tolerance of an
    isometry (no iteration, no solve); a tilted bump is not, and starts from a conformal map
    whose energy is lower than the projection's (computed independently here)."""
    import numpy as np

    from uvtool.geometry import jacobians, local_gradients, svd_2x2
    from uvtool.param.projection import projection
    from uvtool.param.slim import slim, symmetric_dirichlet

    F = synthetic.grid(40, 40)
    i, j = np.divmod(np.arange(40 * 40), 40)
    V = np.c_[i / 39.0, j / 39.0, np.zeros(40 * 40)]
    V[:, 2] = 0.002 * np.sin(3 * V[:, 0]) * np.cos(2 * V[:, 1])
    info = {}
    slim(V, F, info=info)
    assert info["start"] == "projection" and info["iterations"] == 0 and info["injective"]
    assert info["energy"][0] - 4 <= 1e-5 * info["energy"][0]

    V[:, 2] = 0.08 * np.sin(3 * V[:, 0]) * np.cos(2 * V[:, 1])
    info = {}
    slim(V, F, info=info)
    assert info["start"] in ("bff", "lscm")
    assert info["injective"] == (info["iterations"] == 0)
    G, A = local_gradients(V, F)
    P = projection(V, F)
    d1, d2 = P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]]
    area_uv = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]).sum()
    _, s, _ = svd_2x2(jacobians(G, P * np.sqrt(A.sum() / area_uv), F))
    assert symmetric_dirichlet(s[:, 0], s[:, 1], A) > info["energy"][0]
