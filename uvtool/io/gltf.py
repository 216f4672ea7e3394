"""glTF 2.0 (.glb, .gltf) read as a scene and written back with new texture coordinates.

`read_gltf_asset` decodes the triangle primitives of every mesh into one ``(V, F)`` (world
positions of each mesh's first instance, so one atlas has one texel density) and keeps the
whole document beside it in a `GltfAsset`; `write_gltf_asset` writes a .glb in which only the
unwrapped primitives' vertex data changed:

- vertices are split where the new UVs have a seam: a primitive's vertices keep their slots and
  order, the copies are appended after them, and every attribute (normals, tangents, colours,
  skin joints and weights, other UV sets) and every morph target's deltas are copied to the
  copies byte for byte, so positions and normals per corner are the input's;
- the new UVs go to ``TEXCOORD_0`` (or ``TEXCOORD_1``, the first set kept, for lightmaps);
- nodes, transforms, scenes, materials, textures, images, samplers, skins, animations, cameras,
  extensions and extras are kept as they were; external buffers and images are embedded;
- vertex data several primitives share (the same accessors) stays shared.

glTF's texture origin is the top-left corner of the image (v points down), so a UV ``(u, v)``
of uvtool (OBJ/OpenGL convention, v up) is stored as ``(u, 1 - v)``.
"""

import base64
import json
import os
import struct
import urllib.parse
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .atomic import atomic_write
from .seams import split_at_seams

#: componentType -> little-endian numpy dtype
_DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
#: accessor type -> number of components (vertex attributes and indices: no matrices)
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}
_FLOAT, _UBYTE, _USHORT, _UINT = 5126, 5121, 5123, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_TRIANGLES, _STRIP, _FAN = 4, 5, 6
#: extensions that reference no accessor or buffer view beyond the places `_references` visits,
#: so unused accessors and views can be dropped safely
_SAFE_EXTENSIONS = ("KHR_materials_", "KHR_texture_transform", "KHR_lights_punctual", "KHR_mesh_quantization",
                    "KHR_texture_basisu", "EXT_texture_webp", "EXT_texture_avif", "KHR_xmp_json_ld",
                    "EXT_mesh_gpu_instancing")
#: compressed geometry: its vertex data is not in accessors uvtool can read
_COMPRESSED = ("KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_meshopt_compression")
_MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".webp": "image/webp",
         ".ktx2": "image/ktx2"}


@dataclass
class Primitive:
    """One triangle primitive of the scene and where its triangles are in ``F``."""

    mesh: int
    index: int
    block: int
    faces: slice
    material: int


@dataclass
class Block:
    """Vertex data (a primitive's ``attributes`` and ``targets``) and its rows in ``V``."""

    attributes: dict
    targets: list
    start: int
    count: int
    matrix: np.ndarray  # (4, 4) local -> world of the mesh's first instance


