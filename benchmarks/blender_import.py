"""Check that uvtool's outputs import in real Blender (the ``bpy`` module) with their UVs.

For each file given, Blender is reset to an empty scene
(``bpy.ops.wm.read_factory_settings(use_empty=True)``) and the file is imported with
Blender's own importer: PLY with ``bpy.ops.wm.ply_import`` (Blender >= 4.0; older:
``bpy.ops.import_mesh.ply``), glTF / GLB with ``bpy.ops.import_scene.gltf``. Printed as
markdown:

- per file: mesh objects, total vertices and faces (polygons), the UV layer names, whether
  every mesh has at least one UV layer, the UV range (min / max over all loops) of the first
  layer and, where meshes have two, of the second, materials, objects (nodes) and actions
  (animations) in Blender's data after the import;
- per mesh object: its vertices, faces and UV layer names;
- for a PLY (binary_little_endian, vertex x, y, z, s, t as doubles, faces as uchar count +
  int32 indices, as uvtool writes it): the per-corner UVs that Blender read against the
  file's own s, t taken at each face corner (Blender's loops follow each face's vertex
  order), as the largest absolute difference;
- what the importers printed (the process's stdout / stderr during the import, caught at
  the file-descriptor level so that Blender's C++ messages are seen too), with a count of
  the lines that say warning or error.

Exit status 1 if a file fails to import, imports no mesh, has a mesh without a UV layer,
or (PLY) its corner UVs differ from the file's by more than 1e-5 (Blender keeps UVs as
float32; uvtool writes doubles).

Blender's glTF importer turns glTF's v (origin top left) into Blender's (origin bottom
left), v_blender = 1 - v_gltf, so the ranges shown for GLB files are Blender's.

Run with a Python that has ``bpy`` (a venv of its own: ``pip install bpy``; bpy 4.x / 5.x
wheels are for CPython 3.11)::

    /path/to/bpyenv/bin/python benchmarks/blender_import.py FILE [FILE ...]

Only bpy, numpy and the standard library are used.
"""

import contextlib
import os
import sys
import tempfile

import numpy as np

import bpy

PLY_UV_TOLERANCE = 1e-5


# --- reading uvtool's PLY ourselves -----------------------------------------------------------

_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}


def read_ply(path):
    """(vertex record array, faces as an (F, 3) int array) of a binary little-endian PLY
    whose faces are all triangles (what uvtool writes)."""
    with open(path, "rb") as fh:
        data = fh.read()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise ValueError(f"{path}: not a PLY file")
    body = data.index(b"\n", end) + 1
    header = data[:body].decode("ascii").splitlines()
    if "format binary_little_endian 1.0" not in header:
        raise ValueError(f"{path}: not binary_little_endian")
    elements = []  # (name, count, [(prop name, dtype)] or ("list", count dtype, index dtype))
    for line in header:
        words = line.split()
        if not words:
            continue
        if words[0] == "element":
            elements.append([words[1], int(words[2]), []])
        elif words[0] == "property":
            if words[1] == "list":
                elements[-1][2] = ("list", _PLY_TYPES[words[2]], _PLY_TYPES[words[3]])
            else:
                elements[-1][2].append((words[2], "<" + _PLY_TYPES[words[1]]))
    offset = body
    vertices = faces = None
    for name, count, props in elements:
        if isinstance(props, tuple):  # a list property: only triangles are supported
            _, count_type, index_type = props
            dtype = np.dtype([("n", count_type), ("idx", "<" + index_type, (3,))])
            rec = np.frombuffer(data, dtype=dtype, count=count, offset=offset)
            if not np.all(rec["n"] == 3):
                raise ValueError(f"{path}: faces that are not triangles")
            if name == "face":
                faces = rec["idx"].astype(np.int64)
        else:
            dtype = np.dtype(props)
            rec = np.frombuffer(data, dtype=dtype, count=count, offset=offset)
            if name == "vertex":
                vertices = rec
        offset += dtype.itemsize * count
    if vertices is None or faces is None:
        raise ValueError(f"{path}: no vertex or face element")
    return vertices, faces


# --- Blender ------------------------------------------------------------------------------------


