"""Random aggregation: the paper's baseline, Algorithm 1 with random priorities.

Every queue is ordered at random and every merge partner is drawn at random among the
feasible ones, as in the random initialisations of Luo et al. (2015) and Lee et al. (2018).

Examples
--------
>>> import numpy as np
>>> from legocp.layout import validate_layout
>>> vox = np.ones((4, 4, 2), dtype=bool)
>>> validate_layout(vox, random_warm_start(vox, seed=3))
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..layout import Layout
from .merge import MODE_RANDOM
from .op import aggregate

__all__ = ["random_warm_start"]


def random_warm_start(voxels: np.ndarray, *, seed: int = 0, surface: np.ndarray | None = None,
                      schedule: str = "full", labels: np.ndarray | None = None,
                      progress: Callable[[str], None] | None = None) -> Layout:
    """A random-aggregation layout of ``voxels`` (``surface`` is accepted and unused;
    ``labels`` and ``progress`` as for :func:`legocp.warm.op.op_warm_start`)."""
    return aggregate(voxels, MODE_RANDOM, seed=seed, surface=surface, schedule=schedule,
                     labels=labels, progress=progress)