@dataclass
class GltfAsset:
    """A glTF document beside its triangles (`read_gltf_asset`).

    Attributes
    ----------
    doc : dict
        The JSON document as read.
    views : list of bytes
        The bytes of every buffer view.
    images : dict
        Image index -> (bytes, mime type) of images stored by URI that could be read.
    blocks : list of Block
    primitives : list of Primitive
        In ``F`` order: mesh by mesh, primitive by primitive.
    triangles : (m, 3) int64
        ``F`` as read (indices into the concatenated blocks), every corner in the file's order.
    V : (n, 3) float64
        ``V`` as read (world coordinates).
    rows : dict
        Accessor index -> (raw element bytes (count, size) uint8, accessor) of every vertex
        attribute and morph target of the blocks.
    notes : list of str
        What reading left as it was (non-triangle primitives, unused meshes).
    """

    doc: dict
    views: list
    images: dict
    blocks: list
    primitives: list
    triangles: np.ndarray
    V: np.ndarray
    rows: dict
    path: str = ""
    notes: list = field(default_factory=list)

    @property
    def F(self):
        """(m, 3) int64: the triangles (as ``read_gltf_asset``'s ``F``)."""
        return self.triangles

    def face_materials(self):
        """Material index of every triangle (-1: none) and the material names, as
        `uvtool.io.obj_asset.ObjAsset.face_materials`."""
        ids = np.full(len(self.triangles), -1, dtype=np.int64)
        for p in self.primitives:
            ids[p.faces] = p.material
        used = sorted(set(ids.tolist()))
        mats = self.doc.get("materials", [])
        names = [(mats[i].get("name") or f"material {i}") if i >= 0 else "(none)" for i in used]
        return np.searchsorted(used, ids), names

    def corner_normals(self):
        """(m, 3, 3) float64: the unit ``NORMAL`` at each triangle corner in world coordinates
        (NaN where a primitive has none), or None if none has any."""
        if not any("NORMAL" in b.attributes for b in self.blocks):
            return None
        N = np.full((len(self.V), 3), np.nan)
        for b in self.blocks:
            if "NORMAL" not in b.attributes:
                continue
            n = _values(*self.rows[b.attributes["NORMAL"]])[:, :3]
            n = n @ np.linalg.inv(b.matrix[:3, :3])  # normals transform by the inverse transpose
            with np.errstate(invalid="ignore", divide="ignore"):
                N[b.start:b.start + b.count] = n / np.linalg.norm(n, axis=1, keepdims=True)
        return N[self.triangles]

    def face_meshes(self):
        """glTF mesh index of every triangle and the names of all meshes (`--group-by mesh`)."""
        ids = np.zeros(len(self.triangles), dtype=np.int64)
        for p in self.primitives:
            ids[p.faces] = p.mesh
        meshes = self.doc.get("meshes", [])
        return ids, [m.get("name") or f"mesh {i}" for i, m in enumerate(meshes)]


# ----------------------------------------------------------------------------------- reading


def _container(path):
    """The JSON document and the GLB binary chunk (None for a .gltf)."""
    with open(path, "rb") as fh:
        data = fh.read()
    binary = None
    if data[:4] == b"glTF":
        if len(data) < 20:
            raise InputError("truncated GLB header", path)
        _, version, total = struct.unpack_from("<4sII", data)
        if version != 2:
            raise InputError(f"GLB version {version}; only glTF 2.0 is read", path)
        n, kind = struct.unpack_from("<I4s", data, 12)
        if kind != b"JSON" or 20 + n > len(data):
            raise InputError("GLB has no complete JSON chunk", path)
        text = data[20:20 + n]
        at = 20 + n + (-n % 4)
        if at + 8 <= len(data):
            nb, kind = struct.unpack_from("<I4s", data, at)
            if kind == b"BIN\x00":
                if at + 8 + nb > len(data):
                    raise InputError("GLB binary chunk is truncated", path)
                binary = data[at + 8:at + 8 + nb]
    else:
        text = data
    try:
        doc = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise InputError(f"glTF JSON is not valid: {str(exc)[:120]}", path) from None
    if not isinstance(doc, dict) or not str(doc.get("asset", {}).get("version", "")).startswith("2"):
        raise InputError("not a glTF 2.0 document (asset.version)", path)
    return doc, binary


def _local_file(path, uri):
    """The file a relative URI names, confined to the glTF file's folder (None if it is not there)."""
    if "://" in uri or uri.startswith("/"):
        return None
    folder = os.path.realpath(os.path.dirname(os.path.abspath(path)))
    target = os.path.realpath(os.path.join(folder, urllib.parse.unquote(uri)))
    if os.path.commonpath([folder, target]) != folder or not os.path.isfile(target):
        return None
    return target


def _uri_bytes(path, uri):
    """Bytes of a data URI or of a file beside the glTF file, or None."""
    if uri.startswith("data:"):
        head, _, body = uri.partition(",")
        try:
            return base64.b64decode(body, validate=False) if head.endswith(";base64") else \
                urllib.parse.unquote_to_bytes(body)
        except ValueError:
            return None
    target = _local_file(path, uri)
    if target is None:
        return None
    with open(target, "rb") as fh:
        return fh.read()


def _item(doc, key, i, path):
    items = doc.get(key, [])
    if not isinstance(i, int) or isinstance(i, bool) or not 0 <= i < len(items) or not isinstance(items[i], dict):
        raise InputError(f"glTF {key}[{i!r}] does not exist", path)
    return items[i]


