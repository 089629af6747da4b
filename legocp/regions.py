"""Voxel islands, the 4-connected regions of layers, their bounding boxes and the voxels
of an island in a box: the region helpers that the prover (:mod:`legocp.prove`), the
certificates and the bounds (:mod:`legocp.bounds`) share. A low room that imports only
the compiled kernels, so none of them imports another for these.

The labellings are those of ``scipy.ndimage.label`` (the same numbers: regions by their
first cell in C order) and the boxes those of ``scipy.ndimage.find_objects``, computed by
a compiled union-find (``legocp/_kernels.c``) so that a solve does not import
``scipy.ndimage`` (about 0.1 s of start-up) for them.

Examples
--------
>>> import numpy as np
>>> vox = np.zeros((3, 1, 1), dtype=bool); vox[[0, 2], 0, 0] = True
>>> n, labels = island_labels(vox)
>>> n, labels[:, 0, 0].tolist(), region_voxels(labels, 2, (0, 3, 0, 1, 0, 1)).tolist()
(2, [1, 0, 2], [[2, 0, 0]])
"""

from __future__ import annotations

import numpy as np

from . import _kernels

__all__ = ["Box", "island_labels", "layer_labels", "bounding_boxes", "region_voxels"]

Box = tuple[int, int, int, int, int, int]  # x0, x1, y0, y1, z0, z1 (half-open)


def _label(voxels: np.ndarray, layer_only: bool) -> tuple[int, np.ndarray]:
    grid = np.ascontiguousarray(voxels, dtype=bool)
    shape3 = grid.shape + (1,) * (3 - grid.ndim)
    labels = np.empty(grid.shape, dtype=np.int32)
    n = _kernels.label_grid(grid.view(np.uint8), shape3, layer_only, labels)
    return int(n), labels


def island_labels(voxels: np.ndarray) -> tuple[int, np.ndarray]:
    """6-connected islands: ``(count, labels)``, labels ``int32`` of the grid's shape, 0 on
    empty cells and 1..count on filled ones."""
    return _label(voxels, layer_only=False)


def layer_labels(voxels: np.ndarray) -> tuple[int, np.ndarray]:
    """The 4-connected regions of every layer (z) of a 3-D grid, or of one 2-D layer, in
    one labelling (no region spans two layers): ``(count, labels)`` as
    :func:`island_labels`.

    >>> layer = np.array([[1, 0, 1], [1, 0, 0]], dtype=bool)
    >>> n, lab = layer_labels(layer)
    >>> n, lab.tolist()
    (2, [[1, 0, 2], [1, 0, 0]])
    """
    return _label(voxels, layer_only=True)


def bounding_boxes(labels: np.ndarray, count: int) -> list[tuple[slice, ...] | None]:
    """Per label 1..count, the slices of its bounding box, None for a label that does not
    occur: ``scipy.ndimage.find_objects(labels, max_label=count)``.

    >>> bounding_boxes(np.array([[0, 2], [0, 2]]), 2)
    [None, (slice(0, 2, None), slice(1, 2, None))]
    """
    flat = labels.ravel()
    cells = np.flatnonzero(flat)
    lab = flat[cells].astype(np.int64) - 1
    lo = np.empty((labels.ndim, count), dtype=np.int64)
    hi = np.empty((labels.ndim, count), dtype=np.int64)
    for axis, coord in enumerate(np.unravel_index(cells, labels.shape)):
        lo[axis] = labels.shape[axis]
        hi[axis] = -1
        np.minimum.at(lo[axis], lab, coord)
        np.maximum.at(hi[axis], lab, coord)
    present = (hi[0] >= 0).tolist() if labels.ndim else [False] * count
    lo, hi = lo.T.tolist(), (hi.T + 1).tolist()
    return [tuple(slice(a, b) for a, b in zip(lo[i], hi[i])) if present[i] else None
            for i in range(count)]


def region_voxels(labels: np.ndarray, island: int, box: Box) -> np.ndarray:
    """``(m, 3)`` coordinates of the island's voxels inside ``box``."""
    x0, _, y0, _, z0, _ = box
    sub = labels[box[0]:box[1], box[2]:box[3], box[4]:box[5]] == island
    return np.argwhere(sub) + np.array([x0, y0, z0])
