"""Atomic file writes: a temporary file beside the target, flushed to disk and renamed over it
only on success, so that a failure never leaves a partial file at the target's path.

Inside `output_transaction` the renames wait for the end of the block: all the files a command
writes appear together, or (on any failure) none of them does.
"""

import contextlib
import contextvars
import os
import stat
import tempfile

from ..errors import InputError, OutputError


def check_output_path(path):
    """Raise InputError unless `path` can be written: its folder exists (as the system resolves
    it: ``missing/../x.obj`` has no folder), is writable, and `path` is not a folder."""
    path = os.fspath(path)
    if path == "":
        raise InputError("empty output path")
    if os.path.isdir(path):
        raise InputError("output path is a directory", path)
    # the folder as written, not normalized: the system resolves "missing/.." through "missing"
    folder = os.path.dirname(path) or os.curdir
    if not os.path.isdir(folder):
        raise InputError("output folder does not exist", path)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError("output folder is not writable", path)
    if os.path.lexists(path) and not os.path.isfile(path):
        raise InputError("output path exists and is not a regular file", path)


def _new_file_mode(path):
    """The mode `path` gets: an existing file's own, else what the umask leaves of 0666."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        return 0o666 & ~_umask()


def _umask():
    mask = os.umask(0)  # the only portable way to read it
    os.umask(mask)
    return mask


def _write_error(exc, path):
    """A write that failed part-way (full disk, file size limit, I/O error) as one line."""
    reason = exc.strerror or type(exc).__name__
    return OutputError(f"cannot write: {reason}", path)


@contextlib.contextmanager
def atomic_path(path, suffix=".tmp"):
    """A temporary path beside `path`, renamed over `path` when the block succeeds.

    The block writes the file at the yielded path (by any means: a library that wants a
    file name, say); on any failure the temporary file is removed and `path` is untouched.
    `suffix` ends the temporary name (some writers choose the format by it).
    """
    path = os.fspath(path)
    check_output_path(path)
    folder = os.path.dirname(path) or os.curdir
    try:
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=suffix, dir=folder)
        os.close(fd)
    except OSError as exc:
        raise _write_error(exc, path) from None
    try:
        try:
            yield tmp
            _sync(tmp)
            os.chmod(tmp, _new_file_mode(path))
        except OSError as exc:  # a writer's OSError is about the file it writes
            raise _write_error(exc, path) from None
        pending = _PENDING.get()
        if pending is None:
            _replace(tmp, path)
        else:
            pending.append((tmp, path))
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _replace(tmp, path):
    try:
        os.replace(tmp, path)
    except OSError as exc:
        raise _write_error(exc, path) from None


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
    try:
        for k, (tmp, path) in enumerate(pending):
            _replace(tmp, path)
    except BaseException:
        for tmp, _ in pending[k:]:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        raise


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
