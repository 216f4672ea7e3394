"""glTF scenes kept whole through `uvtool unwrap` (`uvtool.io.gltf`), checked with pygltflib.

Every shared asset (../shared/meshes/assets) and a hand-made scene with what those lack (a node
tree with scales, an instanced mesh, two primitives sharing vertex data, skin joints and weights
as normalized bytes, sparse morph targets, a triangle strip, a .gltf with an external .bin and a
data-URI image) are unwrapped to GLB; the output must have every node, material, texture,
image, skin and animation of the input, and per triangle corner the input's value of every
attribute and morph delta; the new UVs must be the ones an OBJ output of the same run gets.
"""

import base64
import json
import os
import shutil
import subprocess

import numpy as np
import pytest

from conftest import ROOT, SHARED_MESHES

pygltflib = pytest.importorskip("pygltflib")

ASSETS = sorted((SHARED_MESHES / "assets").glob("*.glb"))
DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def load(path):
    g = pygltflib.GLTF2().load(str(path))
    blobs = []
    for b in g.buffers:
        if b.uri is None:
            blobs.append(g.binary_blob())
        elif b.uri.startswith("data:"):
            blobs.append(base64.b64decode(b.uri.split(",", 1)[1]))
        else:
            blobs.append((path.parent / b.uri).read_bytes())
    return g, blobs


def accessor(g, blobs, i):
    """Raw values of accessor `i` (count, width), decoded element by element (a slow loop,
    independent of uvtool's strided reader)."""
    a = g.accessors[i]
    dt = np.dtype(DTYPES[a.componentType])
    w = WIDTH[a.type]
    out = np.zeros((a.count, w), dtype=dt)
    if a.bufferView is not None:
        v = g.bufferViews[a.bufferView]
        stride = v.byteStride or dt.itemsize * w
        base = (v.byteOffset or 0) + (a.byteOffset or 0)
        for k in range(a.count):
            out[k] = np.frombuffer(blobs[v.buffer], dtype=dt, count=w, offset=base + k * stride)
    if a.sparse is not None:
        iv, vv = g.bufferViews[a.sparse.indices.bufferView], g.bufferViews[a.sparse.values.bufferView]
        idx = np.frombuffer(blobs[iv.buffer], dtype=DTYPES[a.sparse.indices.componentType], count=a.sparse.count,
                            offset=(iv.byteOffset or 0) + (a.sparse.indices.byteOffset or 0))
        val = np.frombuffer(blobs[vv.buffer], dtype=dt, count=a.sparse.count * w,
                            offset=(vv.byteOffset or 0) + (a.sparse.values.byteOffset or 0)).reshape(-1, w)
        out[idx.astype(np.int64)] = val
    return out


def triangles(g, blobs, prim):
    if prim.indices is None:
        idx = np.arange(g.accessors[prim.attributes.POSITION].count)
    else:
        idx = accessor(g, blobs, prim.indices).ravel().astype(np.int64)
    mode = 4 if prim.mode is None else prim.mode
    if mode == 4:
        return idx.reshape(-1, 3)
    k = np.arange(len(idx) - 2)
    assert mode == 5
    return np.column_stack([idx[k], idx[k + 1 + k % 2], idx[k + 2 - k % 2]])


def attributes(prim):
    return {k: v for k, v in vars(prim.attributes).items() if v is not None}


def corners(g, blobs, prim, acc):
    return accessor(g, blobs, acc)[triangles(g, blobs, prim)]


def unwrap(args):
    from uvtool.cli.main import main

    assert main(["unwrap", *map(str, args), "-q"]) == 0