@contextlib.contextmanager
def captured_output(sink):
    """Send the process's stdout and stderr (fd 1 and 2) to a temporary file while the block
    runs, then append what was written to ``sink`` (a list of lines)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 1)
        os.dup2(tmp.fileno(), 2)
        try:
            yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            tmp.seek(0)
            sink.extend(tmp.read().decode("utf-8", "replace").splitlines())


def import_file(path):
    ext = os.path.splitext(path)[1].lower()
    if ext == ".ply":
        if bpy.app.version >= (4, 0, 0):
            return bpy.ops.wm.ply_import(filepath=path)
        return bpy.ops.import_mesh.ply(filepath=path)
    if ext in (".glb", ".gltf"):
        try:
            return bpy.ops.import_scene.gltf(filepath=path)
        except AttributeError:  # the add-on is not enabled in this build's factory settings
            import addon_utils

            addon_utils.enable("io_scene_gltf2", default_set=True)
            return bpy.ops.import_scene.gltf(filepath=path)
    raise ValueError(f"no importer for {ext!r}")


def layer_uvs(mesh, index):
    layer = mesh.uv_layers[index]
    uv = np.empty(2 * len(mesh.loops), dtype=np.float32)
    layer.data.foreach_get("uv", uv)
    return uv.reshape(-1, 2)


def uv_range(blocks):
    if not blocks:
        return None
    uv = np.concatenate(blocks)
    if len(uv) == 0:
        return None
    return uv.min(axis=0), uv.max(axis=0)


def fmt_range(r):
    if r is None:
        return "-"
    lo, hi = r
    return f"u [{lo[0]:.4f}, {hi[0]:.4f}] v [{lo[1]:.4f}, {hi[1]:.4f}]"


def compare_ply(path, obj):
    """Largest |UV Blender read - UV in the file| over the face corners, with notes."""
    vertices, faces = read_ply(path)
    mesh = obj.data
    notes = []
    if len(mesh.polygons) != len(faces):
        return None, [f"Blender has {len(mesh.polygons)} faces, the file {len(faces)}"]
    starts = np.empty(len(mesh.polygons), dtype=np.int64)
    totals = np.empty(len(mesh.polygons), dtype=np.int64)
    mesh.polygons.foreach_get("loop_start", starts)
    mesh.polygons.foreach_get("loop_total", totals)
    if not np.all(totals == 3):
        return None, ["Blender has faces that are not triangles"]
    loop_index = (starts[:, None] + np.arange(3)[None, :]).ravel()
    loop_vert = np.empty(len(mesh.loops), dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", loop_vert)
    if len(mesh.vertices) != len(vertices):
        notes.append(f"Blender has {len(mesh.vertices)} vertices, the file {len(vertices)}")
    elif not np.array_equal(loop_vert[loop_index], faces.ravel()):
        notes.append("Blender's corner vertex indices differ from the file's faces")
    co = np.empty(3 * len(mesh.vertices), dtype=np.float64)
    mesh.vertices.foreach_get("co", co)
    if len(mesh.vertices) == len(vertices):
        xyz = np.stack([vertices["x"], vertices["y"], vertices["z"]], axis=1)
        notes.append(f"max |position diff| {np.abs(co.reshape(-1, 3) - xyz).max():.3g}")
    want = np.stack([vertices["s"], vertices["t"]], axis=1)[faces.ravel()]
    got = layer_uvs(mesh, 0)[loop_index].astype(np.float64)
    diff = float(np.abs(got - want).max())
    flipped = got.copy()
    flipped[:, 1] = 1.0 - flipped[:, 1]
    if diff > PLY_UV_TOLERANCE:
        notes.append(f"with v flipped (1 - v) the difference would be "
                     f"{float(np.abs(flipped - want).max()):.3g}")
    return diff, notes


def check(path):
    """One row of the table, the per-mesh rows, the notes and whether the file passed."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    output = []
    row = {"file": os.path.basename(path)}
    try:
        with captured_output(output):
            result = import_file(os.path.abspath(path))
    except Exception as exc:  # noqa: BLE001 - any import failure is reported as such
        row["error"] = f"{type(exc).__name__}: {exc}".strip()
        return row, [], output, False
    if "FINISHED" not in result:
        row["error"] = f"importer returned {sorted(result)}"
        return row, [], output, False

    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    per_mesh = []
    uv0, uv1 = [], []
    for obj in sorted(meshes, key=lambda o: o.name):
        mesh = obj.data
        names = [layer.name for layer in mesh.uv_layers]
        per_mesh.append((obj.name, len(mesh.vertices), len(mesh.polygons), names))
        if len(names) >= 1:
            uv0.append(layer_uvs(mesh, 0))
        if len(names) >= 2:
            uv1.append(layer_uvs(mesh, 1))
    layer_lists = {}
    for _, _, _, names in per_mesh:
        key = ", ".join(names) if names else "(none)"
        layer_lists[key] = layer_lists.get(key, 0) + 1
    row.update(
        meshes=len(meshes),
        verts=sum(m[1] for m in per_mesh),
        faces=sum(m[2] for m in per_mesh),
        layers="; ".join(f"{k} (x{n})" if n > 1 else k for k, n in layer_lists.items()),
        all_uv=bool(meshes) and all(m[3] for m in per_mesh),
        uv0=fmt_range(uv_range(uv0)),
        uv1=fmt_range(uv_range(uv1)),
        materials=len(bpy.data.materials),
        objects=len(bpy.data.objects),
        actions=len(bpy.data.actions),
        action_names=[a.name for a in bpy.data.actions],
    )
    ok = row["all_uv"]
    if path.lower().endswith(".ply") and len(meshes) == 1:
        diff, notes = compare_ply(path, meshes[0])
        row["ply_diff"] = diff
        row["ply_notes"] = notes
        ok = ok and diff is not None and diff <= PLY_UV_TOLERANCE
    elif path.lower().endswith(".ply"):
        row["ply_diff"] = None
        row["ply_notes"] = [f"{len(meshes)} mesh objects, expected 1"]
        ok = False
    return row, per_mesh, output, ok


