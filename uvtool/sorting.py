"""Sorting helpers for mesh index arrays.

Keys built from face lists (edge keys, sparse-pattern keys) come in long ordered
runs, because neighbouring faces share vertices. NumPy's stable sort (timsort)
finds those runs, and on such keys it is several times faster than the default
introsort that `np.unique` uses (docs/benchmarks.md).
"""

import numpy as np


def unique_inverse(key):
    """Sorted unique values of an int array and the index of each element among them.

    The same result as ``np.unique(key, return_inverse=True)`` (inverse flattened),
    computed with a stable argsort.

    Parameters
    ----------
    key : (k,) int64

    Returns
    -------
    uniq : (u,) int64
    inverse : (k,) int64
        ``uniq[inverse] == key``.
    """
    key = np.asarray(key).ravel()
    if len(key) == 0:
        return key.copy(), np.zeros(0, dtype=np.int64)
    order = np.argsort(key, kind="stable")
    sk = key[order]
    first = np.empty(len(sk), dtype=bool)
    first[0] = True
    np.not_equal(sk[1:], sk[:-1], out=first[1:])
    inverse = np.empty(len(key), dtype=np.int64)
    inverse[order] = np.cumsum(first) - 1
    return sk[first], inverse


def unique_rows_inverse(X):
    """Sorted unique rows of a 2D array and the index of each row among them.

    The result of ``np.unique(X, axis=0, return_inverse=True)`` (inverse flattened), by one
    `np.lexsort` over the columns instead of a sort of the rows as structured values (several
    times faster on float coordinates). Rows equal under ``==`` (so ``-0.0`` and ``0.0``) merge.

    Parameters
    ----------
    X : (k, d) array

    Returns
    -------
    uniq : (u, d)
    inverse : (k,) int64
        ``uniq[inverse] == X``.
    """
    X = np.asarray(X)
    if len(X) == 0:
        return X.copy(), np.zeros(0, dtype=np.int64)
    order = np.lexsort(X.T[::-1])
    sk = X[order]
    first = np.empty(len(sk), dtype=bool)
    first[0] = True
    np.any(sk[1:] != sk[:-1], axis=1, out=first[1:])
    inverse = np.empty(len(X), dtype=np.int64)
    inverse[order] = np.cumsum(first) - 1
    return sk[first], inverse
