"""Handle specifications: which vertices are fixed, which move, and how.

Two formats:

* the Botsch and Sorkine 2008 survey's: ``NAME.sel`` (one status per vertex, after ``#``
  comment lines: 0 fixed, 1 free, 2 handle) with ``NAME.def`` (the handle's 4x4 transform,
  row-major, acting on column vectors ``[x, y, z, 1]``). Pass the ``.sel`` or the ``.def``;
  the other is found beside it.
* a JSON or YAML document::

      {"fixed": [SELECTOR, ...],
       "handles": [{"select": SELECTOR or [SELECTOR, ...], "transform": TRANSFORM or [TRANSFORM, ...]}],
       "weight": 1000.0}          # optional: soft constraints with this weight (default: hard)

  SELECTOR: ``{"ids": [...]}``, ``{"box": {"min": [x, y, z], "max": [x, y, z]}}``,
  ``{"sphere": {"center": [...], "radius": r}}``, ``{"halfspace": {"point": [...],
  "normal": [...]}}`` (the side the normal points to), ``{"nearest": {"point": [...],
  "count": k}}``. TRANSFORM: ``{"translate": [dx, dy, dz]}``, ``{"rotate": {"axis": [...],
  "angle": degrees, "center": [...]}}``, ``{"scale": s or [sx, sy, sz], "center": [...]}``,
  ``{"matrix": 4x4}``; a list is applied first to last.

A vertex in a handle and in the fixed set is a handle vertex. Everything else is free.
"""

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError


@dataclass
class Handles:
    """Constraints of a deformation.

    Attributes
    ----------
    fixed : (k0,) int64
        Vertices that stay at rest.
    groups : list of ((k,) int64, list of ops)
        Handle vertices and the transform each group undergoes, as the list of operations
        it was given as (``("translate", d)``, ``("rotate", axis, radians, center)``,
        ``("scale", s, center)``, ``("matrix", M)``), so that a fraction of it (`--steps`)
        turns by a fraction of the angle: a 360-degree turn is not the identity here.
    weight : float or None
        Soft-constraint weight (None: hard constraints).
    source : str
    """

    fixed: np.ndarray
    groups: list = field(default_factory=list)
    weight: float | None = None
    source: str = ""

    @property
    def handle_ids(self):
        if not self.groups:
            return np.zeros(0, dtype=np.int64)
        return np.concatenate([g for g, _ in self.groups])

    def constrained(self):
        """All constrained vertices, sorted: fixed ones and handle ones (ids (c,) int64)."""
        return np.unique(np.concatenate([self.fixed, self.handle_ids]))

    def targets(self, V, s=1.0):
        """Target positions (c, 3) of `constrained()` at fraction `s` of the transforms.

        A fraction takes that fraction of each operation (`transform_at`).
        """
        ids = self.constrained()
        T = np.array(V, dtype=np.float64)[ids]
        pos = {int(v): k for k, v in enumerate(ids)}
        for g, ops in self.groups:
            Ms = transform_at(ops, s)
            k = np.array([pos[int(v)] for v in g], dtype=np.int64)
            P = np.asarray(V, dtype=np.float64)[g]
            T[k] = P @ Ms[:3, :3].T + Ms[:3, 3]
        return T


def transform_at(ops, s=1.0):
    """The 4x4 matrix of a list of operations at fraction s (0: identity, 1: all of it).

    Translations and angles scale with s, scale factors go linearly from 1, and a general
    matrix is interpolated by `interpolate_transform`; operations apply first to last.
    """
    from ..geometry.rotations import rotation_exp

    out = np.eye(4)
    for op in ops:
        M = np.eye(4)
        if op[0] == "translate":
            M[:3, 3] = s * op[1]
        elif op[0] == "rotate":
            _, a, ang, c = op
            R = rotation_exp((a * (s * ang))[None])[0]
            M[:3, :3] = R
            M[:3, 3] = c - R @ c
        elif op[0] == "scale":
            _, sc, c = op
            f = 1 + s * (sc - 1)
            M[:3, :3] = np.diag(f)
            M[:3, 3] = c - f * c
        else:
            M = interpolate_transform(op[1], s)
        out = M @ out
    return out


def interpolate_transform(M, s):
    """The affine map a fraction `s` of the way from the identity to M (4, 4).

    ``M = [R S | t]`` (polar decomposition of its linear part): ``exp(s log R)``,
    ``(1 - s) I + s S`` and ``s t``; s = 1 gives M back, s = 0 the identity.
    """
    from ..geometry.rotations import polar, rotation_exp, rotation_log

    M = np.asarray(M, dtype=np.float64)
    if s == 1.0:
        return M.copy()
    R, S = polar(M[None, :3, :3])
    Rs = rotation_exp(s * rotation_log(R))[0]
    out = np.eye(4)
    out[:3, :3] = Rs @ ((1 - s) * np.eye(3) + s * S[0])
    out[:3, 3] = s * M[:3, 3]
    return out


