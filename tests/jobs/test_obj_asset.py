"""OBJ in, OBJ out keeps the asset (issue 16): `uvtool unwrap`, `deform` and `morph` write back
normals, materials, groups, smoothing, comments and polygons, and change only what they compute.

Files are parsed here with a parser of the test's own; the UVs the job computed are read from a
PLY written by the same job (the triangle writer that does not know about assets).
"""

import json

import numpy as np
import pytest
from conftest import run

from uvtool.io import read_mesh


def grid_asset(path, n=3):
    """A flat n x n grid of quads with a pentagon on top; vn, two materials, g/o/s, comments."""
    lines = ["# a test asset", "# with a second comment line", "mtllib grid.mtl", "o grid"]
    vid = {}
    for j in range(n + 1):
        for i in range(n + 1):
            vid[i, j] = len(vid) + 1
            lines.append(f"v {i:.4f} {j * 1.0:.3f} 0.000000")  # text that is not Python's repr
    lines += ["v 2.3 3.6 0", "v 1.5 4.2 0", "v 0.7 3.6 0", "vn 0 0 1", "vn 0.0 0.0 1.0000", "vn 0 0.01 1"]
    lines += ["vt 0 0", "vt 1 0", "vt 1 1", "g left", "usemtl red", "s 1"]
    for j in range(n):
        for i in range(n - 1):
            a, b, c, d = vid[i, j], vid[i + 1, j], vid[i + 1, j + 1], vid[i, j + 1]
            lines.append(f"f {a}/1/1 {b}/2/2 {c}/3/3 {d}/1/1")
    lines += ["# the right column", "g right", "usemtl blue", "s off"]
    for j in range(n):
        a, b, c, d = vid[n - 1, j], vid[n, j], vid[n, j + 1], vid[n - 1, j + 1]
        lines.append(f"f {a}//2 {b}//3 {c}//2 {d}//2")
    lines += ["o cap", "s 2", f"f {vid[1, n]}//1 {vid[2, n]}//1 17//3 18//1 19//2", "# the end"]
    path.write_text("\n".join(lines) + "\n")
    return path


def box_asset(path, variant=0):
    """A closed box of 6 quads (shared corners), every corner with a normal; two numberings of
    its corners (an atlas cuts them differently); variant 2: a box of 3 x 3 quads a side with
    its corners moved off the box (bent quads)."""
    if variant == 0:
        P = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
        quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    elif variant == 1:
        P = [(0, 0, 0), (0, 1, 0), (0, 1, 1), (0, 0, 1), (1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)]
        quads = [(3, 2, 1, 0), (4, 5, 6, 7), (4, 7, 3, 0), (1, 2, 6, 5), (1, 5, 4, 0), (3, 7, 6, 2)]
    else:
        P, quads = _bent_box(3, 0.15)
    lines = ["# box", "o box"] + [f"v {x} {y} {z}" for x, y, z in P] + [f"vn {k} 0 0" for k in range(len(quads))]
    lines += ["usemtl m"] + ["f " + " ".join(f"{a + 1}//{q + 1}" for a in quad) for q, quad in enumerate(quads)]
    path.write_text("\n".join(lines) + "\n")
    return path


def _bent_box(n, jitter):
    """The unit cube's sides in n x n quads (outward), corners moved by up to `jitter` / n."""
    pts, index, quads = [], {}, []
    for axis in range(3):
        for side in (0, n):
            for i in range(n):
                for j in range(n):
                    corner = []
                    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
                        p = [0, 0, 0]
                        p[axis], p[(axis + 1) % 3], p[(axis + 2) % 3] = side, i + di, j + dj
                        corner.append(index.setdefault(tuple(p), len(index)))
                        if len(index) > len(pts):
                            pts.append(p)
                    quads.append(tuple(corner if side else corner[::-1]))
    k = np.arange(len(pts))
    P = np.array(pts, float) / n + jitter * np.c_[np.sin(3.1 * k), np.cos(1.7 * k), np.sin(0.9 * k + 1)] / n
    return [tuple(p) for p in P.round(6).tolist()], quads


def parse(path):
    """(v lines, vn lines, other statements, faces as lists of (v, vt, vn), skeleton): the
    skeleton is every line but v/vt/vn, a face as ("f", corners)."""
    v, vn, other, faces, skeleton = [], [], [], [], []
    with open(path) as fh:
        for line in fh.read().splitlines():
            key = line.split(" ", 1)[0]
            if key == "v":
                v.append(line)
            elif key == "vn":
                vn.append(line)
            elif key == "f":
                corners = [tuple(int(x) if x else None for x in (c.split("/") + ["", ""])[:3])
                           for c in line.split()[1:]]
                faces.append(corners)
                skeleton.append(("f", corners))
            elif key != "vt":
                other.append(line)
                skeleton.append(line)
    return v, vn, other, faces, skeleton


