"""Hollow shells: the mandatory shell of a solid and its optional interior.

``--hollow K`` keeps every voxel within Chebyshev distance ``K`` of an empty cell, where
cells outside the grid count as empty. That is Brickr's pre-hollowing rule
(``LegoCloud::preHollow`` keeps a voxel unless its whole ``(2K+1)^3`` neighbourhood is
filled), so results compare one to one with Brickr's hollow mode. The other filled voxels
form the *interior*: a search may use any of them (as supports) or leave them empty.

The two masks are plain boolean arrays of the grid's shape, disjoint, whose union is the
solid.

Examples
--------
>>> import numpy as np
>>> box = np.ones((5, 5, 5), dtype=bool)
>>> shell, interior = hollow(box, 1)
>>> int(shell.sum()), int(interior.sum())  # the 3 x 3 x 3 core is interior
(98, 27)
>>> int(hollow(box, 2)[1].sum())  # only the centre is 2 cells from every empty cell
1
"""

from __future__ import annotations

import numpy as np

__all__ = ["hollow"]


def hollow(voxels: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Split ``voxels`` into ``(shell, interior)`` for a shell of Chebyshev thickness ``k``.

    Parameters
    ----------
    voxels : (X, Y, Z) bool
        The solid.
    k : int
        Shell thickness, ``k >= 1``: a voxel is interior when every cell of the
        ``(2k+1)^3`` cube around it is filled (and inside the grid).

    Returns
    -------
    shell, interior : (X, Y, Z) bool
        Disjoint masks whose union is ``voxels``.

    Notes
    -----
    One erosion by the cube (separable: three 1-D erosions, each a window count of empty
    cells along one axis by a cumulative sum), O(cells), in numpy alone (importing
    ``scipy.ndimage`` costs a quick hollow solve a third of its CPU time).
    """
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise ValueError(f"the shell thickness K must be a whole number >= 1, got {k!r}")
    voxels = np.asarray(voxels, dtype=bool)
    interior = voxels
    k = int(k)
    # The cube is separable, so eroding along each axis in turn equals one cube erosion;
    # the padding makes the outside of the grid count as empty.
    for axis in range(3):
        pad = [(0, 0)] * 3
        pad[axis] = (k + 1, k)  # one more in front: the cumulative sum's zero
        empty = np.cumsum(~np.pad(interior, pad, constant_values=False), axis=axis,
                          dtype=np.int32)
        n = interior.shape[axis]
        hi = np.take(empty, np.arange(2 * k + 1, 2 * k + 1 + n), axis=axis)
        lo = np.take(empty, np.arange(n), axis=axis)
        interior = hi == lo  # no empty cell within k along this axis
    return voxels & ~interior, interior