def same_scene(a, b, new_uv):
    """Everything but the vertex data is the input's; the vertex data per corner too."""
    ga, ba = a
    gb, bb = b
    strip = lambda items: [json.dumps(x.to_dict(), sort_keys=True) for x in items]  # noqa: E731
    for key in ("nodes", "scenes", "materials", "textures", "samplers", "cameras"):
        assert strip(getattr(ga, key)) == strip(getattr(gb, key)), key
    assert ga.scene == gb.scene and ga.extras == gb.extras and ga.extensionsUsed == gb.extensionsUsed
    assert [i.uri for i in ga.images if i.uri and not i.uri.startswith("data:")] == \
        [i.uri for i in gb.images if i.uri], "images kept (found ones embedded, missing ones as they were)"
    assert len(ga.images) == len(gb.images)
    for sa, sb in zip(ga.skins, gb.skins):
        assert sa.joints == sb.joints and sa.skeleton == sb.skeleton
        assert np.array_equal(accessor(ga, ba, sa.inverseBindMatrices), accessor(gb, bb, sb.inverseBindMatrices))
    for na, nb in zip(ga.animations, gb.animations):
        assert strip(na.channels) == strip(nb.channels)
        for sa, sb in zip(na.samplers, nb.samplers):
            assert sa.interpolation == sb.interpolation
            assert np.array_equal(accessor(ga, ba, sa.input), accessor(gb, bb, sb.input))
            assert np.array_equal(accessor(ga, ba, sa.output), accessor(gb, bb, sb.output))
    assert len(ga.meshes) == len(gb.meshes)
    for ma, mb in zip(ga.meshes, gb.meshes):
        assert ma.name == mb.name and ma.weights == mb.weights and ma.extras == mb.extras
        assert len(ma.primitives) == len(mb.primitives)
        for pa, pb in zip(ma.primitives, mb.primitives):
            assert pa.material == pb.material and (pb.mode in (None, 4))
            ta, tb = triangles(ga, ba, pa), triangles(gb, bb, pb)
            assert len(ta) == len(tb)
            assa, assb = attributes(pa), attributes(pb)
            assert set(assb) == set(assa) | {new_uv}
            # the file's vertices keep their slots: only copies are appended
            n = ga.accessors[pa.attributes.POSITION].count
            assert gb.accessors[pb.attributes.POSITION].count >= n
            for k, acc in assa.items():
                if k != new_uv:
                    assert np.array_equal(corners(ga, ba, pa, acc), corners(gb, bb, pb, assb[k])), k
                    assert np.array_equal(accessor(ga, ba, acc), accessor(gb, bb, assb[k])[:n]), k
            assert len(pa.targets or []) == len(pb.targets or [])
            for xa, xb in zip(pa.targets or [], pb.targets or []):
                assert set(xa) == set(xb)
                for k in xa:
                    assert np.array_equal(corners(ga, ba, pa, xa[k]), corners(gb, bb, pb, xb[k])), k
            pos = gb.accessors[pb.attributes.POSITION]
            P = accessor(gb, bb, pb.attributes.POSITION)
            assert np.allclose(pos.min, P.min(axis=0)) and np.allclose(pos.max, P.max(axis=0))


def validator_errors(path):
    """Error and warning codes of the Khronos glTF validator (None where node or the package
    is missing: set UVTOOL_GLTF_VALIDATOR to a folder whose node_modules has gltf-validator)."""
    node = shutil.which("node")
    folder = os.environ.get("UVTOOL_GLTF_VALIDATOR", str(ROOT / ".ci" / "node"))
    if node is None or not (  # noqa: E129
            os.path.isdir(os.path.join(folder, "node_modules", "gltf-validator"))):
        return None
    env = dict(os.environ, NODE_PATH=os.path.join(folder, "node_modules"))
    out = subprocess.run([node, str(ROOT / "tests" / "io" / "gltf_validate.js"), str(path)], capture_output=True,
                         text=True, env=env, timeout=120, check=True).stdout
    issues = json.loads(out)
    return sorted({m["code"] for m in issues["messages"] if m["severity"] <= 1})


@pytest.mark.skipif(not ASSETS, reason="../shared/meshes/assets not present")
@pytest.mark.parametrize("src", ASSETS, ids=lambda p: p.stem)
def test_shared_asset_scene_is_kept(tmp_path, src):
    import trimesh

    out = tmp_path / "o.glb"
    unwrap([src, "-o", out])
    a, b = load(src), load(out)
    same_scene(a, b, "TEXCOORD_0")
    scene = trimesh.load(out, process=False)  # another reader
    assert sum(len(g.faces) for g in scene.geometry.values()) == \
        sum(len(triangles(*a, p)) for m in a[0].meshes for p in m.primitives)
    errors = validator_errors(out)
    if errors is not None:  # the input's own (a texture missing beside it) and nothing more
        assert set(errors) <= set(validator_errors(src)), errors


