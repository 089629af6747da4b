"""Placements and vertical runs: the building blocks of every CP-SAT model in legocp.

A *placement* is a legal footprint at a position of a layer, all of whose cells lie in a
given mask: a row ``(x, y, z, sx, sy)`` like a brick row.

A *run* is a maximal vertical chain of filled voxels. Every filled voxel is covered exactly
once, so the bricks covering one run are always attached to each other, and a layout is
connected exactly when the graph of runs is, two runs being joined when a brick covers
voxels of both. That graph is tiny next to the graph of placement pairs.

Examples
--------
>>> import numpy as np
>>> mask = np.ones((2, 2, 1), dtype=bool)
>>> p = enumerate_placements(mask)
>>> sorted(map(tuple, p[:, 3:].tolist()))   # 4 1x1, 2+2 1x2, one 2x2
[(1, 1), (1, 1), (1, 1), (1, 1), (1, 2), (1, 2), (2, 1), (2, 1), (2, 2)]
>>> vox = np.zeros((1, 1, 4), dtype=bool); vox[0, 0, [0, 1, 3]] = True
>>> run_ids(vox)[0, 0].tolist()
[0, 0, -1, 1]
"""

from __future__ import annotations

import numpy as np

from ..bricks import FOOTPRINTS
from ..layout import expand_cells

__all__ = ["enumerate_placements", "colour_legal", "single_label", "run_ids", "never_attachable",
           "whole_island"]


def enumerate_placements(mask: np.ndarray, footprints=FOOTPRINTS,
                         labels: np.ndarray | None = None) -> np.ndarray:
    """All placements of ``footprints`` whose cells lie in ``mask``: ``(m, 5) int32`` rows.

    A summed-area table over x and y, for all layers at once, tells in O(1) per position
    whether an sx-by-sy box is full.

    ``labels`` (an int grid of the mask's shape, -1 = any colour, >= 0 a colour class;
    or a ``uint64`` grid of allowed-colour masks, :mod:`legocp.colour.masks`) keeps only
    the placements whose cells allow a common colour (for labels: cover at most one class
    >= 0), so that one brick has one colour. None imposes nothing and costs nothing.

    >>> lab = np.array([[[0], [1]], [[-1], [-1]]], dtype=np.int32)
    >>> len(enumerate_placements(np.ones((2, 2, 1), bool))), len(enumerate_placements(
    ...     np.ones((2, 2, 1), bool), labels=lab))   # no 2x2, no 1x2 across classes 0|1
    (9, 7)
    """
    m = np.asarray(mask, dtype=np.int32)
    X, Y, Z = m.shape
    sat = np.zeros((X + 1, Y + 1, Z), dtype=np.int32)
    sat[1:, 1:] = m.cumsum(0).cumsum(1)
    out = []
    for sx, sy in footprints:
        if sx > X or sy > Y:
            continue
        full = (sat[sx:, sy:] - sat[:-sx, sy:] - sat[sx:, :-sy] + sat[:-sx, :-sy]) == sx * sy
        pos = np.argwhere(full)
        if len(pos):
            out.append(np.column_stack([pos, np.full((len(pos), 2), (sx, sy))]))
    if not out:
        return np.zeros((0, 5), dtype=np.int32)
    rows = np.concatenate(out).astype(np.int32)
    if labels is not None:
        rows = rows[colour_legal(rows, labels)]
    return rows


def colour_legal(rows: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """``(m,) bool``: placements whose cells allow a common colour: the AND of their
    masks is not zero (a mask grid), or they carry at most one label >= 0 (a label grid)."""
    from ..colour.masks import cell_and, is_masks

    if is_masks(labels):
        return cell_and(rows, labels) != 0
    return single_label(rows, labels)


def single_label(rows: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """``(m,) bool``: placements whose cells carry at most one label >= 0 (-1 is free)."""
    if len(rows) == 0:
        return np.zeros(0, dtype=bool)
    _, x, y, z = expand_cells(rows)
    v = np.asarray(labels)[x, y, z].astype(np.int64)
    start = np.concatenate([[0], np.cumsum(rows[:, 3].astype(np.int64) * rows[:, 4])[:-1]])
    # expand_cells lists each placement's cells together: reduce per placement
    hi = np.maximum.reduceat(v, start)
    lo = np.minimum.reduceat(np.where(v < 0, hi[np.repeat(np.arange(len(rows)),
                                                           rows[:, 3] * rows[:, 4])], v), start)
    return (hi < 0) | (lo == hi)


def run_ids(voxels: np.ndarray) -> np.ndarray:
    """Run index per filled voxel (-1 elsewhere); runs numbered in C order of their bottom."""
    v = np.asarray(voxels, dtype=bool)
    start = v.copy()
    start[:, :, 1:] &= ~v[:, :, :-1]
    ids = np.cumsum(start.ravel()).reshape(v.shape).astype(np.int32) - 1
    ids[~v] = -1
    return ids


def never_attachable(voxels: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``(m,) bool``: placements with no filled voxel directly above or below any cell.

    Such a brick is a component of its own in every layout that uses it.
    """
    v = np.asarray(voxels, dtype=bool)
    idx, x, y, z = expand_cells(rows)
    # looked up at the placements' cells only: a window must not pay for the whole grid
    top = v.shape[2] - 1
    support = (v[x, y, np.minimum(z + 1, top)] & (z < top)) | (v[x, y, np.maximum(z - 1, 0)]
                                                                & (z > 0))
    touched = np.bincount(idx, weights=support, minlength=len(rows))
    return touched == 0


def whole_island(voxels: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``(m,) bool``: placements whose cells are a whole voxel island of ``voxels``.

    True when no filled voxel lies directly above or below any cell, nor beside the
    footprint in its layer (4-neighbours): the brick is then an island alone, a
    component of its own that no layout can avoid, so :func:`never_attachable` must not
    drop it (a whole model of a shape with such an island would have no layout). Looked
    up at the cells around each placement only.

    >>> v = np.zeros((4, 1, 1), bool); v[:2] = True
    >>> whole_island(v, np.array([[0, 0, 0, 2, 1], [0, 0, 0, 1, 1]])).tolist()
    [True, False]
    """
    v = np.asarray(voxels, dtype=bool)
    b = np.asarray(rows, dtype=np.int64).reshape(-1, 5)
    alone = never_attachable(v, b)
    if not alone.any():
        return alone
    c = b[alone]
    # the footprint grown by one cell along x, and along y: their cells outside the
    # footprint are its 4-neighbours in the layer
    grown = np.concatenate([c + [-1, 0, 0, 2, 0], c + [0, -1, 0, 0, 2]])
    idx, x, y, z = expand_cells(grown)
    idx = idx % len(c)
    own = c[idx]
    outside = ((x < own[:, 0]) | (x >= own[:, 0] + own[:, 3])
               | (y < own[:, 1]) | (y >= own[:, 1] + own[:, 4]))
    inside_grid = (x >= 0) & (y >= 0) & (x < v.shape[0]) & (y < v.shape[1])
    look = outside & inside_grid
    filled = np.zeros(len(idx), dtype=bool)
    filled[look] = v[x[look], y[look], z[look]]
    out = alone.copy()
    out[alone] = np.bincount(idx, weights=filled, minlength=len(c)) == 0
    return out
