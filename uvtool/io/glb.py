"""Binary glTF 2.0 (.glb) output of a UV-mapped mesh with an embedded texture, written by hand.

glTF stores one UV per vertex, so vertices are split where their corners' UVs differ: the
input's vertices first, in order, then the copies (`uvtool.io.seams.split_at_seams`). glTF's
texture origin is the top-left corner of the image
(its v axis points down), so TEXCOORD_0 holds ``(u, 1 - v)``: a texture array
whose row 0 is the top of the image then shows as it does with the OBJ/OpenGL
convention (v up) used everywhere else in uvtool.
"""

import io
import json
import struct

import numpy as np

from ..errors import InputError
from .atomic import atomic_write
from .seams import split_at_seams

# glTF constants
_FLOAT, _UINT = 5126, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
# an atlas is sampled clamped: charts may touch its border (padding is kept between charts)
_LINEAR, _LINEAR_MIPMAP_LINEAR, _CLAMP_TO_EDGE = 9729, 9987, 33071


def _png(image):
    """PNG bytes of a uint8 image, (h, w), (h, w, 3) or (h, w, 4)."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="PNG")
    return buf.getvalue()


def _pad(b, fill=b"\x00"):
    return b + fill * (-len(b) % 4)


def write_glb(path, V, F, UV, FUV=None, texture=None):
    """Write a .glb whose material shows `texture` through the UVs.

    Parameters
    ----------
    path : str or path-like
        Written atomically.
    V : (n, 3) float64
        Stored as float32.
    F : (m, 3) int64
        Stored as uint32, same face order and corner order.
    UV : (k, 2) float64
    FUV : (m, 3) int64, optional
        Per-corner UV indices (defaults to F).
    texture : (h, w, 3) or (h, w, 4) or (h, w) uint8
        Row 0 is the top of the image (v = 1). Embedded as PNG. Required: a glTF material
        needs an image (the jobs pass `uvtool.render.layout.checker_image`).
    """
    if UV is None:
        raise InputError("GLB output needs texture coordinates", path)
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    UV = np.asarray(UV, dtype=np.float64)
    FUV = F if FUV is None else np.asarray(FUV, dtype=np.int64)
    if F.ndim != 2 or F.shape[1] != 3 or FUV.shape != F.shape or len(F) == 0:
        raise InputError(f"write_glb needs non-empty F (m, 3) and FUV of the same shape, got {F.shape}, {FUV.shape}", path)
    if texture is None:
        raise InputError("GLB output needs a texture image", path)
    texture = np.asarray(texture)
    if texture.dtype != np.uint8 or texture.ndim not in (2, 3) or (texture.ndim == 3 and texture.shape[2] not in (3, 4)):
        raise InputError("texture must be a uint8 (h, w), (h, w, 3) or (h, w, 4) array", path)

    vi, ti, faces = split_at_seams(F, FUV, len(V))
    if len(vi) >= 2 ** 32:
        raise InputError("too many vertices for a uint32 index buffer", path)
    pos = V[vi].astype("<f4")
    ti = np.maximum(ti, 0)  # (vertices no face uses: any UV)
    tex = np.column_stack([UV[ti, 0], 1.0 - UV[ti, 1]]).astype("<f4")  # glTF v points down
    idx = faces.astype("<u4")
    blobs = [pos.tobytes(), tex.tobytes(), idx.tobytes(), _png(np.ascontiguousarray(texture))]

    views, offset, binary = [], 0, b""
    for blob, target in zip(blobs, (_ARRAY_BUFFER, _ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER, None)):
        view = {"buffer": 0, "byteOffset": offset, "byteLength": len(blob)}
        if target is not None:
            view["target"] = target
        views.append(view)
        binary += _pad(blob)
        offset = len(binary)
    doc = {
        "asset": {"version": "2.0", "generator": "uvtool"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1},
                                    "indices": 2, "material": 0, "mode": 4}]}],
        # double-sided: files with inconsistent windings still show every face
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 0},
                                                "metallicFactor": 0.0, "roughnessFactor": 1.0},
                       "doubleSided": True}],
        "textures": [{"sampler": 0, "source": 0}],
        "samplers": [{"magFilter": _LINEAR, "minFilter": _LINEAR_MIPMAP_LINEAR, "wrapS": _CLAMP_TO_EDGE,
                      "wrapT": _CLAMP_TO_EDGE}],
        "images": [{"bufferView": 3, "mimeType": "image/png"}],
        "accessors": [
            {"bufferView": 0, "componentType": _FLOAT, "count": len(pos), "type": "VEC3",
             "min": pos.min(axis=0).tolist(), "max": pos.max(axis=0).tolist()},  # min/max required
            {"bufferView": 1, "componentType": _FLOAT, "count": len(tex), "type": "VEC2"},
            {"bufferView": 2, "componentType": _UINT, "count": idx.size, "type": "SCALAR"},
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": len(binary)}],
    }
    js = _pad(json.dumps(doc, separators=(",", ":"), sort_keys=True).encode("utf-8"), b" ")
    total = 12 + 8 + len(js) + 8 + len(binary)
    with atomic_write(path, "wb") as fh:
        fh.write(struct.pack("<4sII", b"glTF", 2, total))
        fh.write(struct.pack("<I4s", len(js), b"JSON") + js)
        fh.write(struct.pack("<I4s", len(binary), b"BIN\x00") + binary)