@pytest.mark.skipif(not ASSETS, reason="../shared/meshes/assets not present")
@pytest.mark.parametrize("src", ASSETS[::10], ids=lambda p: p.stem)
def test_asset_uvs_are_the_atlas_of_the_run(tmp_path, src):
    """The UVs per corner of the GLB are those of an OBJ written from the same file (v flipped)."""
    from uvtool.io import read_mesh

    unwrap([src, "-o", tmp_path / "o.glb", "--uv-channel", "1"])
    unwrap([src, "-o", tmp_path / "o.obj"])
    g, blobs = load(tmp_path / "o.glb")
    obj = read_mesh(tmp_path / "o.obj", with_uv=True)
    got = np.concatenate([corners(g, blobs, p, p.attributes.TEXCOORD_1) for m in g.meshes for p in m.primitives])
    want = obj.UV[obj.FUV]
    assert np.allclose(got[..., 0], want[..., 0], atol=1e-6) and np.allclose(got[..., 1], 1 - want[..., 1], atol=1e-6)
    a = load(src)
    same_scene(a, (g, blobs), "TEXCOORD_1")  # the first set kept


# --------------------------------------------------------------------- a scene with everything


def _box(n=4):
    """A closed box grid (n x n quads a side), faces split per side as exporters write it
    (normals per side); positions, normals, triangles."""
    P, N, T = [], [], []
    g = np.linspace(-1, 1, n + 1)
    u, v = np.meshgrid(g, g, indexing="ij")
    for axis in range(3):
        for sign in (-1.0, 1.0):
            p = np.zeros((n + 1, n + 1, 3))
            p[..., axis] = sign
            p[..., (axis + 1) % 3], p[..., (axis + 2) % 3] = u, v
            base = sum(len(x) for x in P)
            i = np.arange((n + 1) ** 2).reshape(n + 1, n + 1) + base
            q = np.stack([i[:-1, :-1], i[1:, :-1], i[1:, 1:], i[:-1, 1:]], axis=-1).reshape(-1, 4)
            t = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
            if sign < 0:
                t = t[:, ::-1]
            P.append(p.reshape(-1, 3))
            nn = np.zeros_like(P[-1])
            nn[:, axis] = sign
            N.append(nn)
            T.append(t)
    return np.concatenate(P).astype("<f4"), np.concatenate(N).astype("<f4"), np.concatenate(T)