def survey_handles(status, M, n, path=""):
    """Handles of the survey's format: a status per vertex (0 fixed, 1 free, 2 handle) and the
    handle's 4x4 transform, for a mesh of `n` vertices."""
    st = np.asarray(status, dtype=np.float64)
    if len(st) != n:
        raise InputError(f"has {len(st)} vertex statuses, the mesh has {n} vertices", path)
    if not np.isin(st, (0, 1, 2)).all():
        raise InputError("statuses must be 0 (fixed), 1 (free) or 2 (handle)", path)
    M = check_affine(np.asarray(M, dtype=np.float64), path)
    handle = np.flatnonzero(st == 2)
    if not len(handle):
        raise InputError("no handle vertex (status 2)", path)
    return Handles(fixed=np.flatnonzero(st == 0), groups=[(handle, [("matrix", M)])], source=path)


def check_affine(M, path=""):
    """Raise InputError unless M is a finite 4x4 affine matrix (last row 0 0 0 1, invertible)."""
    M = np.asarray(M, dtype=np.float64)
    if M.shape != (4, 4) or not np.isfinite(M).all():
        raise InputError("transform must be a finite 4x4 matrix", path)
    if not np.allclose(M[3], [0, 0, 0, 1], atol=1e-9):
        raise InputError(f"transform is not affine (last row {M[3].tolist()}, expected [0, 0, 0, 1])", path)
    if abs(np.linalg.det(M[:3, :3])) < 1e-12:
        raise InputError("transform is singular (it flattens the handle)", path)
    return M