def _views(doc, binary, path):
    buffers = []
    for i, b in enumerate(doc.get("buffers", [])):
        uri = b.get("uri")
        if uri is None:
            data = binary if i == 0 else None
        else:
            data = _uri_bytes(path, str(uri))
        length = b.get("byteLength", 0)
        if data is None or not isinstance(length, int) or len(data) < length:
            raise InputError(f"glTF buffer {i} cannot be read (missing, outside the file's folder or short)", path)
        buffers.append(data)
    views = []
    for i, v in enumerate(doc.get("bufferViews", [])):
        b = v.get("buffer")
        off, n = v.get("byteOffset", 0), v.get("byteLength")
        if not isinstance(b, int) or not 0 <= b < len(buffers) or not isinstance(off, int) or not isinstance(n, int) \
                or off < 0 or n < 0 or off + n > len(buffers[b]):
            raise InputError(f"glTF bufferView {i} lies outside its buffer", path)
        views.append(buffers[b][off:off + n])
    return views


def _rows(doc, views, i, path, limit):
    """The elements of accessor `i` as raw bytes (count, element size), sparse values applied."""
    acc = _item(doc, "accessors", i, path)
    ctype, kind, count = acc.get("componentType"), acc.get("type"), acc.get("count")
    if ctype not in _DTYPES or kind not in _WIDTH or not isinstance(count, int) or count < 0:
        raise InputError(f"glTF accessor {i}: unsupported componentType/type/count", path)
    esize = np.dtype(_DTYPES[ctype]).itemsize * _WIDTH[kind]
    if count > limit:
        raise InputError(f"glTF accessor {i} has {count} elements, more than the file can hold", path)
    if "bufferView" in acc:
        view = views[_index(doc, "bufferViews", acc["bufferView"], path)]
        stride = doc["bufferViews"][acc["bufferView"]].get("byteStride") or esize
        off = acc.get("byteOffset", 0)
        if not isinstance(off, int) or not isinstance(stride, int) or off < 0 or stride < esize or \
                (count and off + (count - 1) * stride + esize > len(view)):
            raise InputError(f"glTF accessor {i} reads past its bufferView", path)
        raw = np.frombuffer(view, dtype=np.uint8)
        rows = np.lib.stride_tricks.as_strided(raw[off:], shape=(count, esize), strides=(stride, 1)).copy() \
            if count else np.zeros((0, esize), np.uint8)
    else:
        rows = np.zeros((count, esize), dtype=np.uint8)
    sparse = acc.get("sparse")
    if sparse:
        k = sparse.get("count", 0)
        ind, val = sparse.get("indices", {}), sparse.get("values", {})
        itype = ind.get("componentType")
        if not isinstance(k, int) or not 0 < k <= count or itype not in (_UBYTE, _USHORT, _UINT):
            raise InputError(f"glTF accessor {i}: malformed sparse storage", path)
        iv = views[_index(doc, "bufferViews", ind.get("bufferView"), path)]
        vv = views[_index(doc, "bufferViews", val.get("bufferView"), path)]
        io_, vo = ind.get("byteOffset", 0), val.get("byteOffset", 0)
        isz = np.dtype(_DTYPES[itype]).itemsize
        if io_ + k * isz > len(iv) or vo + k * esize > len(vv):
            raise InputError(f"glTF accessor {i}: sparse data past its bufferView", path)
        idx = np.frombuffer(iv, dtype=_DTYPES[itype], count=k, offset=io_).astype(np.int64)
        if idx.max() >= count:
            raise InputError(f"glTF accessor {i}: sparse index out of range", path)
        rows[idx] = np.frombuffer(vv, dtype=np.uint8, count=k * esize, offset=vo).reshape(k, esize)
    return rows, acc


def _index(doc, key, i, path):
    _item(doc, key, i, path)
    return i


def _values(rows, acc):
    """Decoded float64 (count, width) values of raw accessor rows (normalized integers mapped)."""
    dt = np.dtype(_DTYPES[acc["componentType"]])
    width = _WIDTH[acc["type"]]
    vals = rows.view(dt).reshape(len(rows), width).astype(np.float64)
    if acc.get("normalized") and dt.kind in "iu":
        top = float(np.iinfo(dt).max)
        vals = np.maximum(vals / top, -1.0)
    return vals


