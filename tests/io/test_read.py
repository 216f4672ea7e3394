"""Reading meshes (`uvtool.io.read`): vertex order and count kept, bad files refused."""

import numpy as np
import pytest
from conftest import ROOT, shared_mesh

from uvtool import synthetic
from uvtool.errors import InputError
from uvtool.io import read_mesh


def test_spot_keeps_its_positions(tmp_path):
    m = read_mesh(shared_mesh("closed/spot.obj"))
    assert m.V.shape == (11533, 3) and m.F.shape == (23062, 3)
    # the first vertex as written in the file
    with open(shared_mesh("closed/spot.obj")) as fh:
        first = next(line for line in fh if line.startswith("v "))
    assert np.array_equal(m.V[0], np.array(first.split()[1:4], dtype=float))


@pytest.mark.parametrize("content, message", [
    (b"", "file is empty"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
    (b"v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "non-finite"),
    (bytes(range(256)) * 8, "binary data"),
])
def test_bad_files_raise_input_error(tmp_path, content, message):
    p = tmp_path / "bad.obj"
    p.write_bytes(content)
    with pytest.raises(InputError, match=message):
        read_mesh(p)


def test_missing_and_unknown_format(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_mesh(tmp_path / "nope.obj")
    (tmp_path / "x.xyz").write_text("hello")
    with pytest.raises(InputError, match="unknown mesh format"):
        read_mesh(tmp_path / "x.xyz")


def test_stl_is_welded_in_first_occurrence_order(tmp_path):
    import trimesh

    V, F = synthetic.planar_disk(rings=3)
    p = tmp_path / "d.stl"
    trimesh.Trimesh(V, F, process=False).export(p)
    m = read_mesh(p)
    assert len(m.V) == len(V) and m.notes[0]["repair"] == "welded_stl_vertices"
    assert np.allclose(m.V[m.F], V[F], atol=1e-6)  # STL stores float32


@pytest.mark.parametrize("ext", [".glb", ".off", ".ply", ".obj"])
def test_other_formats_keep_vertex_order(tmp_path, ext):
    import trimesh

    V, F = synthetic.bumpy_disk(rings=4)
    perm = np.random.default_rng(5).permutation(len(V))  # an order trimesh would not produce itself
    inv = np.argsort(perm)
    V2, F2 = V[perm], inv[F]
    p = tmp_path / ("m" + ext)
    trimesh.Trimesh(V2, F2, process=False).export(p)
    m = read_mesh(p)
    tol = 1e-6  # GLB stores float32, trimesh writes OBJ/OFF with 8-10 digits
    assert m.F.shape == F2.shape and np.allclose(m.V, V2, atol=tol) and np.array_equal(m.F, F2)


def test_multi_material_obj_keeps_vertex_list_and_uvs(tmp_path):
    """trimesh splits OBJs per usemtl and duplicates shared vertices; our reader must not."""
    V, F = synthetic.planar_disk(rings=3)
    UV = V[:, :2] * 0.4 + 0.5
    lines = ["mtllib m.mtl"] + [f"v {x!r} {y!r} {z!r}" for x, y, z in V.tolist()] + [f"vt {u!r} {v!r}" for u, v in UV.tolist()]
    half = len(F) // 2
    for name, block in (("a", F[:half]), ("b", F[half:])):
        lines.append(f"usemtl {name}")
        lines += ["f " + " ".join(f"{i + 1}/{i + 1}" for i in f) for f in block]
    (tmp_path / "m.mtl").write_text("newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 1 0\n")
    p = tmp_path / "two.obj"
    p.write_text("\n".join(lines) + "\n")
    m = read_mesh(p, with_uv=True)
    assert np.array_equal(m.V, V) and np.array_equal(m.F, F)
    assert np.array_equal(m.UV, UV) and np.array_equal(m.FUV, F)


def test_obj_line_continuation_and_polygons(tmp_path):
    p = tmp_path / "q.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 \\\n3 4\n")
    m = read_mesh(p)
    assert np.array_equal(m.F, [[0, 1, 2], [0, 2, 3]])


def test_ply_atlas_uvs_read_back_per_corner_with_charts(tmp_path):
    """A PLY atlas stores UVs per vertex, its vertices split at seams after the file's own:
    reading it back gives the same corner positions and UVs as the OBJ and the same charts."""
    from uvtool.cli.main import main
    from uvtool.metrics.atlas import chart_labels

    src = ROOT / "sample_meshes" / "torus.obj"
    obj, ply = tmp_path / "t.obj", tmp_path / "t.ply"
    assert main(["unwrap", str(src), "-o", str(obj)]) == 0
    assert main(["unwrap", str(src), "-o", str(ply)]) == 0
    a, b = read_mesh(obj, with_uv=True), read_mesh(ply, with_uv=True)
    assert len(b.V) > len(a.V) and np.array_equal(b.V[:len(a.V)], a.V)
    assert np.array_equal(b.V[b.F], a.V[a.F])
    assert np.allclose(a.UV[a.FUV], b.UV[b.FUV], atol=1e-12)
    la, lb = chart_labels(a.FUV), chart_labels(b.FUV)
    assert la.max() > 0 and np.array_equal(la, lb)


@pytest.mark.parametrize("corner, message", [
    ("1" * 31, r"face index 1111111111\.\.\. \(31 digits\) out of range on line 4"),
    ("-4", "face index -4 out of range on line 4"),
    ("2/" + "9" * 40, r"texture coordinate index 9999999999\.\.\. \(40 digits\) out of range"),
])
def test_obj_indices_are_checked_before_any_array(tmp_path, corner, message):
    """10**30 must be an input error with the line, not an integer overflow."""
    p = tmp_path / "big.obj"
    p.write_text(f"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 {corner}\nvt 0 0\n")
    with pytest.raises(InputError, match=message):
        read_mesh(p)


def test_non_finite_texture_coordinates_are_refused_where_uvs_are_read(tmp_path):
    p = tmp_path / "nan.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt nan 0\nvt 1 0\nvt 0 1\nvt inf 1\nf 1/2 2/2 3/3\nf 2/2 4/4 3/3\n")
    assert read_mesh(p).F.shape == (2, 3)  # geometry alone is fine
    with pytest.raises(InputError, match=r"1 texture coordinates used by faces are not finite \(first: vt 4\)"):
        read_mesh(p, with_uv=True)


@pytest.mark.parametrize("form", ["{a}", "{a}/{t}", "{a}//{a}", "{a}/{t}/{a}", "mixed", "quads", "negative"])
def test_obj_fast_path_reads_what_the_per_line_parser_reads(tmp_path, monkeypatch, form):
    """The one-call parse of uniform triangle files and the careful per-line parser agree;
    files that are not uniform (mixed corner forms, quads) fall back to the latter."""
    import uvtool.io.obj as obj

    rng = np.random.default_rng(1)
    n, k, m = 40, 30, 60
    F = rng.integers(0, n, (m, 3)) + 1
    T = rng.integers(0, k, (m, 3)) + 1
    rows = [f"v {x!r} {y!r} {z!r}" for x, y, z in rng.normal(size=(n, 3)).tolist()]
    rows += [f"vt {u!r} {v!r}" for u, v in rng.random((k, 2)).tolist()]
    forms = ["{a}", "{a}/{t}", "{a}//{a}", "{a}/{t}/{a}"]
    for i, (f, t) in enumerate(zip(F, T)):
        if form == "mixed":  # one slash in total per corner on average, but not on every corner
            c = [forms[0].format(a=f[0], t=t[0]), forms[1].format(a=f[1], t=t[1]), forms[3].format(a=f[2], t=t[2])]
        elif form == "negative":
            c = [str(a - n - 1) for a in f]
        else:
            c = [(form if form != "quads" else "{a}").format(a=a, t=b) for a, b in zip(f, t)]
        if form == "quads" and i % 2:
            c.append(str(F[i - 1][0]))
        rows.append("f " + " ".join(c))
    p = tmp_path / "m.obj"
    p.write_text("\n".join(rows) + "\n")
    fast = obj.read_obj(p)
    used = obj._fast_faces([r for r in rows if r.startswith("f ")], n, k) is not None
    assert used == (form in forms or form == "negative")
    monkeypatch.setattr(obj, "_fast_faces", lambda *a: None)
    slow = obj.read_obj(p)
    for a, b in zip(fast, slow):
        assert (a is None and b is None) or np.array_equal(a, b)