def match_polygons(src_skeleton, out_skeleton):
    """Walk both skeletons: each source face is one output face with its corners' v and vn, or
    its fan triangles in order. Returns the ids of the source faces written as triangles."""
    split, k = [], 0
    for i, item in enumerate(src_skeleton):
        got = out_skeleton[k]
        if isinstance(item, str):
            assert got == item
            k += 1
            continue
        want = [(c[0], c[2]) for c in item[1]]
        faces = [[(c[0], c[2]) for c in got[1]]]
        if faces[0] != want:
            split.append(i)
            faces = [[(c[0], c[2]) for c in out_skeleton[k + j][1]] for j in range(len(want) - 2)]
            assert faces == [[want[0], want[j + 1], want[j + 2]] for j in range(len(want) - 2)]
        k += len(faces)
    assert k == len(out_skeleton)
    return split


def corner_uvs(path):
    m = read_mesh(path, with_uv=True)
    return m.F, m.UV[m.FUV]


def test_unwrap_keeps_the_asset_and_every_polygon_of_one_chart(tmp_path, capfd):
    src = grid_asset(tmp_path / "in.obj")
    out, ply, rep = tmp_path / "out.obj", tmp_path / "out.ply", tmp_path / "r.json"
    code, _, err = run(capfd, "unwrap", src, "-o", out, "--report", rep)
    assert code == 0, err
    assert run(capfd, "unwrap", src, "-o", ply)[0] == 0
    v0, vn0, other0, _, skel0 = parse(src)
    v1, vn1, other1, faces1, skel1 = parse(out)
    assert v1 == v0 and vn1 == vn0  # text-exact, in order
    assert other1[:2] == [ln for ln in other1 if ln.startswith(("# uvtool", "# source"))]
    assert other1[2:] == other0  # comments, mtllib, o, g, usemtl, s: all, in order
    assert match_polygons(skel0, skel1[2:]) == []  # every quad and the pentagon kept whole
    assert [len(f) for f in faces1] == [4] * 9 + [5]
    assert json.loads(rep.read_text())["notes"] == []
    # each kept polygon's vt per corner is the UV the job gave its triangles' corners
    vt = np.array([ln.split()[1:3] for ln in out.read_text().splitlines() if ln.startswith("vt ")], dtype=float)
    F, C = corner_uvs(ply)
    fan = [(face[0], face[j + 1], face[j + 2]) for face in faces1 for j in range(len(face) - 2)]
    assert np.array_equal(np.array([[c[0] - 1 for c in t] for t in fan]), F)
    assert np.allclose(vt[np.array([[c[1] - 1 for c in t] for t in fan])], C, atol=1e-6)
    assert all(c[1] is not None for f in faces1 for c in f)


def test_unwrap_splits_only_the_quads_a_seam_crosses(tmp_path, capfd):
    """A box cut at its hard edges keeps every quad; without them (--hard-angle 180) its bent
    quads are cut where the bisection runs."""
    total = 0
    for variant, hard in ((0, []), (1, []), (2, ["--hard-angle", "180"])):
        src = box_asset(tmp_path / f"box{variant}.obj", variant)
        out, ply, rep = tmp_path / "out.obj", tmp_path / "out.ply", tmp_path / "r.json"
        assert run(capfd, "unwrap", src, "-o", out, "--report", rep, *hard)[0] == 0
        assert run(capfd, "unwrap", src, "-o", ply, *hard)[0] == 0
        # a quad (a, b, c, d) is the triangles (a, b, c), (a, c, d): a seam crosses it where the
        # two give a or c different UVs
        F, C = corner_uvs(ply)
        nq = len(F) // 2
        assert len(F) == 2 * nq == 2 * sum(1 for s in parse(src)[4] if not isinstance(s, str))
        crossed = [q for q in range(nq) if not (np.allclose(C[2 * q, 0], C[2 * q + 1, 0])
                                               and np.allclose(C[2 * q, 2], C[2 * q + 1, 1]))]
        *_, skel0 = parse(src)
        *_, faces1, skel1 = parse(out)
        first = next(i for i, s in enumerate(skel0) if not isinstance(s, str))  # after # box, o, usemtl
        assert [i - first for i in match_polygons(skel0, skel1[2:])] == crossed
        assert len(faces1) == nq + len(crossed)
        notes = json.loads(rep.read_text())["notes"]
        assert (f"{len(crossed)} polygons split into triangles at seams" in notes) == bool(crossed)
        total += len(crossed)
        assert (len(crossed) == 0) == (not hard)  # the hard edges of a box are its seams
    assert total  # some seam crosses a quad (else the split path is not tested here: tests/io is)


