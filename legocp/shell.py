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
    One binary erosion by the cube (separable: three 1-D erosions), O(cells).
    """
    from scipy import ndimage

    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise ValueError(f"the shell thickness K must be a whole number >= 1, got {k!r}")
    voxels = np.asarray(voxels, dtype=bool)
    interior = voxels
    # The cube is separable, so eroding along each axis in turn equals one cube erosion;
    # border_value=0 makes the outside of the grid count as empty.
    for axis in range(3):
        size = [1, 1, 1]
        size[axis] = 2 * int(k) + 1
        interior = ndimage.binary_erosion(interior, structure=np.ones(size, dtype=bool),
                                          border_value=0)
    return voxels & ~interior, interior