def main(argv):
    if not argv:
        print(__doc__)
        return 2
    rows, all_ok = [], True
    for path in argv:
        row, per_mesh, output, ok = check(path)
        rows.append((row, per_mesh, output, ok))
        all_ok = all_ok and ok

    print(f"Blender {bpy.app.version_string} (bpy module), numpy {np.__version__}\n")
    print("| file | mesh objects | vertices | faces | UV layers | every mesh has UVs | "
          "UV range, layer 1 | UV range, layer 2 | materials | objects | actions | ok |")
    print("|---|---:|---:|---:|---|---|---|---|---:|---:|---:|---|")
    for row, _, _, ok in rows:
        if "error" in row:
            print(f"| {row['file']} | import failed: {row['error']} |"
                  + " |" * 10 + " no |")
            continue
        print(f"| {row['file']} | {row['meshes']} | {row['verts']} | {row['faces']} | "
              f"{row['layers']} | {'yes' if row['all_uv'] else 'NO'} | {row['uv0']} | "
              f"{row['uv1']} | {row['materials']} | {row['objects']} | {row['actions']} | "
              f"{'yes' if ok else 'NO'} |")

    print("\nPer mesh object:\n")
    print("| file | object | vertices | faces | UV layers |")
    print("|---|---|---:|---:|---|")
    for row, per_mesh, _, _ in rows:
        for name, nv, nf, names in per_mesh:
            print(f"| {row['file']} | {name} | {nv} | {nf} | {', '.join(names) or '(none)'} |")

    for row, _, output, _ in rows:
        print(f"\n{row['file']}:")
        if row.get("action_names"):
            print(f"- actions: {', '.join(row['action_names'])}")
        if "ply_diff" in row:
            d = row["ply_diff"]
            print(f"- PLY corner UVs, max |Blender - file|: "
                  f"{'n/a' if d is None else f'{d:.3g}'} (tolerance {PLY_UV_TOLERANCE:g})")
            for note in row["ply_notes"]:
                print(f"- PLY: {note}")
        flagged = [ln for ln in output if "warn" in ln.lower() or "error" in ln.lower()]
        print(f"- importer output: {len(output)} lines, {len(flagged)} with warning/error")
        for line in output:
            print(f"    {line}")
    return 0 if all_ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
