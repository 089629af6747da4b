"""Voxel islands and the voxels of an island in a box: the region helpers that the
prover (:mod:`legocp.prove`), the certificates and the bounds (:mod:`legocp.bounds`)
share. A low room with no legocp imports, so none of them imports another for these.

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
from scipy import ndimage

__all__ = ["Box", "island_labels", "region_voxels"]

Box = tuple[int, int, int, int, int, int]  # x0, x1, y0, y1, z0, z1 (half-open)


def island_labels(voxels: np.ndarray) -> tuple[int, np.ndarray]:
    """6-connected islands: ``(count, labels)``, labels ``int32`` of the grid's shape, 0 on
    empty cells and 1..count on filled ones."""
    labels, n = ndimage.label(voxels, structure=ndimage.generate_binary_structure(3, 1))
    return int(n), labels.astype(np.int32)


def region_voxels(labels: np.ndarray, island: int, box: Box) -> np.ndarray:
    """``(m, 3)`` coordinates of the island's voxels inside ``box``."""
    x0, _, y0, _, z0, _ = box
    sub = labels[box[0]:box[1], box[2]:box[3], box[4]:box[5]] == island
    return np.argwhere(sub) + np.array([x0, y0, z0])