def _node_matrix(node):
    if "matrix" in node:
        m = np.asarray(node["matrix"], dtype=np.float64)
        return m.reshape(4, 4).T if m.size == 16 and np.isfinite(m).all() else np.eye(4)
    t = np.asarray(node.get("translation", [0, 0, 0]), dtype=np.float64)
    x, y, z, w = np.asarray(node.get("rotation", [0, 0, 0, 1]), dtype=np.float64)
    s = np.asarray(node.get("scale", [1, 1, 1]), dtype=np.float64)
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = r * s
    m[:3, 3] = t
    return m if np.isfinite(m).all() else np.eye(4)


def _mesh_transforms(doc):
    """World matrix of each mesh's first instance (scene order, depth first)."""
    nodes = doc.get("nodes", [])
    scenes = doc.get("scenes", [])
    first = doc.get("scene", 0)
    order = [first] + [i for i in range(len(scenes)) if i != first]
    roots = [n for s in order if isinstance(s, int) and 0 <= s < len(scenes) for n in scenes[s].get("nodes", [])]
    roots += list(range(len(nodes)))  # nodes in no scene last
    seen, found = set(), {}
    stack = [(n, np.eye(4)) for n in reversed(roots)]
    while stack:
        n, parent = stack.pop()
        if not isinstance(n, int) or not 0 <= n < len(nodes) or n in seen:
            continue
        seen.add(n)
        world = parent @ _node_matrix(nodes[n])
        mesh = nodes[n].get("mesh")
        if isinstance(mesh, int) and mesh not in found:
            found[mesh] = world
        stack.extend((c, world) for c in reversed(nodes[n].get("children", [])))
    return found


