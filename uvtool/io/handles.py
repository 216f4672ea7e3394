"""Reading deformation handle files into a plain spec (`HandleFile`); what the spec means
(selectors, transforms) is `uvtool.deform.handles.build_handles`'s.

Two formats: the Botsch and Sorkine 2008 survey's ``NAME.sel`` (one status per vertex after
``#`` comment lines) with ``NAME.def`` (a 4x4 matrix) beside it, and JSON or YAML documents
(YAML through ``safe_load``).
"""

import json
import os
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .formats import extension


@dataclass
class HandleFile:
    """A parsed handle file.

    Attributes
    ----------
    source : str
        The path given.
    status : (n,) float64 or None
        Survey format: the status of each vertex (0 fixed, 1 free, 2 handle), as read.
    matrix : (4, 4) float64 or None
        Survey format: the handle's transform, as read.
    status_source : str or None
        Survey format: the ``.sel`` file.
    document : object or None
        JSON/YAML format: the parsed document.
    """

    source: str
    status: np.ndarray = None
    matrix: np.ndarray = None
    status_source: str = None
    document: object = None


def _numbers(lines, path):
    rows = []
    for ln in lines:
        t = ln.split("#", 1)[0].strip()
        if t:
            try:
                rows.append([float(x) for x in t.split()])
            except ValueError:
                raise InputError(f"not a number: {t[:40]!r}", path) from None
    return rows


def _read_sel_def(path):
    base, _ = os.path.splitext(path)
    sel, dfn = base + ".sel", base + ".def"
    for p in (sel, dfn):
        if not os.path.isfile(p):
            raise InputError("file not found (a .sel needs its .def beside it, and the reverse)", p)
    try:
        with open(sel) as fh:
            status = _numbers(fh, sel)
        with open(dfn) as fh:
            rows = _numbers(fh, dfn)
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {exc}", path) from None
    st = np.array([r[0] for r in status if len(r) == 1], dtype=np.float64)
    if len(st) != len(status):
        raise InputError("expected one status per line", sel)
    M = np.array(rows, dtype=np.float64) if rows and len({len(r) for r in rows}) == 1 else np.zeros((0, 0))
    if M.shape != (4, 4):
        raise InputError(f"expected a 4x4 matrix, got shape {M.shape}", dfn)
    return HandleFile(source=path, status=st, matrix=M, status_source=sel)


def _load_document(path):
    try:
        with open(path) as fh:
            text = fh.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {exc}", path) from None
    if extension(path) in (".yaml", ".yml"):
        import yaml

        try:
            return yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise InputError(f"invalid YAML: {str(exc).splitlines()[0]}", path) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"invalid JSON: {exc}", path) from None


def read_handle_file(path):
    """Parse a ``.sel``/``.def`` pair (pass either) or a JSON/YAML handle document.

    Returns
    -------
    HandleFile

    Raises
    ------
    InputError
        Missing or unreadable file, malformed numbers, JSON or YAML.
    """
    path = os.fspath(path)
    if extension(path) in (".sel", ".def"):
        return _read_sel_def(path)
    if not os.path.isfile(path):
        raise InputError("file not found", path)
    return HandleFile(source=path, document=_load_document(path))
