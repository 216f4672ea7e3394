"""Span rasterization of UV triangles (`uvtool.raster.coverage`, `uvtool.raster.spans`)
against per-pixel references that enumerate the whole grid: the separating-axis test and
the edge functions in floats (the predicates the rasterizers use on ties), and exact
rational geometry on lattice inputs, where no float rounding is involved."""

from fractions import Fraction

import numpy as np
import pytest

from uvtool.raster.coverage import (
    atlas_pixel_report,
    center_coverage,
    conservative_pixels,
    sat_pixels,
)
from uvtool.raster.spans import line_range, row_blocks, runs, scan_setup, strip_range


# ------------------------------------------------------------------ per-pixel references
def _sat_reference(X, R, eps=0.0):
    """{(t, i, j)}: pixels whose square grown by `eps` meets triangle t, by the separating-axis
    test (box axes, then the three edge normals) at every pixel of the grid, triangle by
    triangle: no bounding box, no spans."""
    I, J = np.meshgrid(np.arange(R), np.arange(R))
    cx, cy = I + 0.5, J + 0.5
    out = set()
    for t, T in enumerate(X):
        lo, hi = T.min(axis=0), T.max(axis=0)
        ok = (I + 1 >= lo[0] - eps) & (I <= hi[0] + eps) & (J + 1 >= lo[1] - eps) & (J <= hi[1] + eps)
        E = np.roll(T, -1, axis=0) - T
        o = np.sign(E[0, 0] * E[1, 1] - E[0, 1] * E[1, 0]) or 1.0
        for k in range(3):
            nx, ny = o * E[k, 1], -o * E[k, 0]
            pmax = max(nx * T[l, 0] + ny * T[l, 1] for l in range(3)) + (0.5 + eps) * (abs(nx) + abs(ny))
            ok &= cx * nx + cy * ny <= pmax
        out |= {(t, int(i), int(j)) for j, i in zip(*np.nonzero(ok))}
    return out


def _center_reference(X, R):
    """{(t, i, j)}: pixel centres inside or on triangle t by its edge functions (== 0 for all
    three when the triangle has zero area), at every pixel of the grid."""
    I, J = np.meshgrid(np.arange(R), np.arange(R))
    cx, cy = I + 0.5, J + 0.5
    out = set()
    for t, T in enumerate(X):
        lo, hi = T.min(axis=0), T.max(axis=0)
        ok = (I >= lo[0] - 0.5) & (I <= hi[0] - 0.5) & (J >= lo[1] - 0.5) & (J <= hi[1] - 0.5)
        D = np.roll(T, -1, axis=0) - T
        o = np.sign(D[0, 0] * D[1, 1] - D[0, 1] * D[1, 0])
        flat = o == 0
        D = D * (1.0 if flat else o)
        for k in range(3):
            off = D[k, 0] * T[k, 1] - D[k, 1] * T[k, 0]
            e = (D[k, 0] * cy - off) - D[k, 1] * cx
            ok &= (e == 0) if flat else (e >= 0)
        out |= {(t, int(i), int(j)) for j, i in zip(*np.nonzero(ok))}
    return out


