"""2D drawing on float RGB images: segments, text, colour bars, downsampling, tiling.

Segments are drawn by dense point sampling (vectorized, in blocks of bounded size); text
goes through Pillow's built-in scalable font (no font files needed). Images are
``(h, w, 3)`` float arrays in [0, 1], row 0 at the top.
"""

import numpy as np

from .colors import colormap_lut

#: segment samples drawn at once
_SAMPLES = 1 << 20


def segment_mask(P0, P1, height, width, thickness=1):
    """Pixels touched by line segments, as a boolean image.

    Parameters
    ----------
    P0, P1 : (k, 2) float64
        Segment ends in pixel coordinates (x right, y down; pixel (i, j) spans
        [i, i+1] x [j, j+1]).
    height, width : int
    thickness : int
        Side of the square stamp in pixels.

    Returns
    -------
    (height, width) bool
    """
    mask = np.zeros((height, width), dtype=bool)
    P0 = np.asarray(P0, dtype=np.float64).reshape(-1, 2)
    P1 = np.asarray(P1, dtype=np.float64).reshape(-1, 2)
    ok = np.isfinite(P0).all(axis=1) & np.isfinite(P1).all(axis=1)
    P0, P1 = P0[ok], P1[ok]
    if not len(P0):
        return mask
    D = P1 - P0
    # two samples per pixel of length: every pixel the segment crosses gets one
    n = np.ceil(2 * np.abs(D).max(axis=1)).astype(np.int64) + 1
    n = np.minimum(n, 4 * (height + width))
    off = np.arange(thickness) - (thickness - 1) / 2.0
    flat = mask.reshape(-1)
    # segments in groups of about _SAMPLES samples: memory stays bounded (a fan's long
    # spokes have millions), and the blocks stay in cache
    start = np.cumsum(n) - n
    cuts = np.unique(np.searchsorted(start, np.arange(0, start[-1] + n[-1], _SAMPLES)))
    for g0, g1 in zip(cuts, np.r_[cuts[1:], len(n)]):
        cnt = n[g0:g1]
        seg = np.repeat(np.arange(g0, g1), cnt)
        k = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        t = k / np.maximum(n[seg] - 1, 1)
        Qx = P0[seg, 0] + t * D[seg, 0]
        Qy = P0[seg, 1] + t * D[seg, 1]
        for dx in off:
            i = np.floor(Qx + dx).astype(np.int64)
            for dy in off:
                j = np.floor(Qy + dy).astype(np.int64)
                inside = (i >= 0) & (i < width) & (j >= 0) & (j < height)
                flat[j[inside] * width + i[inside]] = True
    return mask


def downsample(img, factor):
    """Box-filter an image by an integer factor (anti-aliasing of a supersampled render)."""
    if factor == 1:
        return img
    h, w = img.shape[0] // factor, img.shape[1] // factor
    a = img[:h * factor, :w * factor].reshape(h, factor, w, factor, -1)
    out = a.sum(axis=3, dtype=np.float64 if img.dtype == np.float64 else np.float32).sum(axis=1)
    return out / (factor * factor)


def _font(size):
    from PIL import ImageFont

    return ImageFont.load_default(size=max(8, int(size)))


def draw_text(img, text, xy, size, color=(0.0, 0.0, 0.0), anchor="la"):
    """Draw `text` on `img` in place at pixel `xy` (Pillow anchor, default left-ascender)."""
    from PIL import Image, ImageDraw

    h, w = img.shape[:2]
    layer = Image.new("L", (w, h), 0)
    ImageDraw.Draw(layer).text(tuple(round(c) for c in xy), str(text), fill=255,
                               font=_font(size), anchor=anchor)
    a = np.asarray(layer, dtype=np.float64)[..., None] / 255.0
    img[:] = img * (1 - a) + np.asarray(color, dtype=np.float64) * a


def _fmt(x):
    return f"{x:.3g}"


def colorbar(height, width, lo, hi, colormap, label, clipped_low=False, clipped_high=False,
             background=(1.0, 1.0, 1.0)):
    """A vertical colour bar with its value range, as an image (height, width, 3).

    The bar runs from `lo` (bottom) to `hi` (top) on `colormap`; the labels show the end
    values and the middle one, with ``<=`` / ``>=`` where values beyond the range were
    clamped.
    """
    img = np.ones((height, width, 3)) * np.asarray(background, dtype=np.float64)
    fs = max(9, min(height // 30, width // 7))
    top, bottom = int(2.2 * fs), height - int(1.2 * fs)
    x0, x1 = int(0.12 * width), int(0.12 * width) + max(6, width // 5)
    n = max(bottom - top, 2)
    lut = colormap_lut(colormap, 256)
    rows = np.rint(np.linspace(255, 0, n)).astype(np.int64)
    img[top:top + n, x0:x1] = lut[rows][:, None, :]
    img[top - 1:top + n + 1, [x0 - 1, x1]] = 0.0
    img[[top - 1, top + n], x0 - 1:x1 + 1] = 0.0
    draw_text(img, label, (width / 2, 0.4 * fs), fs, anchor="mt")
    tx = x1 + max(3, fs // 3)
    for y, v, pre in ((top, hi, ">= " if clipped_high else ""),
                      (top + n // 2, (lo + hi) / 2, ""),
                      (top + n - 1, lo, "<= " if clipped_low else "")):
        img[y, x1:x1 + max(2, fs // 3)] = 0.0
        draw_text(img, pre + _fmt(v), (tx, y), fs, anchor="lm")
    return img


def legend(height, width, entries, background=(1.0, 1.0, 1.0)):
    """A legend strip: one swatch and caption per ``(colour, text)`` entry, top to bottom."""
    img = np.ones((height, width, 3)) * np.asarray(background, dtype=np.float64)
    fs = max(9, min(height // 22, width // 6))
    # smaller type until the longest caption fits the strip (it was cut at the image's border)
    while fs > 8 and int(0.1 * width) + int(1.4 * fs) + max((_font(fs).getlength(str(t)) for _, t in entries),
                                                           default=0) > 0.98 * width:
        fs -= 1
    y = int(0.6 * fs)
    for color, text in entries:
        img[y:y + fs, int(0.1 * width):int(0.1 * width) + fs] = np.asarray(color, dtype=np.float64)
        draw_text(img, text, (int(0.1 * width) + int(1.4 * fs), y + fs / 2), fs, anchor="lm")
        y += int(1.8 * fs)
    return img


def tile(images, columns):
    """Arrange equally sized images in a grid, row by row (missing tiles stay as the first's corner)."""
    h, w = images[0].shape[:2]
    rows = -(-len(images) // columns)
    out = np.empty((rows * h, columns * w, 3))
    out[:] = images[0][0, 0]
    for k, im in enumerate(images):
        r, c = divmod(k, columns)
        out[r * h:(r + 1) * h, c * w:(c + 1) * w] = im
    return out
