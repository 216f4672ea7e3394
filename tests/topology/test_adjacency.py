"""Face adjacency against a loop over faces and edges."""

import itertools

import numpy as np
import pytest

from uvtool import synthetic
from uvtool.topology.adjacency import face_adjacency, face_graph


def slow_pairs(F):
    """{(f, g): consistent} for faces sharing an edge (manifold, no degenerate faces)."""
    edges = {}
    for f, tri in enumerate(F.tolist()):
        for k in range(3):
            a, b = tri[k], tri[(k + 1) % 3]
            edges.setdefault(frozenset((a, b)), []).append((f, a, b))
    out = {}
    for uses in edges.values():
        for (f, a, b), (g, c, d) in itertools.combinations(uses, 2):
            out[(min(f, g), max(f, g))] = (a == d and b == c)
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pairs_and_consistency_match_a_loop(seed):
    V, F = synthetic.torus(12, 8)
    rng = np.random.default_rng(seed)
    flip = rng.random(len(F)) < 0.3
    F = F.copy()
    F[flip] = F[flip][:, [0, 2, 1]]
    fa, fb, cons = face_adjacency(F)
    got = {(min(a, b), max(a, b)): bool(c) for a, b, c in zip(fa, fb, cons)}
    assert got == slow_pairs(F)
    assert cons.sum() < len(cons)  # the flips made some pairs inconsistent


def test_degenerate_and_nonmanifold_edges():
    # three faces on edge 0-1 give a chain of two pairs; the degenerate face (2, 2, 1) has no
    # edge 2-2 and runs edge 1-2 both ways: it pairs with face 0 once, never with itself
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [2, 2, 1]])
    fa, fb, cons = face_adjacency(F)
    pairs = sorted(zip(fa.tolist(), fb.tolist()))
    assert pairs == [(0, 1), (0, 3), (1, 2)]
    G = face_graph(len(F), fa, fb)
    assert (G != G.T).nnz == 0 and G.shape == (4, 4)
