"""The disk check (`uvtool.topology.disk`)."""

import numpy as np
import pytest

from uvtool import synthetic
from uvtool.errors import TopologyError
from uvtool.topology import check_disk, edge_face_counts


def test_check_disk_messages():
    V, F = synthetic.planar_disk(rings=4)
    with pytest.raises(TopologyError, match="2 connected components"):
        check_disk(np.vstack([F, F + len(V)]))
    # a third face on an interior edge makes it non-manifold
    counts, E = edge_face_counts(F)
    a, b = E[np.argmax(counts == 2)]
    with pytest.raises(TopologyError, match="not edge-manifold: 1 edges"):
        check_disk(np.vstack([F, [[a, b, len(V)]]]))
    Fo, info = check_disk(F)
    assert info["boundary_loops"] == 1 and info["genus"] == 0 and len(info["reoriented_faces"]) == 0


def test_check_disk_rejects_closed_and_annulus():
    V, F = synthetic.cylinder_patch(10, 5, angle=2 * np.pi)
    # merge the seam of the full cylinder: columns 0 and 9 coincide -> annulus
    F = np.where(F >= 9 * 5, F - 9 * 5, F)
    with pytest.raises(TopologyError, match="2 boundary loops"):
        check_disk(F)