def _scene(tmp_path):
    """A .gltf + .bin: a node tree with two meshes (one shown twice), everything uvtool keeps."""
    P, N, T = _box()
    n = len(P)
    joints = np.zeros((n, 4), "<u1")
    joints[:, 0] = np.arange(n) % 3
    weights = np.tile(np.array([255, 0, 0, 0], "<u1"), (n, 1))
    color = (np.arange(n * 4).reshape(n, 4) % 255).astype("<u1")
    sparse_idx = np.arange(0, n, 7).astype("<u2")
    sparse_val = (np.arange(len(sparse_idx) * 3).reshape(-1, 3) * 0.01).astype("<f4")
    ibm = np.tile(np.eye(4, dtype="<f4").T.ravel(), 3).reshape(3, 16)
    times = np.array([0.0, 1.0], "<f4")
    rot = np.array([[0, 0, 0, 1], [0, 0.7071068, 0, 0.7071068]], "<f4")
    half = len(T) // 2
    blobs = {"P": P, "N": N, "J": joints, "W": weights, "C": color, "I0": T[:half].astype("<u2"),
             "I1": T[half:].astype("<u2"), "SI": sparse_idx, "SV": sparse_val, "IBM": ibm, "t": times, "r": rot,
             "S": np.array([0, 5, 1, 6, 2, 7, 3], "<u2")}
    data, views, names = b"", [], {}
    for k, arr in blobs.items():
        b = np.ascontiguousarray(arr).tobytes()
        names[k] = len(views)
        views.append({"buffer": 0, "byteOffset": len(data), "byteLength": len(b)})
        data += b + b"\0" * (-len(b) % 4)
    views[names["C"]]["byteStride"] = 4
    for k in ("P", "N", "J", "W", "C"):
        views[names[k]]["target"] = 34962
    for k in ("I0", "I1", "S"):
        views[names[k]]["target"] = 34963

    def acc(k, ctype, kind, count, **kw):
        return dict({"bufferView": names[k], "componentType": ctype, "type": kind, "count": count}, **kw)

    accessors = [
        acc("P", 5126, "VEC3", n, min=P.min(0).tolist(), max=P.max(0).tolist()),  # 0
        acc("N", 5126, "VEC3", n),  # 1
        acc("J", 5121, "VEC4", n),  # 2
        acc("W", 5121, "VEC4", n, normalized=True),  # 3
        acc("C", 5121, "VEC4", n, normalized=True),  # 4
        acc("I0", 5123, "SCALAR", half * 3),  # 5
        acc("I1", 5123, "SCALAR", (len(T) - half) * 3),  # 6
        {"componentType": 5126, "type": "VEC3", "count": n,  # 7: sparse morph deltas, no base view
         "min": np.minimum(sparse_val.min(0), 0).tolist(), "max": sparse_val.max(0).tolist(),
         "sparse": {"count": len(sparse_idx), "indices": {"bufferView": names["SI"], "componentType": 5123},
                    "values": {"bufferView": names["SV"]}}},
        acc("IBM", 5126, "MAT4", 3),  # 8
        acc("t", 5126, "SCALAR", 2, min=[0.0], max=[1.0]),  # 9
        acc("r", 5126, "VEC4", 2),  # 10
        acc("S", 5123, "SCALAR", 7),  # 11: a strip over the first vertices
    ]
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.new("RGB", (8, 8), (200, 30, 30)).save(buf, format="PNG")
    png = buf.getvalue()
    attrs = {"POSITION": 0, "NORMAL": 1, "JOINTS_0": 2, "WEIGHTS_0": 3, "COLOR_0": 4}
    doc = {
        "asset": {"version": "2.0", "generator": "uvtool tests"},
        "extras": {"pipeline": "kept"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1], "name": "root"}],
        "nodes": [{"name": "root", "children": [2, 3, 4], "scale": [2.0, 2.0, 2.0]},
                  {"name": "box", "mesh": 0, "skin": 0, "extras": {"tag": 1}},  # skinned: a root, no transform
                  {"name": "strip", "mesh": 1, "rotation": [0, 0.7071068, 0, 0.7071068]},
                  {"name": "strip again", "mesh": 1, "matrix": [0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0,
                                                                5, 0, 0, 1]},
                  {"name": "joint"}],
        "meshes": [{"name": "box", "weights": [0.0],
                    "primitives": [{"attributes": attrs, "indices": 5, "material": 0, "targets": [{"POSITION": 7}]},
                                   {"attributes": attrs, "indices": 6, "material": 1, "targets": [{"POSITION": 7}]}]},
                   {"name": "strip", "primitives": [{"attributes": {"POSITION": 0}, "indices": 11, "mode": 5}]}],
        "skins": [{"joints": [4, 2, 3], "inverseBindMatrices": 8}],
        "animations": [{"channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}],
                        "samplers": [{"input": 9, "output": 10, "interpolation": "LINEAR"}]}],
        "materials": [{"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1],
                                                               "baseColorTexture": {"index": 0}}},
                      {"name": "blue", "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 1, 1]}}],
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"magFilter": 9728}],
        "images": [{"uri": "data:image/png;base64," + base64.b64encode(png).decode()}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"uri": "scene.bin", "byteLength": len(data)}],
    }
    (tmp_path / "scene.bin").write_bytes(data)
    path = tmp_path / "scene.gltf"
    path.write_text(json.dumps(doc))
    return path


def test_hand_made_scene_is_kept(tmp_path):
    src = _scene(tmp_path)
    out = tmp_path / "o.glb"
    rep = tmp_path / "r.json"
    unwrap([src, "-o", out, "--report", rep])
    a, b = load(src), load(out)
    same_scene(a, b, "TEXCOORD_0")
    gb, bb = b
    assert gb.buffers[0].uri is None and len(gb.buffers) == 1  # one binary chunk: the .bin embedded
    assert gb.images[0].uri is None and gb.images[0].bufferView is not None  # the data-URI image too
    assert gb.meshes[1].primitives[0].mode in (None, 4)  # the strip as a list
    # two primitives that shared vertex data still share it
    p0, p1 = gb.meshes[0].primitives
    assert attributes(p0) == attributes(p1) and p0.targets == p1.targets
    r = json.loads(rep.read_text())
    assert any("strip" in n for n in r["notes"])
    errors = validator_errors(out)
    if errors is not None:  # (the input's one error: a texture but no TEXCOORD_0)
        assert errors == [], errors


def test_gltf_reading_bounds(tmp_path):
    """A small file never makes the reader allocate gigabytes; broken references are errors."""
    from uvtool.errors import InputError
    from uvtool.io import read_mesh

    src = _scene(tmp_path)
    doc = json.loads(src.read_text())
    doc["accessors"][7]["count"] = 10 ** 12  # a sparse accessor without a base view: zeros of `count`
    (tmp_path / "bomb.gltf").write_text(json.dumps(doc))
    with pytest.raises(InputError, match="more than the file can hold"):
        read_mesh(tmp_path / "bomb.gltf")
    doc = json.loads(src.read_text())
    doc["buffers"][0]["uri"] = "../outside.bin"
    (tmp_path / "escape.gltf").write_text(json.dumps(doc))
    with pytest.raises(InputError, match="buffer 0 cannot be read"):
        read_mesh(tmp_path / "escape.gltf")
    doc = json.loads(src.read_text())
    doc["meshes"][0]["primitives"][0]["indices"] = 99
    (tmp_path / "ref.gltf").write_text(json.dumps(doc))
    with pytest.raises(InputError, match=r"accessors\[99\] does not exist"):
        read_mesh(tmp_path / "ref.gltf")


