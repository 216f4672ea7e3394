"""Image files through OpenImageIO: atomic writes of float RGB images, reads for checks.

The format follows the extension. 8-bit formats (PNG, JPEG, TIFF) get ``rint(255 x)``; EXR
keeps float32 values. A temporary file beside the target is written, then renamed over it,
so a failure never leaves a partial image.
"""

import os

import numpy as np

from ..errors import InputError, ProcessingError
from .formats import IMAGE_FORMATS, extension
from .atomic import atomic_path, check_output_path


def check_image_path(path):
    """Raise InputError unless `path` has an image extension and a writable folder."""
    ext = extension(path)
    if ext not in IMAGE_FORMATS:
        raise InputError(f"unknown image format {ext or '(no extension)'!r} "
                         f"(use {', '.join(IMAGE_FORMATS)})", path)
    check_output_path(path)
    return ext


def to_uint8(img):
    """Float image in [0, 1] to uint8 by rounding (values outside are clamped)."""
    return np.rint(np.clip(np.asarray(img, dtype=np.float64), 0.0, 1.0) * 255.0).astype(np.uint8)


def write_image(path, img):
    """Write an image atomically; the format follows the extension.

    Parameters
    ----------
    path : str or path-like
    img : (h, w, c) float in [0, 1] or uint8, c in {1, 3, 4}; or (h, w)

    Raises
    ------
    InputError
        Unknown extension, missing folder.
    ProcessingError
        OpenImageIO failed to write.
    """
    import OpenImageIO as oiio

    path = os.fspath(path)
    ext = check_image_path(path)
    a = np.asarray(img)
    if a.ndim == 2:
        a = a[..., None]
    if IMAGE_FORMATS[ext]:
        data = a if a.dtype == np.uint8 else to_uint8(a)
        fmt = oiio.UINT8
    else:
        data = (a / 255.0 if a.dtype == np.uint8 else a).astype(np.float32)
        fmt = oiio.FLOAT
    data = np.ascontiguousarray(data)
    h, w, c = data.shape
    out = oiio.ImageOutput.create(path)  # chooses the format plugin by the final name
    if out is None:
        raise ProcessingError(f"OpenImageIO cannot write this format: {oiio.geterror()}", path)
    with atomic_path(path, suffix=ext) as tmp:
        spec = oiio.ImageSpec(w, h, c, fmt)
        if ext in (".jpg", ".jpeg"):
            spec.attribute("Compression", "jpeg:92")
        ok = out.open(tmp, spec) and out.write_image(data)
        ok = out.close() and ok
        if not ok:
            raise ProcessingError(f"writing the image failed: {out.geterror() or oiio.geterror()}", path)


def read_image(path):
    """Read an image as an array (h, w, c), uint8 for 8-bit files, float32 otherwise."""
    import OpenImageIO as oiio

    path = os.fspath(path)
    if not os.path.isfile(path):
        raise InputError("no such file", path)
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise InputError(f"cannot read image: {oiio.geterror()}", path)
    try:
        spec = inp.spec()
        fmt = oiio.UINT8 if spec.format == oiio.UINT8 else oiio.FLOAT
        data = inp.read_image(fmt)
    finally:
        inp.close()
    return np.asarray(data).reshape(spec.height, spec.width, spec.nchannels)
