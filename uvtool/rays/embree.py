"""Embree (Wald et al. 2014) through embreex: first hits of many rays."""

import numpy as np

#: rays handed to Embree at once (embreex allocates its outputs per call)
_BLOCK = 1 << 18


class EmbreeBackend:
    """An Embree scene over one triangle mesh.

    Parameters
    ----------
    V : (n, 3) float
    F : (m, 3) int
    """

    def __init__(self, V, F):
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh

        self.scene = rtcore_scene.EmbreeScene()
        # embreex takes the triangles as corner positions (m, 3, 3) float32
        self._mesh = TriangleMesh(self.scene, np.ascontiguousarray(np.asarray(V)[np.asarray(F)], dtype=np.float32))

    def first_hits(self, origins, directions, tmax):
        """Nearest hit of each ray within ``tmax``.

        Parameters
        ----------
        origins, directions : (k, 3) float
        tmax : (k,) float

        Returns
        -------
        face : (k,) int64
            The hit triangle, -1 for none.
        t : (k,) float64
            Ray parameter of the hit (inf for none), in single precision.
        """
        k = len(origins)
        face = np.full(k, -1, dtype=np.int64)
        t = np.full(k, np.inf)
        for s in range(0, k, _BLOCK):
            sl = slice(s, s + _BLOCK)
            r = self.scene.run(np.ascontiguousarray(origins[sl], dtype=np.float32),
                               np.ascontiguousarray(directions[sl], dtype=np.float32),
                               dists=np.ascontiguousarray(tmax[sl], dtype=np.float32), output=1)
            hit = r["primID"] >= 0
            face[sl][hit] = r["primID"][hit]
            t[sl][hit] = r["tfar"][hit]
        return face, t
