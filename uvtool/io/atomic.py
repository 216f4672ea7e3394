"""Atomic file writes: a temporary file beside the target, flushed to disk and renamed over it
only on success, so that a failure never leaves a partial file at the target's path.

Inside `output_transaction` the renames wait for the end of the block: all the files a command
writes appear together, or (on any failure) none of them does.
"""

import contextlib
import contextvars
import os
import tempfile

from ..errors import InputError


def check_output_path(path):
    """Raise InputError unless `path` can be written: its folder exists and it is not a folder."""
    path = os.fspath(path)
    if os.path.isdir(path):
        raise InputError("output path is a directory", path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise InputError("output folder does not exist", path)


@contextlib.contextmanager
def atomic_path(path, suffix=".tmp"):
    """A temporary path beside `path`, renamed over `path` when the block succeeds.

    The block writes the file at the yielded path (by any means: a library that wants a
    file name, say); on any failure the temporary file is removed and `path` is untouched.
    `suffix` ends the temporary name (some writers choose the format by it).
    """
    path = os.fspath(path)
    check_output_path(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=suffix, dir=folder)
    os.close(fd)
    try:
        yield tmp
        _sync(tmp)
        os.chmod(tmp, 0o644)
        pending = _PENDING.get()
        if pending is None:
            os.replace(tmp, path)
        else:
            pending.append((tmp, path))
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _sync(path):
    """Flush a written file to the disk (a full disk shows here, not after the rename)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


#: the (temporary, target) pairs of the innermost `output_transaction`, or None
_PENDING = contextvars.ContextVar("uvtool_pending_outputs", default=None)


@contextlib.contextmanager
def output_transaction():
    """Files written by `atomic_path` in the block are renamed into place only when the block
    succeeds, all together; on any failure every temporary file is removed and no target is
    touched. Nested blocks commit their own files when they end."""
    pending = []
    token = _PENDING.set(pending)
    try:
        yield
    except BaseException:
        _PENDING.reset(token)
        for tmp, _ in pending:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        raise
    _PENDING.reset(token)
    for tmp, path in pending:
        os.replace(tmp, path)


@contextlib.contextmanager
def atomic_write(path, mode="w"):
    """Open a temporary file beside `path`; rename it over `path` only on success.

    A failure inside the block removes the temporary file, so no partial output
    is ever left at `path`.
    """
    with atomic_path(path) as tmp:
        with open(tmp, mode) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
