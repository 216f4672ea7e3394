"""How far a deformed surface is from being an isometric, bending-free copy of its rest shape."""

import numpy as np

from ..energies.shell import shell_quantities, shell_topology


def deformation_metrics(V_rest, V, F):
    """Relative edge-length changes and dihedral-angle changes against the rest shape.

    Parameters
    ----------
    V_rest, V : (n, 3) float64
    F : (m, 3) int64

    Returns
    -------
    dict
        ``edge_length_change_mean`` and ``edge_length_change_p99``: ``|l - l0| / l0`` over the
        edges (0 for an isometry); ``dihedral_change_mean_deg`` and ``dihedral_change_p99_deg``:
        ``|theta - theta0|`` in degrees over interior edges, wrapped to [0, 180] (0 for a rigid
        motion; a relative change is meaningless where the rest surface is flat);
        ``area_change_mean``: ``|A - A0| / A0`` over faces; ``volume_ratio``.
    """
    topo = shell_topology(F, len(V))
    L0, T0, A0 = shell_quantities(V_rest, topo)
    L, T, A = shell_quantities(V, topo)
    ok = L0 > 0
    dl = np.abs(L[ok] - L0[ok]) / L0[ok]
    dt = np.degrees(np.abs((T - T0 + np.pi) % (2 * np.pi) - np.pi))
    okA = A0 > 0
    from ..geometry.measures import signed_volume

    v0 = signed_volume(V_rest, F)
    return {
        "edge_length_change_mean": float(dl.mean()) if len(dl) else 0.0,
        "edge_length_change_p99": float(np.percentile(dl, 99)) if len(dl) else 0.0,
        "dihedral_change_mean_deg": float(dt.mean()) if len(dt) else 0.0,
        "dihedral_change_p99_deg": float(np.percentile(dt, 99)) if len(dt) else 0.0,
        "area_change_mean": float((np.abs(A[okA] - A0[okA]) / A0[okA]).mean()) if okA.any() else 0.0,
        "volume_ratio": float(signed_volume(V, F) / v0) if v0 else None,
    }
