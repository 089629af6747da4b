"""numpy helpers a command's start-up makes worth having.

:func:`unique` is ``np.unique(a)`` / ``np.unique(a, axis=0)`` (sorted distinct values or
rows, nothing else returned) by a sort: numpy's own ``unique`` asks ``np.ma.is_masked``
first, and so imports ``numpy.ma`` (about 13 ms of CPU, once a process) in a command that
uses no masked array.

Examples
--------
>>> import numpy as np
>>> unique(np.array([3, 1, 3, 2])).tolist()
[1, 2, 3]
>>> unique(np.array([[1, 2], [0, 5], [1, 2]]), axis=0).tolist()
[[0, 5], [1, 2]]
"""

from __future__ import annotations

import numpy as np

__all__ = ["unique"]


def unique(a, axis: int | None = None) -> np.ndarray:
    """The sorted distinct values of ``a`` (flattened), or with ``axis=0`` the distinct
    rows of a 2-D ``a`` in lexicographic order: ``np.unique(a)`` and ``np.unique(a,
    axis=0)`` for arrays without NaN, without importing ``numpy.ma``."""
    a = np.asarray(a)
    if axis is None:
        s = np.sort(a, axis=None)
        if len(s) < 2:
            return s
        keep = np.empty(len(s), dtype=bool)
        keep[0] = True
        np.not_equal(s[1:], s[:-1], out=keep[1:])
        return s[keep]
    if axis != 0 or a.ndim != 2:
        raise ValueError("unique: axis must be None, or 0 with a 2-D array")
    if len(a) < 2:
        return a.copy()
    s = a[np.lexsort(a.T[::-1])]
    keep = np.empty(len(s), dtype=bool)
    keep[0] = True
    np.any(s[1:] != s[:-1], axis=1, out=keep[1:])
    return s[keep]
