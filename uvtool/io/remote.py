"""Files named by fsspec URLs (``s3://``, ``gs://``, ``file://``...) beside plain paths.

`uvtool batch` reads and writes object stores so that workers on other machines see the same
files: a job's URL inputs are fetched to a local folder, the job runs on local paths, and its
outputs are committed to their URLs only when it succeeds, each written under a temporary
name first and then moved over the target (a rename on a filesystem, a copy-commit on an
object store), so that a failed or killed job never leaves a partial object at its URL.
fsspec (a dependency of the ``cluster`` extra) is imported only when a URL is used.
"""

import contextlib
import os
import uuid

from ..errors import InputError, OutputError


def is_url(path):
    """True for an fsspec URL (``PROTOCOL://...``), False for a plain path."""
    return "://" in os.fspath(path)


def _fs(url):
    try:
        import fsspec
    except ImportError:
        raise InputError("URLs need fsspec: pip install 'uvtool[cluster]'", url) from None
    try:
        return fsspec.core.url_to_fs(url)
    except (ImportError, ValueError) as exc:  # an unknown protocol, or its package missing (s3fs, gcsfs)
        raise InputError(f"cannot open URL: {exc}", url) from None


def modified(path):
    """Modification time of a file or URL, in seconds since the epoch; OSError when missing."""
    if not is_url(path):
        return os.path.getmtime(path)
    fs, p = _fs(path)
    try:
        return fs.modified(p).timestamp()
    except FileNotFoundError:
        raise
    except (NotImplementedError, KeyError, ValueError) as exc:  # a store that keeps no times
        raise OSError(str(exc)) from None


def glob(pattern):
    """The files matching a URL pattern, as URLs (``file:///...``, ``s3://...``)."""
    fs, p = _fs(pattern)
    return [fs.unstrip_protocol(f) for f in fs.glob(p) if fs.isfile(f)]


def read_text(path):
    """The text of a file or URL (OSError when missing)."""
    if not is_url(path):
        with open(path) as fh:
            return fh.read()
    fs, p = _fs(path)
    with fs.open(p, "r") as fh:
        return fh.read()


def fetch(url, local):
    """Copy the file or folder at `url` to the local path `local`."""
    fs, p = _fs(url)
    try:
        fs.get(p, local, recursive=fs.isdir(p))
    except FileNotFoundError:
        raise InputError("file not found", url) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc}", url) from None


def commit(local, url):
    """Put the local file or folder `local` at `url`: under a temporary name, then moved over it."""
    fs, p = _fs(url)
    parent = fs._parent(p)
    tmp = f"{parent}/.{os.path.basename(p.rstrip('/'))}.{uuid.uuid4().hex[:12]}.tmp"
    try:
        fs.makedirs(parent, exist_ok=True)
        fs.put(local, tmp, recursive=os.path.isdir(local))
        if os.path.isdir(local) and fs.exists(p):
            fs.rm(p, recursive=True)  # a folder (morph frames) is replaced whole
        fs.mv(tmp, p, recursive=os.path.isdir(local))
    except OSError as exc:
        with contextlib.suppress(OSError):
            fs.rm(tmp, recursive=True)
        raise OutputError(f"cannot write: {exc}", url) from None


def write_text(path, text):
    """Write `text` to a file (atomically, beside it) or a URL (`commit`)."""
    if not is_url(path):
        from .atomic import atomic_write

        with atomic_write(path) as fh:
            fh.write(text)
        return
    import tempfile

    with tempfile.TemporaryDirectory(prefix="uvtool-") as d:
        local = os.path.join(d, "f")
        with open(local, "w") as fh:
            fh.write(text)
        commit(local, path)


def remove(path):
    """Remove a file or URL; nothing when it is missing."""
    with contextlib.suppress(OSError):
        if is_url(path):
            fs, p = _fs(path)
            fs.rm(p)
        else:
            os.unlink(path)