def read_gltf_asset(path):
    """Read a .glb or .gltf as a scene: its triangles and the whole document.

    Returns
    -------
    V : (n, 3) float64
        The vertices of every triangle primitive's vertex data, block after block, in world
        coordinates (of the first node that shows the mesh).
    F : (m, 3) int64
        Triangles, primitive after primitive, corners as in the file (strips and fans
        listed as triangles).
    UV : (n, 2) float64 or None
        Per-vertex ``TEXCOORD_0`` in uvtool's convention (v up), if every block has it.
    asset : GltfAsset

    Raises
    ------
    InputError
        Malformed container, JSON or accessors; buffers that cannot be read; compressed
        geometry; no triangles.
    """
    path = os.fspath(path)
    doc, binary = _container(path)
    used = doc.get("extensionsUsed", []) or []
    for ext in _COMPRESSED:
        if ext in used:
            raise InputError(f"compressed glTF geometry ({ext}) is not supported: decompress it first "
                             "(e.g. gltf-transform copy)", path)
    views = _views(doc, binary, path)
    limit = 64 * max(os.path.getsize(path), 1 << 16)  # elements: no small file allocates gigabytes
    transforms = _mesh_transforms(doc)
    blocks, keys, prims, tris, notes, rows_of = [], {}, [], [], [], {}
    Vs, UVs = [], []
    m_at = 0
    for mi, mesh in enumerate(doc.get("meshes", [])):
        for pi, prim in enumerate(mesh.get("primitives", [])):
            mode = prim.get("mode", _TRIANGLES)
            attrs = prim.get("attributes", {})
            if mode not in (_TRIANGLES, _STRIP, _FAN) or "POSITION" not in attrs:
                notes.append(f"mesh {mi} primitive {pi} (mode {mode}) kept as it was: not triangles")
                continue
            key = json.dumps([attrs, prim.get("targets", [])], sort_keys=True)
            if key not in keys:
                rows, acc = _rows(doc, views, attrs["POSITION"], path, limit)
                if acc["type"] != "VEC3":
                    raise InputError(f"mesh {mi} primitive {pi}: POSITION is not VEC3", path)
                P = _values(rows, acc)
                if not np.isfinite(P).all():
                    raise InputError(f"mesh {mi} primitive {pi}: non-finite positions", path)
                M = transforms.get(mi, np.eye(4))
                start = sum(b.count for b in blocks)
                keys[key] = len(blocks)
                blocks.append(Block(dict(attrs), list(prim.get("targets", [])), start, len(P), M))
                Vs.append(P @ M[:3, :3].T + M[:3, 3])
                # every attribute and morph delta is read now: checked, and ready to be copied
                for name, a in [*attrs.items(), *((n, a) for t in prim.get("targets", []) for n, a in t.items())]:
                    if a not in rows_of:
                        rows_of[a] = _rows(doc, views, a, path, limit)
                    if len(rows_of[a][0]) != len(P):
                        raise InputError(f"mesh {mi} primitive {pi}: {name} has {len(rows_of[a][0])} elements, "
                                         f"POSITION {len(P)}", path)
                if "TEXCOORD_0" in attrs:
                    t = _values(*rows_of[attrs["TEXCOORD_0"]])[:, :2]
                    UVs.append(np.column_stack([t[:, 0], 1.0 - t[:, 1]]))
                else:
                    UVs.append(None)
            b = blocks[keys[key]]
            if "indices" in prim:
                r, a = _rows(doc, views, prim["indices"], path, limit)
                if a["type"] != "SCALAR" or a["componentType"] not in (_UBYTE, _USHORT, _UINT):
                    raise InputError(f"mesh {mi} primitive {pi}: indices are not unsigned integers", path)
                idx = r.view(_DTYPES[a["componentType"]]).ravel().astype(np.int64)
            else:
                idx = np.arange(b.count, dtype=np.int64)
            if len(idx) and idx.max() >= b.count:
                raise InputError(f"mesh {mi} primitive {pi}: index {int(idx.max())} out of range "
                                 f"(vertices: {b.count})", path)
            if mode == _TRIANGLES:
                T = idx[:len(idx) // 3 * 3].reshape(-1, 3)
            elif mode == _STRIP:
                k = np.arange(max(len(idx) - 2, 0))
                T = np.column_stack([idx[k], idx[k + 1 + k % 2], idx[k + 2 - k % 2]])
            else:
                k = np.arange(1, max(len(idx) - 1, 1))
                T = np.column_stack([np.full(len(k), idx[0] if len(idx) else 0), idx[k], idx[k + 1]])
            if mode != _TRIANGLES:
                notes.append(f"mesh {mi} primitive {pi}: triangle {'strip' if mode == _STRIP else 'fan'} "
                             "written as a triangle list")
            prims.append(Primitive(mi, pi, keys[key], slice(m_at, m_at + len(T)), prim.get("material", -1)))
            tris.append(T + b.start)
            m_at += len(T)
    if not prims or m_at == 0:
        raise InputError("no triangles in the glTF file", path)
    images = {}
    for i, img in enumerate(doc.get("images", [])):
        uri = img.get("uri")
        if isinstance(uri, str):
            data = _uri_bytes(path, uri)
            mime = img.get("mimeType") or (uri[5:].split(";")[0] if uri.startswith("data:") else
                                           _MIME.get(os.path.splitext(uri)[1].lower()))
            if data is not None and mime:
                images[i] = (data, mime)
            else:
                notes.append(f"image {i} ({uri[:60]!r}) not found beside the input: its uri is kept as it was")
    V = np.concatenate(Vs)
    UV = np.concatenate(UVs) if all(u is not None for u in UVs) else None
    F = np.concatenate(tris)
    return V, F, UV, GltfAsset(doc, views, images, blocks, prims, F.copy(), V.copy(), rows_of, path, notes)


# ----------------------------------------------------------------------------------- writing


class _Out:
    """Accessors and buffer views appended to a document being written."""

    def __init__(self, doc, views):
        self.doc, self.views = doc, views

    def add(self, data, ctype, kind, target, normalized=False, minmax=None):
        """A new accessor over `data` (count, width), each element padded to 4 bytes."""
        arr = np.ascontiguousarray(data, dtype=_DTYPES[ctype]).reshape(len(data), -1)
        esize = arr.shape[1] * arr.itemsize
        stride = esize + (-esize % 4) if target == _ARRAY_BUFFER else esize
        raw = np.zeros((len(arr), stride), dtype=np.uint8)
        raw[:, :esize] = arr.view(np.uint8).reshape(len(arr), esize)
        view = {"buffer": 0, "byteLength": raw.size, "target": target}
        if stride != esize:
            view["byteStride"] = stride
        self.doc["bufferViews"].append(view)
        self.views.append(raw.tobytes())
        acc = {"bufferView": len(self.doc["bufferViews"]) - 1, "componentType": ctype, "count": len(arr),
               "type": kind}
        if normalized:
            acc["normalized"] = True
        if minmax is not None:
            acc["min"], acc["max"] = minmax
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def gather(self, asset, i, src):
        """A copy of accessor `i` with the elements `src` (row indices), bytes unchanged."""
        rows, acc = asset.rows[i]
        dt = np.dtype(_DTYPES[acc["componentType"]])
        data = rows[src].view(dt).reshape(len(src), _WIDTH[acc["type"]])
        minmax = (acc["min"], acc["max"]) if "min" in acc and "max" in acc else None
        return self.add(data, acc["componentType"], acc["type"], _ARRAY_BUFFER, acc.get("normalized", False),
                        minmax)


def _file_corners(F_file, F, FUV):
    """UV index of each corner of the file's triangles, where `F` may have two corners swapped."""
    out = np.empty_like(FUV)
    rows = np.arange(len(F))
    for j in range(3):
        at = np.argmax(F == F_file[:, j:j + 1], axis=1)
        out[:, j] = FUV[rows, at]
    return out


def write_gltf_asset(path, V, F, UV, FUV, asset, face_ids=None, uv_channel=0, checker=None, header=None):
    """Write `asset` as a .glb with new texture coordinates (module docstring).

    Parameters
    ----------
    V : (n, 3) float64
        World positions: where they differ from the asset's (a deformation, a morph frame),
        ``POSITION`` is rewritten in each mesh's own coordinates; else it is the file's bytes.
    F : (m1, 3) int64
        The asset's triangles ``face_ids`` (all, in order, by default), corners possibly
        swapped where a winding was repaired (the file's corner order is written).
    UV : (k, 2) float64 or None
        None: the texture coordinates are kept as they are (and no vertex is split).
    FUV : (m1, 3) int64 or None
    face_ids : (m1,) int64, optional
        The asset triangles `F` are; the others (duplicates) are left out of their primitives.
    uv_channel : int
        0: the UVs replace ``TEXCOORD_0``; 1: they go to ``TEXCOORD_1``, ``TEXCOORD_0`` kept.
    checker : (h, w, 3) uint8, optional
        A checker texture given as a new material to every unwrapped primitive (the input's
        materials stay in the file).

    Returns
    -------
    notes : list of str
    """
    m = len(asset.triangles)
    ids = np.arange(m) if face_ids is None else np.asarray(face_ids, dtype=np.int64)
    keep = np.zeros(m, dtype=bool)
    keep[ids] = True
    corner_uv = np.zeros((m, 3), dtype=np.int64)
    if UV is not None:
        corner_uv[ids] = _file_corners(asset.triangles[ids], np.asarray(F, dtype=np.int64),
                                       np.asarray(FUV, dtype=np.int64))
        UV = np.asarray(UV, dtype=np.float64)
    else:
        corner_uv[ids] = asset.triangles[ids]  # one "UV" per vertex: no split
    V = np.asarray(V, dtype=np.float64)
    moved = V.shape != asset.V.shape or not np.array_equal(V, asset.V)
    if moved and V.shape != asset.V.shape:
        raise InputError(f"write_gltf_asset needs {len(asset.V)} positions, got {V.shape}", path)
    doc = json.loads(json.dumps(asset.doc))
    doc.setdefault("accessors", [])
    doc.setdefault("bufferViews", [])
    views = list(asset.views)
    out = _Out(doc, views)
    notes = list(asset.notes)
    name = f"TEXCOORD_{uv_channel}"
    added, tangents, stale = 0, set(), set()
    for bi, block in enumerate(asset.blocks):
        prims = [p for p in asset.primitives if p.block == bi]
        if uv_channel and "TEXCOORD_0" not in block.attributes:
            raise InputError(f"--uv-channel {uv_channel}: mesh {prims[0].mesh} has no TEXCOORD_0 to keep", asset.path)
        sel = [np.flatnonzero(keep[p.faces]) + p.faces.start for p in prims]
        tri = np.concatenate([asset.triangles[s] for s in sel]) - block.start
        src, uv_of, new_tri = split_at_seams(tri, corner_uv[np.concatenate(sel)], block.count)
        added += len(src) - block.count
        attrs = {k: out.gather(asset, a, src) for k, a in block.attributes.items()
                 if not (k == name and UV is not None) and not (k == "POSITION" and moved)}
        if UV is not None:
            uv = np.zeros((len(src), 2))
            uv[uv_of >= 0] = UV[uv_of[uv_of >= 0]]
            attrs[name] = out.add(np.column_stack([uv[:, 0], 1.0 - uv[:, 1]]), _FLOAT, "VEC2", _ARRAY_BUFFER)
        if moved:
            M = block.matrix
            local = np.linalg.solve(M[:3, :3], (V[block.start + src] - M[:3, 3]).T).T.astype("<f4")
            attrs["POSITION"] = out.add(local, _FLOAT, "VEC3", _ARRAY_BUFFER,
                                        minmax=(local.min(axis=0).tolist(), local.max(axis=0).tolist()))
        targets = [{k: out.gather(asset, a, src) for k, a in t.items()} for t in block.targets]
        at = 0
        for p, s in zip(prims, sel):
            prim = doc["meshes"][p.mesh]["primitives"][p.index]
            T = new_tri[at:at + len(s)]
            at += len(s)
            ctype = _USHORT if len(src) < 65535 else _UINT
            prim["attributes"] = dict(attrs)
            if targets:
                prim["targets"] = [dict(t) for t in targets]
            prim["indices"] = out.add(T.reshape(-1, 1), ctype, "SCALAR", _ELEMENT_ARRAY_BUFFER)
            prim["mode"] = _TRIANGLES
            if len(s) < p.faces.stop - p.faces.start:
                notes.append(f"mesh {p.mesh} primitive {p.index}: {p.faces.stop - p.faces.start - len(s)} "
                             "duplicate triangles left out")
        if uv_channel == 0 and UV is not None and "TANGENT" in block.attributes:
            tangents.add(prims[0].mesh)
        if moved and ("NORMAL" in block.attributes or block.targets):
            stale.add(prims[0].mesh)
    if tangents:
        notes.append(f"TANGENT kept as read in {_meshes(tangents)} (it follows the input's TEXCOORD_0)")
    if stale:
        notes.append(f"new positions: NORMAL, TANGENT and morph targets kept as read in {_meshes(stale)}")
    if added:
        notes.append(f"{added} vertices added at UV seams (after each primitive's own, whose order is kept)")
    if uv_channel == 0 and UV is not None and doc.get("materials"):
        notes.append("materials kept: their textures now sample the new TEXCOORD_0 (bake them, or write the "
                     "atlas to --uv-channel 1)")
    if checker is not None:
        _checker_material(doc, views, checker, [(p.mesh, p.index) for p in asset.primitives], uv_channel)
    for i, (data, mime) in asset.images.items():  # a GLB carries its images
        img = doc["images"][i]
        img.pop("uri", None)
        img["mimeType"] = mime
        img["bufferView"] = len(doc["bufferViews"])
        doc["bufferViews"].append({"buffer": 0, "byteLength": len(data)})
        views.append(data)
    if _compactable(doc):
        _drop_unused(doc, views)
    else:
        notes.append("the file uses extensions uvtool does not know: the replaced vertex data is kept in the file")
    _write_glb(path, doc, views)
    return notes


def _meshes(ids):
    ids = sorted(ids)
    return f"mesh {ids[0]}" if len(ids) == 1 else f"{len(ids)} meshes ({', '.join(map(str, ids[:8]))}" + \
        (", ...)" if len(ids) > 8 else ")")


def _checker_material(doc, views, image, prims, uv_channel):
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="PNG")
    data = buf.getvalue()
    doc.setdefault("images", []).append({"bufferView": len(doc["bufferViews"]), "mimeType": "image/png",
                                         "name": "uvtool-checker"})
    doc["bufferViews"].append({"buffer": 0, "byteLength": len(data)})
    views.append(data)
    doc.setdefault("samplers", []).append({"magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071})
    doc.setdefault("textures", []).append({"sampler": len(doc["samplers"]) - 1, "source": len(doc["images"]) - 1})
    doc.setdefault("materials", []).append({
        "name": "uvtool-checker", "doubleSided": True,
        "pbrMetallicRoughness": {"baseColorTexture": {"index": len(doc["textures"]) - 1, "texCoord": uv_channel},
                                 "metallicFactor": 0.0, "roughnessFactor": 1.0}})
    for mi, pi in prims:
        doc["meshes"][mi]["primitives"][pi]["material"] = len(doc["materials"]) - 1


def _compactable(doc):
    used = doc.get("extensionsUsed", []) or []
    return all(any(e.startswith(s) for s in _SAFE_EXTENSIONS) for e in used)


def _references(doc):
    """Every place that holds an accessor index and a buffer view index: (container, key) pairs."""
    acc, view = [], []
    for mesh in doc.get("meshes", []):
        for prim in mesh.get("primitives", []):
            acc += [(prim["attributes"], k) for k in prim.get("attributes", {})]
            acc += [(t, k) for t in prim.get("targets", []) for k in t]
            if "indices" in prim:
                acc.append((prim, "indices"))
    acc += [(s, "inverseBindMatrices") for s in doc.get("skins", []) if "inverseBindMatrices" in s]
    for anim in doc.get("animations", []):
        acc += [(s, k) for s in anim.get("samplers", []) for k in ("input", "output") if k in s]
    for node in doc.get("nodes", []):
        inst = node.get("extensions", {}).get("EXT_mesh_gpu_instancing", {}).get("attributes", {})
        acc += [(inst, k) for k in inst]
    for a in doc.get("accessors", []):
        if "bufferView" in a:
            view.append((a, "bufferView"))
        sp = a.get("sparse")
        if sp:
            view += [(sp.get("indices", {}), "bufferView"), (sp.get("values", {}), "bufferView")]
    view += [(img, "bufferView") for img in doc.get("images", []) if "bufferView" in img]
    return acc, view


def _drop_unused(doc, views):
    """Remove accessors, then buffer views, nothing refers to any more; renumber the rest."""
    for key, pick in (("accessors", 0), ("bufferViews", 1)):
        refs = _references(doc)[pick]
        items = doc.get(key, [])
        used = sorted({c[k] for c, k in refs if isinstance(c.get(k), int) and 0 <= c[k] < len(items)})
        new = {old: i for i, old in enumerate(used)}
        for c, k in refs:
            if c.get(k) in new:
                c[k] = new[c[k]]
        doc[key] = [items[i] for i in used]
        if key == "bufferViews":
            views[:] = [views[i] for i in used]
    if not doc["accessors"]:
        doc.pop("accessors")


def _write_glb(path, doc, views):
    """One binary chunk: every buffer view's bytes, each at a 4-byte aligned offset."""
    chunks, at = [], 0
    for v, data in zip(doc.get("bufferViews", []), views):
        v["buffer"], v["byteOffset"], v["byteLength"] = 0, at, len(data)
        chunks.append(data + b"\x00" * (-len(data) % 4))
        at += len(chunks[-1])
        if v["byteOffset"] == 0:
            v.pop("byteOffset")
    binary = b"".join(chunks)
    doc["buffers"] = [{"byteLength": len(binary)}] if binary else []
    js = json.dumps(doc, separators=(",", ":"), sort_keys=True, allow_nan=False).encode("utf-8")
    js += b" " * (-len(js) % 4)
    total = 12 + 8 + len(js) + (8 + len(binary) if binary else 0)
    with atomic_write(path, "wb") as fh:
        fh.write(struct.pack("<4sII", b"glTF", 2, total))
        fh.write(struct.pack("<I4s", len(js), b"JSON") + js)
        if binary:
            fh.write(struct.pack("<I4s", len(binary), b"BIN\x00") + binary)