def test_deform_changes_positions_only(tmp_path, capfd):
    from conftest import handles_spec

    src = grid_asset(tmp_path / "in.obj")
    # fixed: x < 0.1; the handle (x > 0.9 of a 3-unit grid: all but the first column) turns
    h = handles_spec(tmp_path, angle=30.0)
    outs = [tmp_path / "d1.obj", tmp_path / "d2.obj"]
    for out in outs:
        code, _, err = run(capfd, "deform", src, "-o", out, "--handles", h, "-m", "bilaplacian")
        assert code == 0, err
    assert outs[0].read_bytes() == outs[1].read_bytes()
    a, b = src.read_text().splitlines(), outs[0].read_text().splitlines()
    assert b[0].startswith("# uvtool ") and b[1].startswith("# source: ")
    b = [ln for ln in b if not ln.startswith("# ") or ln in a]  # uvtool's header lines out
    assert len(a) == len(b)
    diff = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
    assert diff and all(a[i].startswith("v ") and b[i].startswith("v ") for i in diff)
    V0, V1 = read_mesh(src).V, read_mesh(outs[0]).V
    moved = np.flatnonzero((V0 != V1).any(axis=1))
    v_lines = [i for i, ln in enumerate(a) if ln.startswith("v ")]
    assert diff == [v_lines[i] for i in moved]  # exactly the lines of the vertices that moved
    assert np.ptp(V1[:, 2]) > 0.1  # turned out of the plane


def test_unwrap_and_morph_twice_give_the_same_bytes(tmp_path, capfd):
    src = grid_asset(tmp_path / "in.obj")
    for k in (1, 2):
        assert run(capfd, "unwrap", box_asset(tmp_path / "box.obj"), "-o", tmp_path / f"b{k}.obj")[0] == 0
        assert run(capfd, "unwrap", src, "-o", tmp_path / f"u{k}.obj")[0] == 0
    assert (tmp_path / "b1.obj").read_bytes() == (tmp_path / "b2.obj").read_bytes()
    assert (tmp_path / "u1.obj").read_bytes() == (tmp_path / "u2.obj").read_bytes()
    # morph between the asset and a pose of it: frames keep everything but positions
    pose = tmp_path / "pose.obj"
    pose.write_text("\n".join(ln.replace(" 0.000000", " 0.5") if ln.startswith("v ") else ln
                              for ln in src.read_text().splitlines()) + "\n")
    code, _, err = run(capfd, "morph", src, pose, "-o", tmp_path / "frames", "--frames", "3", "-m", "linear")
    assert code == 0, err
    first = (tmp_path / "frames" / "frame_0000.obj").read_text().splitlines()
    mid = (tmp_path / "frames" / "frame_0001.obj").read_text().splitlines()
    body = src.read_text().splitlines()
    assert [ln for ln in first if not ln.startswith("# uvtool") and not ln.startswith("# keys")
            and not ln.startswith("# t:")] == body  # t = 0: the first key, text-exact
    assert mid[1].startswith("# keys: ") and mid[2] == "# t: 0.5"
    assert [ln for ln in mid[3:] if not ln.startswith("v ")] == [ln for ln in body if not ln.startswith("v ")]
    assert len(mid) == len(body) + 3
    assert "v 0.0 0.0 0.25" in mid


@pytest.mark.parametrize("ext", [".ply", ".glb"])
def test_other_output_formats_are_unchanged(tmp_path, capfd, ext):
    src = grid_asset(tmp_path / "in.obj")
    out = tmp_path / ("out" + ext)
    assert run(capfd, "unwrap", src, "-o", out)[0] == 0
    m = read_mesh(out)
    assert len(m.F) == 3 * 3 * 2 + 3  # triangles, as before


def test_material_borders_are_seams(tmp_path, capfd):
    """Three quads in a row, the last of another material: a flat strip is one chart, unless its
    materials differ (whatever the output format); --hard-angle does not matter here."""
    lines = [f"v {x} {y} 0" for y in (0, 1) for x in range(4)]
    quads = ["f 1 2 6 5", "f 2 3 7 6", "f 3 4 8 7"]
    for mats, want in ((["a", "a"], 1), (["a", "b"], 2)):
        src = tmp_path / f"strip-{''.join(mats)}.obj"
        src.write_text("\n".join(lines + [f"usemtl {mats[0]}"] + quads[:2] + [f"usemtl {mats[1]}", quads[2]]) + "\n")
        for out in (tmp_path / "out.obj", tmp_path / "out.ply"):
            rep = tmp_path / "r.json"
            assert run(capfd, "unwrap", src, "-o", out, "--atlas", "--report", rep)[0] == 0
            assert json.loads(rep.read_text())["charts"] == want, (mats, out.suffix)