def _orient(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _rational(T):
    return [(Fraction(float(x)), Fraction(float(y))) for x, y in T]


def _exact_sat_pixel(T, i, j, eps):
    """Pixel (i, j) grown by `eps` meets triangle T: the separating-axis test in rationals,
    over the square's axes and the normals of the triangle's nonzero edges (complete for
    segments and points too)."""
    T = _rational(T)
    e = Fraction(float(eps))
    axes = [(1, 0), (0, 1)] + [(b[1] - a[1], a[0] - b[0]) for a, b in zip(T, T[1:] + T[:1]) if a != b]
    sq = [(i - e, j - e), (i + 1 + e, j - e), (i - e, j + 1 + e), (i + 1 + e, j + 1 + e)]
    for ax in axes:
        pt = [ax[0] * p[0] + ax[1] * p[1] for p in T]
        ps = [ax[0] * p[0] + ax[1] * p[1] for p in sq]
        if max(pt) < min(ps) or max(ps) < min(pt):
            return False
    return True


def _exact_center_pixel(T, i, j):
    """The centre of pixel (i, j) lies in the closed triangle T (on a segment of it for zero
    area), in rationals."""
    T = _rational(T)
    c = (Fraction(2 * i + 1, 2), Fraction(2 * j + 1, 2))
    s = [_orient(T[k], T[(k + 1) % 3], c) for k in range(3)]
    if _orient(*T) != 0:
        return all(x >= 0 for x in s) or all(x <= 0 for x in s)
    return any(s[k] == 0 and min(T[k][0], T[k - 2][0]) <= c[0] <= max(T[k][0], T[k - 2][0])
               and min(T[k][1], T[k - 2][1]) <= c[1] <= max(T[k][1], T[k - 2][1]) for k in range(3))


def _exact_sat(T, R, eps):
    return {(i, j) for j in range(R) for i in range(R) if _exact_sat_pixel(T, i, j, eps)}


def _exact_center(T, R):
    return {(i, j) for j in range(R) for i in range(R) if _exact_center_pixel(T, i, j)}


def _agree(got, ref, X, exact):
    """`got` is the float reference `ref`, except on ties that the float predicate gets wrong:
    there `got` must be the exact answer."""
    for t, i, j in got ^ ref:
        assert exact(X[t], i, j) == ((t, i, j) in got), (t, i, j, X[t])
    return len(got ^ ref)


def _triples(chunks):
    got = [np.c_[t, i, j] for t, i, j in chunks]
    got = np.concatenate(got) if got else np.zeros((0, 3), dtype=np.int64)
    out = set(map(tuple, got.tolist()))
    assert len(out) == len(got)  # each (t, i, j) once
    return out


# ------------------------------------------------------------------------ random triangles
def _triangles(rng, R, m, kind):
    """m triangles in pixel units, reaching past the grid on every side."""
    if kind == "lattice":  # quarter-pixel lattice: exact in binary, many ties on pixel borders
        X = rng.integers(-8, 4 * R + 8, (m, 3, 2)) / 4.0
    elif kind == "float":
        X = rng.uniform(-3, R + 3, (m, 3, 2))
    elif kind == "sliver":  # long and thin, through the whole grid
        A, B = rng.uniform(-3, R + 3, (m, 2)), rng.uniform(-3, R + 3, (m, 2))
        C = A + (B - A) * rng.uniform(0, 1, (m, 1)) + rng.normal(0, 1e-3, (m, 2))
        X = np.stack([A, B, C], axis=1)
    else:  # zero area: segments (a, b, b), points (a, a, a), three collinear points
        X = rng.integers(-4, 2 * R + 4, (m, 3, 2)) / 2.0
        X[0::3, 2] = X[0::3, 1]
        X[1::3, 1:] = X[1::3, :1]
        X[2::3, 2] = 2 * X[2::3, 1] - X[2::3, 0]
    return X


def _fan(n, R, star=False, corner=False):
    """A convex n-gon (or a star) as a fan, in pixel units of an R-grid: slivers when n is large."""
    a = 2 * np.pi * np.arange(n) / n
    r = np.where(np.arange(n) % 2 == 1, 0.3, 1.0) if star else np.ones(n)
    rim = (0.5 + 0.49 * r[:, None] * np.c_[np.cos(a), np.sin(a)]) * R
    if corner:
        return np.stack([np.repeat(rim[:1], n - 2, axis=0), rim[1:-1], rim[2:]], axis=1)
    c = np.full((n, 2), 0.5 * R)
    return np.stack([c, rim, np.roll(rim, -1, axis=0)], axis=1)


KINDS = ["lattice", "float", "sliver", "degenerate"]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("eps", [0.0, 1e-6, 0.3])
def test_sat_pixels_match_the_per_pixel_separating_axis_test(kind, eps):
    rng = np.random.default_rng(KINDS.index(kind))
    for R in (7, 24):
        X = _triangles(rng, R, 25, kind)
        assert _triples(sat_pixels(X, R, eps)) == _sat_reference(X, R, eps)


@pytest.mark.parametrize("kind", KINDS)
def test_center_pixels_match_the_per_pixel_edge_functions(kind):
    from uvtool.raster.coverage import _center_pixels

    rng = np.random.default_rng(10 + KINDS.index(kind))
    for R in (7, 24):
        X = _triangles(rng, R, 25, kind)
        assert _triples(_center_pixels(X, R)) == _center_reference(X, R)


@pytest.mark.parametrize("shape", ["corner", "centre", "star"])
def test_fans_of_slivers_match_the_references(shape):
    R = 48
    X = _fan(300, R, star=shape == "star", corner=shape == "corner")
    X[::7] += 0.5  # some off the others' vertices, some corners past the grid's edge
    # the float references are off on near-ties (a rim corner 1e-15 off a pixel border):
    # the spans give the exact answer there
    for eps in (0.0, 1e-6):
        _agree(_triples(sat_pixels(X, R, eps)), _sat_reference(X, R, eps), X,
               lambda T, i, j, eps=eps: _exact_sat_pixel(T, i, j, eps))
    from uvtool.raster.coverage import _center_pixels

    _agree(_triples(_center_pixels(X, R)), _center_reference(X, R), X, _exact_center_pixel)


@pytest.mark.parametrize("seed", [0, 1])
def test_lattice_triangles_match_exact_rational_geometry(seed):
    rng = np.random.default_rng(seed)
    R = 6
    X = np.concatenate([_triangles(rng, R, 8, "lattice"), _triangles(rng, R, 8, "degenerate")])
    # slivers on the lattice: the third corner a quarter pixel off the middle of a long edge
    A, B = rng.integers(-4, 4 * R + 4, (2, 6, 2)) / 4.0
    X = np.concatenate([X, np.stack([A, B, np.floor(2 * (A + B)) / 4.0 + [0.25, 0.0]], axis=1)])
    for eps in (0.0, 0.25):
        got = _triples(sat_pixels(X, R, eps))
        for t, T in enumerate(X):
            assert {(i, j) for s, i, j in got if s == t} == _exact_sat(T, R, eps), (t, T, eps)
    from uvtool.raster.coverage import _center_pixels

    got = _triples(_center_pixels(X, R))
    for t, T in enumerate(X):
        assert {(i, j) for s, i, j in got if s == t} == _exact_center(T, R), (t, T)


def test_chunks_and_unclipped_grid():
    rng = np.random.default_rng(4)
    X = _triangles(rng, 20, 30, "sliver")
    whole = _triples(sat_pixels(X, 20, 1e-6))
    assert _triples(sat_pixels(X, 20, 1e-6, chunk=7)) == whole
    # resolution None: no clipping (the packer's footprints), the same pixels inside the grid
    free = _triples(sat_pixels(X + 5.0, None, 1e-6))
    assert {(t, i - 5, j - 5) for t, i, j in free if 5 <= i < 25 and 5 <= j < 25} == whole
    assert any(i >= 25 or j >= 25 for _, i, j in free)


def test_non_finite_triangles_cover_nothing():
    X = np.array([[[1.0, 1.0], [5.0, 1.0], [1.0, 5.0]], [[np.nan, 1.0], [5.0, 1.0], [1.0, 5.0]],
                  [[1.0, 1.0], [np.inf, 1.0], [1.0, 5.0]]])
    assert {t for t, _, _ in _triples(sat_pixels(X, 8))} == {0}


# -------------------------------------------------------------------------- public wrappers
def test_conservative_and_center_coverage_on_a_fan():
    R = 64
    X = _fan(500, R, corner=True)
    P = X.reshape(-1, 2) / R
    F = np.arange(len(P)).reshape(-1, 3)
    X = P[F] * R  # the corners as the wrappers see them
    pix, face = conservative_pixels(P, F, R, return_faces=True)
    got = set(zip(face.tolist(), (pix % R).tolist(), (pix // R).tolist()))
    assert len(got) == len(pix)
    _agree(got, _sat_reference(X, R), X, lambda T, i, j: _exact_sat_pixel(T, i, j, 0.0))
    assert conservative_pixels(P, F, R).tolist() == sorted({j * R + i for _, i, j in got})
    pix, face = center_coverage(P, F, R, return_faces=True)
    got = set(zip(face.tolist(), (pix % R).tolist(), (pix // R).tolist()))
    _agree(got, _center_reference(X, R), X, _exact_center_pixel)
    assert center_coverage(P, F, R).tolist() == sorted({j * R + i for _, i, j in got})


def test_atlas_pixel_report_of_one_chart_and_of_several():
    R = 64
    X = _fan(200, R)
    P = X.reshape(-1, 2) / R
    F = np.arange(len(P)).reshape(-1, 3)
    cons = conservative_pixels(P, F, R)
    one = atlas_pixel_report(P, F, np.zeros(len(F), int), R, 3)
    assert one["overlapping_pixels"] == 0 and one["covered_pixels"] == len(cons)
    assert one["utilization"] == len(center_coverage(P, F, R)) / R**2
    # two halves of the fan as two charts: they touch along two spokes
    two = atlas_pixel_report(P, F, (np.arange(len(F)) >= 100).astype(int), R, 0)
    half = [set(conservative_pixels(P, F[s], R).tolist()) for s in (slice(0, 100), slice(100, None))]
    assert two["overlapping_pixels"] == len(half[0] & half[1]) > 0
    assert two["covered_pixels"] == len(cons)


# --------------------------------------------------------------------------- span helpers
def test_line_and_strip_ranges_are_the_sections():
    rng = np.random.default_rng(7)
    X = np.concatenate([_triangles(rng, 10, 40, k) for k in KINDS])
    S, tol = scan_setup(X)
    assert np.isfinite(tol).all()
    for t, T in enumerate(X):
        for y in np.r_[np.unique(T[:, 1]), rng.uniform(-4, 14, 5)]:
            lo, hi = line_range(S[:, t:t + 1], np.array([y]))
            # the section of a triangle with a line: from its edges' crossings and corners on it
            xs = [a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) for a, b in zip(T, np.roll(T, -1, axis=0))
                  if min(a[1], b[1]) <= y <= max(a[1], b[1]) and a[1] != b[1]]
            xs += [p[0] for p in T if p[1] == y]
            if xs:
                assert abs(lo[0] - min(xs)) <= 1e-9 and abs(hi[0] - max(xs)) <= 1e-9
            else:
                assert lo[0] == np.inf and hi[0] == -np.inf
            # a strip's section: the hull of its lines' sections and the corners in it
            y2 = y + rng.uniform(0, 2)
            lo2, hi2 = strip_range(S[:, t:t + 1], np.array([y]), np.array([y2]))
            ys = np.r_[np.linspace(y, y2, 5), T[:, 1][(T[:, 1] >= y) & (T[:, 1] <= y2)]]
            sec = [line_range(S[:, t:t + 1], np.array([v])) for v in ys]
            a = min(s[0][0] for s in sec)
            b = max(s[1][0] for s in sec)
            if np.isfinite(a):  # the extremes are at those lines and corners
                assert abs(lo2[0] - a) <= 1e-9 and abs(hi2[0] - b) <= 1e-9
            else:
                assert lo2[0] == np.inf


def test_row_blocks_and_runs_enumerate_each_row_and_pixel_once():
    rng = np.random.default_rng(8)
    j0 = rng.integers(-5, 20, 50)
    j1 = j0 + rng.integers(-3, 30, 50)
    want = [(t, j) for t in range(50) for j in range(j0[t], j1[t] + 1)]
    got = []
    for t, j in row_blocks(j0, j1, rows=4):
        assert len(t) < 8
        got += list(zip(t.tolist(), j.tolist()))
    assert got == want
    lo = rng.integers(-5, 20, 60)
    hi = lo + rng.integers(-3, 12, 60)
    want = [(r, i) for r in range(60) for i in range(lo[r], hi[r] + 1)]
    got = []
    for r, i in runs(lo, hi, chunk=5):
        assert len(r) < 5 + 15
        got += list(zip(r.tolist(), i.tolist()))
    assert got == want


def test_triangle_blocks_and_small_chunks_give_the_same_pixels(monkeypatch):
    """Triangles are set up in blocks (bounded memory for a million boundary pieces); blocks
    and chunks smaller than one triangle's run change nothing."""
    import uvtool.raster.coverage as coverage

    rng = np.random.default_rng(5)
    X = _triangles(rng, 40, 30, "sliver")
    whole = _triples(sat_pixels(X, 30, 1e-6))
    centres = _triples(coverage._center_pixels(X, 30))
    monkeypatch.setattr(coverage, "TRIANGLE_BLOCK", 3)
    assert _triples(sat_pixels(X, 30, 1e-6, chunk=5)) == whole
    assert _triples(coverage._center_pixels(X, 30, chunk=5)) == centres


@pytest.mark.parametrize("offset", [0, 40_000])
def test_atlas_pixel_report_padding_against_a_per_pixel_reference(monkeypatch, offset):
    """Overlapping pixels against the definition, chart by chart: a pixel covered by chart c
    overlaps when a pixel of another chart is within Chebyshev distance `padding`. Chart ids
    from 40,000 take the 32-bit label images (16-bit below); small chunks and row blocks
    change nothing."""
    import uvtool.raster.coverage as coverage
    import uvtool.raster.window as window

    rng = np.random.default_rng(11)
    R, p = 48, 2
    X = rng.uniform(-2, R + 2, (60, 1, 2)) + rng.normal(0, 3, (60, 3, 2))  # small, some past the border
    P = X.reshape(-1, 2) / R
    F = np.arange(len(P)).reshape(-1, 3)
    chart = rng.integers(0, 5, len(F)) + offset
    pix, face = conservative_pixels(P, F, R, return_faces=True)
    covered = {}
    for q, c in zip(pix.tolist(), chart[face].tolist()):
        covered.setdefault(q, set()).add(c)
    want = 0
    for q, cs in covered.items():
        j, i = divmod(q, R)
        near = set()
        for dj in range(-p, p + 1):
            for di in range(-p, p + 1):
                if 0 <= i + di < R and 0 <= j + dj < R:
                    near |= covered.get((j + dj) * R + i + di, set())
        want += len(near) > 1
    assert want > 0
    got = atlas_pixel_report(P, F, chart, R, p)
    assert got["overlapping_pixels"] == want and got["covered_pixels"] == len(covered)
    monkeypatch.setattr(coverage, "REPORT_CHUNK", 7)
    monkeypatch.setattr(window, "BLOCK_ROWS", 5)
    assert atlas_pixel_report(P, F, chart, R, p) == got