def _vec(x, name, path, size=3):
    try:
        v = np.asarray(x, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        v = np.zeros(0)
    if len(v) != size or not np.isfinite(v).all():
        raise InputError(f"{name} must be {size} finite numbers, got {x!r}", path)
    return v


def _number(x, name, path):
    """A finite float from a JSON/YAML number (not a bool, a string or null)."""
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not np.isfinite(float(x)):
        raise InputError(f"{name} must be a finite number, got {x!r}", path)
    return float(x)


def _integer(x, name, path):
    """An int from a JSON/YAML integer (a float only when it is a whole number)."""
    if isinstance(x, float) and np.isfinite(x) and x == int(x):
        x = int(x)
    if isinstance(x, bool) or not isinstance(x, int):
        raise InputError(f"{name} must be an integer, got {x!r}", path)
    return x


def _ids(arg, n, path):
    """Vertex ids (unique, sorted) from a list of integers, each checked against n before any
    array is built (an id of 1e30 is out of range, not an overflow)."""
    items = arg if isinstance(arg, list) else [arg]
    ids = [_integer(x, "a vertex id", path) for x in items]
    bad = [i for i in ids if not 0 <= i < n]
    if bad:
        raise InputError(f"vertex id {bad[0]} out of range (the mesh has {n} vertices)", path)
    return np.unique(np.asarray(ids, dtype=np.int64))


def select(V, spec, path=""):
    """Vertex ids (sorted) chosen by one selector (see the module docstring)."""
    if not isinstance(spec, dict) or len(spec) != 1:
        raise InputError(f"a selector is one of ids, box, sphere, halfspace, nearest; got {spec!r}", path)
    (kind, arg), = spec.items()
    n = len(V)
    if kind == "ids":
        return _ids(arg, n, path)
    if kind not in ("box", "sphere", "halfspace", "nearest"):
        raise InputError(f"unknown selector {kind!r} (use ids, box, sphere, halfspace or nearest)", path)
    if not isinstance(arg, dict):
        raise InputError(f"{kind} needs an object of parameters, got {arg!r}", path)
    if kind == "box":
        lo, hi = _vec(arg.get("min"), "box min", path), _vec(arg.get("max"), "box max", path)
        return np.flatnonzero(((V >= lo) & (V <= hi)).all(axis=1))
    if kind == "sphere":
        c = _vec(arg.get("center"), "sphere center", path)
        r = _number(arg.get("radius"), "sphere radius", path)
        if not r > 0:
            raise InputError("sphere radius must be positive", path)
        return np.flatnonzero(np.linalg.norm(V - c, axis=1) <= r)
    if kind == "halfspace":
        p, nrm = _vec(arg.get("point"), "halfspace point", path), _vec(arg.get("normal"), "halfspace normal", path)
        return np.flatnonzero((V - p) @ nrm >= 0)
    if kind == "nearest":
        p = _vec(arg.get("point"), "nearest point", path)
        k = _integer(arg.get("count", 1), "nearest count", path)
        if not 1 <= k <= n:
            raise InputError(f"nearest count must be within 1..{n}", path)
        return np.sort(np.argsort(np.linalg.norm(V - p, axis=1), kind="stable")[:k])
    raise InputError(f"unknown selector {kind!r} (use ids, box, sphere, halfspace or nearest)", path)


def transform(spec, path=""):
    """The operations (see `Handles.groups`) of one transform or a list of them."""
    if isinstance(spec, list):
        return [op for sp in spec for op in transform(sp, path)]
    if not isinstance(spec, dict):
        raise InputError(f"a transform is translate, rotate, scale or matrix; got {spec!r}", path)
    if "translate" in spec:
        return [("translate", _vec(spec["translate"], "translate", path))]
    if "rotate" in spec:
        r = spec["rotate"]
        if not isinstance(r, dict):
            raise InputError("rotate needs axis, angle (degrees) and optionally center", path)
        a = _vec(r.get("axis"), "rotate axis", path)
        if np.linalg.norm(a) == 0:
            raise InputError("rotate axis must not be zero", path)
        ang = _number(r.get("angle"), "rotate angle (degrees)", path)
        c = _vec(r.get("center", [0, 0, 0]), "rotate center", path)
        return [("rotate", a / np.linalg.norm(a), np.radians(ang), c)]
    if "scale" in spec:
        try:
            sc = np.broadcast_to(np.asarray(spec["scale"], dtype=np.float64), (3,)).copy()
        except (TypeError, ValueError):
            sc = np.zeros(3)
        if not (np.isfinite(sc).all() and (sc != 0).all()):
            raise InputError("scale must be a non-zero number or three", path)
        if not (np.abs(sc) >= 1e-6).all() or not (np.abs(sc) <= 1e6).all():
            # the same bound as a matrix's (det >= 1e-12 for a uniform scale 1e-4 and up)
            raise InputError(f"scale {sc.tolist()} is singular or huge (each factor must be within 1e-6 .. 1e6)", path)
        return [("scale", sc, _vec(spec.get("center", [0, 0, 0]), "scale center", path))]
    if "matrix" in spec:
        try:
            M = np.asarray(spec["matrix"], dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError("matrix must be 4x4 numbers", path) from None
        return [("matrix", check_affine(M, path))]
    raise InputError(f"unknown transform {list(spec)!r} (use translate, rotate, scale or matrix)", path)


def build_handles(spec, V):
    """Handles for rest positions V (n, 3) from a parsed handle file (`uvtool.io.handles`).

    Raises
    ------
    InputError
        Bad selector or transform, ids out of range, an empty handle, statuses that do not
        fit the mesh.
    """
    V = np.asarray(V, dtype=np.float64)
    path = spec.source
    if spec.status is not None:
        return survey_handles(spec.status, spec.matrix, len(V), spec.status_source)
    doc = spec.document
    if not isinstance(doc, dict):
        raise InputError("expected an object with 'fixed' and 'handles'", path)
    unknown = set(doc) - {"fixed", "handles", "weight"}
    if unknown:
        raise InputError(f"unknown keys {sorted(unknown)} (use fixed, handles, weight)", path)
    fixed_specs = doc.get("fixed", [])
    fixed_specs = fixed_specs if isinstance(fixed_specs, list) else [fixed_specs]
    fixed = np.unique(np.concatenate([select(V, s, path) for s in fixed_specs] + [np.zeros(0, dtype=np.int64)]))
    groups = []
    hs = doc.get("handles", [])
    if not isinstance(hs, list) or not hs:
        raise InputError("'handles' must be a non-empty list", path)
    for k, h in enumerate(hs):
        if not isinstance(h, dict) or "select" not in h or "transform" not in h:
            raise InputError(f"handle {k} needs 'select' and 'transform'", path)
        sel = h["select"] if isinstance(h["select"], list) else [h["select"]]
        ids = np.unique(np.concatenate([select(V, s, path) for s in sel]))
        if not len(ids):
            raise InputError(f"handle {k} selects no vertex", path)
        groups.append((ids, transform(h["transform"], path)))
    allh = np.concatenate([g for g, _ in groups])
    if len(np.unique(allh)) < len(allh):
        raise InputError("a vertex is in two handles", path)
    fixed = np.setdiff1d(fixed, allh)
    weight = doc.get("weight")
    if weight is not None and not (isinstance(weight, (int, float)) and np.isfinite(weight) and weight > 0):
        raise InputError(f"weight must be a positive number, got {weight!r}", path)
    return Handles(fixed=fixed.astype(np.int64), groups=groups, weight=None if weight is None else float(weight),
                   source=path)
