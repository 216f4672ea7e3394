"""Blender Cycles' tangent-space normal bake, for benchmarks/bake.py (run with a Python that has bpy).

Usage: ``python blender_bake.py HIGH.obj LOW.obj OUT.png OUT.json RESOLUTION D`` with LOW an OBJ
with ``v``, ``vt``, ``vn`` and ``f v/vt/vn`` (its normals become Blender's custom normals) and
HIGH an OBJ (with or without ``vn``). Both are imported unrotated (``forward_axis='Y'``,
``up_axis='Z'``) and smooth-shaded; LOW gets a material whose active Image Texture node holds a
RESOLUTION x RESOLUTION RGBA byte image (Non-Color) filled with (0, 0, 0, 0), a colour no baked
texel can have (baked texels have alpha 1). Then, LOW active and HIGH selected, with Cycles on
the CPU at 1 sample::

    bpy.ops.object.bake(type='NORMAL', normal_space='TANGENT', use_selected_to_active=True,
                        cage_extrusion=D, max_ray_distance=2 * D, margin=0, use_clear=False)

(rays from LOW's point pushed out by D along its normal, inwards over 2 D: hits within D either
side). The image is saved as PNG (Blender writes the top row, v = 1, first). OUT.json holds the
seconds of the imports, the bake operator alone and the save, and the largest difference
(and median) angle between LOW's corner normals in Blender and the file's ``vn`` (a check that the custom normals
were taken).
"""

import json
import os
import sys
import time

import numpy as np

import bpy


def _import(path):
    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z")
    new = [o for o in bpy.data.objects if o not in before]
    assert len(new) == 1, f"{path}: {len(new)} objects imported"
    ob = new[0]
    me = ob.data
    me.polygons.foreach_set("use_smooth", np.ones(len(me.polygons), dtype=bool))
    me.update()
    return ob


def _file_corner_normals(path):
    """The vn of each face corner of an OBJ, in file order."""
    vn, corners = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("vn "):
                vn.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                corners.extend(int(c.split("/")[2]) - 1 for c in line.split()[1:])
    return np.asarray(vn)[np.asarray(corners)]


def main():
    high_path, low_path, out_png, out_json, res, D = sys.argv[1:7]
    res, D = int(res), float(D)
    out_png = os.path.abspath(out_png)
    times = {}
    t0 = time.perf_counter()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    t = time.perf_counter()
    high = _import(high_path)
    low = _import(low_path)
    times["import"] = time.perf_counter() - t

    me = low.data
    cn = np.zeros((len(me.loops), 3))
    me.corner_normals.foreach_get("vector", cn.ravel())
    ref = _file_corner_normals(low_path)
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    normal_check = None
    if cn.shape == ref.shape:
        ang = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", cn, ref), -1.0, 1.0)))
        normal_check = {"max_degrees": float(ang.max()), "median_degrees": float(np.median(ang))}

    img = bpy.data.images.new("bake", res, res, alpha=True, float_buffer=False)
    img.generated_color = (0.0, 0.0, 0.0, 0.0)
    img.colorspace_settings.name = "Non-Color"
    mat = bpy.data.materials.new("bake")
    if bpy.app.version < (5, 0, 0):  # (always on from 5.0; the property goes in 6.0)
        mat.use_nodes = True
    node = mat.node_tree.nodes.new("ShaderNodeTexImage")
    node.image = img
    mat.node_tree.nodes.active = node
    node.select = True
    me.materials.append(mat)

    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    scene.render.bake.margin = 0
    bpy.ops.object.select_all(action="DESELECT")
    high.select_set(True)
    low.select_set(True)
    bpy.context.view_layer.objects.active = low
    t = time.perf_counter()
    bpy.ops.object.bake(type="NORMAL", normal_space="TANGENT", use_selected_to_active=True, cage_extrusion=D,
                        max_ray_distance=2 * D, margin=0, use_clear=False, target="IMAGE_TEXTURES",
                        save_mode="INTERNAL")
    times["bake"] = time.perf_counter() - t
    t = time.perf_counter()
    img.filepath_raw = out_png
    img.file_format = "PNG"
    img.save()
    times["save"] = time.perf_counter() - t
    times["script"] = time.perf_counter() - t0
    with open(out_json, "w") as f:
        json.dump({"seconds": times, "blender": bpy.app.version_string, "threads": scene.render.threads,
                   "low_corner_normals_vs_file": normal_check,
                   "high": {"vertices": len(high.data.vertices), "faces": len(high.data.polygons)},
                   "low": {"vertices": len(me.vertices), "faces": len(me.polygons)}}, f)


if __name__ == "__main__":
    main()
