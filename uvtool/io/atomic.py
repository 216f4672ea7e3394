"""Atomic file writes: a temporary file beside the target, renamed over it only on success,
so that a failure never leaves a partial file at the target's path."""

import contextlib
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
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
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