def test_deformed_gltf_positions_are_written_in_mesh_coordinates(tmp_path):
    """`write_gltf_asset` with new world positions writes them back through each mesh's node
    transform: reading the output gives those positions."""
    from uvtool.io import read_mesh
    from uvtool.io.gltf import write_gltf_asset

    src = _scene(tmp_path)
    m = read_mesh(src, with_uv=False, asset=True)
    V = m.V * 1.5 + np.array([0.0, 1.0, 0.0])
    write_gltf_asset(tmp_path / "d.glb", V, m.F, None, None, m.asset)
    back = read_mesh(tmp_path / "d.glb")
    assert np.array_equal(back.F, m.F) and np.allclose(back.V, V, atol=1e-5)


def test_group_by_with_one_group_is_one_atlas(tmp_path):
    """A file of one mesh grouped by mesh: one atlas, listed as one group."""
    from conftest import SAMPLES

    glb, out, rep = tmp_path / "t.glb", tmp_path / "g.glb", tmp_path / "r.json"
    unwrap([SAMPLES / "torus.obj", "-o", glb])
    unwrap([glb, "-o", out, "--group-by", "mesh", "--report", rep])
    r = json.loads(rep.read_text())
    assert len(r["groups"]) == 1 and r["groups"][0]["charts"] == r["charts"] > 1
    assert r["groups"][0]["utilization"] == r["utilization"] and r["guarantees"]["overlapping_pixels"] == 0


@pytest.mark.parametrize("group_by, count", [("mesh", 2), ("material", 3)])
def test_group_by_gives_one_atlas_per_group(tmp_path, group_by, count):
    """`--group-by`: every mesh (or material) fills its own [0, 1]^2, checked per group from the
    file read back; together the groups overlap (they are separate atlases)."""
    from uvtool.io import read_mesh
    from uvtool.metrics.atlas import chart_labels
    from uvtool.raster.coverage import atlas_pixel_report

    src = _scene(tmp_path)
    out, rep = tmp_path / "g.glb", tmp_path / "r.json"
    unwrap([src, "-o", out, "--group-by", group_by, "--report", rep])
    r = json.loads(rep.read_text())
    assert len(r["groups"]) == count and r["guarantees"]["overlapping_pixels"] == 0
    m = read_mesh(out, with_uv=True, asset=True)
    ids = (m.asset.face_meshes() if group_by == "mesh" else m.asset.face_materials())[0]
    assert len(np.unique(ids)) == count
    boxes = []
    for g in np.unique(ids):
        F = m.F[ids == g]
        px = atlas_pixel_report(m.UV, F, chart_labels(F), 2048, 4)
        assert px["overlapping_pixels"] == 0 and px["out_of_bounds"] == 0
        Q = m.UV[np.unique(F)]
        assert (Q.max(axis=0) - Q.min(axis=0)).max() > 0.9  # each group fills its square
        boxes.append((Q.min(axis=0), Q.max(axis=0)))
    lo, hi = np.max([b[0] for b in boxes], axis=0), np.min([b[1] for b in boxes], axis=0)
    assert (lo < hi).all()
    whole = atlas_pixel_report(m.UV, m.F, ids, 2048, 4)
    assert whole["overlapping_pixels"] > 0  # (not one atlas: the check per group is needed)


def test_uv_channel_needs_gltf_in_and_out(tmp_path, capfd):
    """Refused before any work (exit 2, nothing written) for an OBJ input or an OBJ output."""
    from conftest import SAMPLES, run

    glb = tmp_path / "t.glb"
    unwrap([SAMPLES / "torus.obj", "-o", glb])
    for src, out in ((SAMPLES / "torus.obj", tmp_path / "a.glb"), (glb, tmp_path / "b.obj")):
        code, _, err = run(capfd, "unwrap", src, "-o", out, "--uv-channel", "1")
        assert code == 2 and "--uv-channel 1 needs a glTF input" in err and not out.exists()
