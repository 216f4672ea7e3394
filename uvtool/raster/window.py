"""Sliding-window maxima and minima of arrays: the padding tests of atlases.

The maximum of every centred window of ``size`` values along an axis, outside values taken as
``cval``, by the van Herk / Gil-Werman scheme: the array is cut into blocks of ``size``; within
each block a running maximum from the left and one from the right; a window then spans at
most two blocks and its maximum is the right-running maximum at its start and the
left-running one at its end. Three passes, whatever ``size``; short windows take
``log2(size) + 1`` shifted passes instead (`DIRECT`: spans of 1, 2, 4, .. values doubled, a
window the union of two overlapping spans). The same values as
``scipy.ndimage.maximum_filter1d(A, size, axis, mode="constant", cval=cval)`` (tested
against it), without importing ``scipy.ndimage`` (0.15 s and its memory in every process).
A square window is two passes, one per axis, over blocks of rows (`BLOCK_ROWS`).
"""

import numpy as np

#: windows up to this size are taken by doubling, ``log2(size) + 1`` shifted passes (the
#: padding tests: 5 to 17 values), longer ones by the block scheme
DIRECT = 32


def window_max(A, size, axis=-1, cval=0):
    """Maximum over the centred windows of odd `size` along `axis`, `cval` outside; like A."""
    return _window(A, size, axis, cval, np.maximum)


def window_min(A, size, axis=-1, cval=0):
    """Minimum over the centred windows of odd `size` along `axis`, `cval` outside; like A."""
    return _window(A, size, axis, cval, np.minimum)


def square_max(A, size, cval=0):
    """Maximum over centred ``size x size`` windows of a 2D array, `cval` outside."""
    return _square(A, size, cval, window_max)


def square_min(A, size, cval=0):
    """Minimum over centred ``size x size`` windows of a 2D array, `cval` outside."""
    return _square(A, size, cval, window_min)


#: rows of a square filter computed at once (with their margins): the temporaries stay a few MB
BLOCK_ROWS = 256


def square_blocks(A, size, cval=0, kind="max", view=None):
    """`square_max` (or, `kind` "min", `square_min`) of a 2D array, one block of rows at a time.

    For folding the filtered image into a count without holding it whole. `view`, if given,
    maps each block of rows of `A` to the values filtered (`cval` is in those values): a
    second image derived from `A` without holding it whole either.

    Yields
    ------
    a, b : int
        The block's rows ``a:b`` (`BLOCK_ROWS` at a time, in order).
    rows : (b - a, A.shape[1]) array
        The filtered values of those rows.
    """
    A = np.asarray(A)
    window = {"max": window_max, "min": window_min}[kind]
    r = int(size) // 2
    n = A.shape[0]
    for a in range(0, n, BLOCK_ROWS):
        b = min(a + BLOCK_ROWS, n)
        lo, hi = max(a - r, 0), min(b + r, n)
        S = A[lo:hi] if view is None else view(A[lo:hi])
        if a - r < 0 or b + r > n:  # rows outside the array are `cval`
            S = np.concatenate([np.full((lo - (a - r),) + A.shape[1:], cval, S.dtype), S,
                                np.full(((b + r) - hi,) + A.shape[1:], cval, S.dtype)])
        yield a, b, window(window(S, size, 1, cval), size, 0, cval)[r:r + (b - a)]


def _square(A, size, cval, window):
    out = np.empty_like(np.asarray(A))
    for a, b, rows in square_blocks(A, size, cval, "max" if window is window_max else "min"):
        out[a:b] = rows
    return out


def _window(A, size, axis, cval, op):
    A = np.asarray(A)
    size = int(size)
    if size % 2 != 1 or size < 1:
        raise ValueError(f"window size must be odd and positive, not {size}")
    if size == 1 or A.size == 0:
        return A.copy()
    axis = axis % A.ndim
    n, r = A.shape[axis], size // 2

    def along(a, b):  # the index of a slice a:b along the window axis
        return (slice(None),) * axis + (slice(a, b),)

    if size <= DIRECT:
        # doubling (a sparse table): M[i] = op over P[i:i + w] for w = 1, 2, 4, .. up to the
        # largest power of two <= size; a window of `size` is two such overlapping spans.
        # log2(size) + 1 passes over the array in place along its own axis (no transposed copy)
        shape = list(A.shape)
        shape[axis] = n + 2 * r
        M = np.full(shape, cval, dtype=A.dtype)
        M[along(r, r + n)] = A
        w = 1
        while 2 * w <= size:
            L = M.shape[axis]
            M = op(M[along(0, L - w)], M[along(w, L)])
            w *= 2
        return op(M[along(0, n)], M[along(size - w, size - w + n)])
    # the window axis first: the running maxima then combine whole contiguous rows at a time
    X = np.moveaxis(A, axis, 0)
    # padded: r outside values before, then enough after for whole blocks
    total = -(-(n + 2 * r) // size) * size
    P = np.full((total,) + X.shape[1:], cval, dtype=A.dtype)
    P[r:r + n] = X
    B = P.reshape((total // size, size) + X.shape[1:])
    left = op.accumulate(B, axis=1).reshape(P.shape)  # running from each block's start
    right = op.accumulate(B[:, ::-1], axis=1)[:, ::-1].reshape(P.shape)  # to each block's end
    # window [s, s + size - 1] of the padded array: s = i for output i
    out = op(right[:n], left[size - 1:size - 1 + n])
    return np.moveaxis(out, 0, axis)
