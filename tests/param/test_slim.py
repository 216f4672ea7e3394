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
