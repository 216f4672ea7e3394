"""Least squares conformal maps (Levy, Petitjean, Ray and Maillot 2002)."""

from .conformal import conformal_triplets, solve_pinned


def lscm(V, F, pins=None, pin_uv=None):
    """Least squares conformal map.

    Minimizes the per-triangle Cauchy-Riemann residual (`conformal_energy_matrix`)
    with two vertices pinned, which removes the similarity null space; the
    boundary is free. Reproduces a planar mesh up to a similarity and unrolls a
    developable patch isometrically up to scale.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64
    pins : (2,) int, optional
        Pinned vertices (default: two far-apart boundary vertices).
    pin_uv : (2, 2) float64, optional
        Their positions (default: on the u axis at their 3D distance).

    Returns
    -------
    UV : (n, 2) float64
    """
    return solve_pinned(conformal_triplets(V, F), V, F, pins, pin_uv)
